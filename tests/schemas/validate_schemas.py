#!/usr/bin/python3
"""Validates the project's JSON files against schemas/*.schema.json (draft 2020-12).

    validate_schemas.py --schemas DIR --tree DIR [--tree DIR ...] [--shipped DIR]

Every *.json file under each --tree is given a schema by its name and place:
    benchmark.json -> benchmark        method.json -> method        cameras.json -> cameras
    cams.json -> cams                  tracker.json -> mpt          hrn_cams.json -> hrn
    leaderboard.json -> leaderboard    comparison.json -> comparison (ssme_eval compare --out)
    run_comparison.json -> run_comparison (ssme_eval compare RUN_A RUN_B --out)
    */results/*.json -> results        */exports/<entry>/*.json -> error_map (--export-maps)
    */cache/manifest.json -> manifest  */cache/<entry>/<sequence>.json -> cache
    output_set.json -> output_set      failures.json -> failures
    */regions/*.json -> topology
and every file a benchmark.json or method.json names as "topology" (resolved as the reader does:
relative to that file's folder, else a descriptor in --shipped, the shipped regions/ folder) is a
topology descriptor too. A JSON file that matches none of these fails, so a new format cannot pass
unvalidated.

Besides the schemas, the loader applies the JSON rules of the readers: at most 256 MiB, no NaN /
Infinity literals, no duplicate key in one object, no lone UTF-16 surrogate; for the input files
read by ReadJsonFile (benchmark, method, cameras, cams, mpt, hrn, topology) also at most 64 nested
containers. "integer" means a JSON number without fraction or exponent (the readers' integer
test). The "x-" keywords of the schemas are implemented here (see X_KEYWORDS).

Before the trees, every schema is checked against the draft 2020-12 meta-schema, $defs of one name
must be identical in all schemas, and a self-check proves the validator rejects broken instances:
for every schema a small valid example must pass and each of its mutations (a required key
deleted, a wrong type, a value the reader refuses) must fail.

Exit status: 0 all valid, 1 an invalid or unrecognised file (or a failed self-check), 2 bad
arguments, 77 (skip) python3-jsonschema is not installed.
"""

import argparse
import copy
import json
import math
import os
import re
import sys

try:
    import jsonschema
    from jsonschema import Draft202012Validator, ValidationError, validators
    from jsonschema.exceptions import best_match
except ImportError as error:  # pragma: no cover
    print(f"validate_schemas: skipped: python3-jsonschema is not importable ({error})")
    sys.exit(77)

KINDS = ("benchmark", "method", "cameras", "cams", "mpt", "hrn", "topology", "results",
         "leaderboard", "manifest", "cache", "comparison", "run_comparison", "error_map",
         "output_set", "failures")
# Read by ReadJsonFile (io/dataset_json.cc): nesting and size limits apply.
INPUT_KINDS = {"benchmark", "method", "cameras", "cams", "mpt", "hrn", "topology"}
BY_NAME = {
    "benchmark.json": "benchmark",
    "method.json": "method",
    "cameras.json": "cameras",
    "cams.json": "cams",
    "tracker.json": "mpt",
    "hrn_cams.json": "hrn",
    "output_set.json": "output_set",
    "failures.json": "failures",
    "leaderboard.json": "leaderboard",
    "comparison.json": "comparison",
    "run_comparison.json": "run_comparison",
}
MAX_DEPTH = 64
MAX_BYTES = 256 << 20  # kMaxJsonFileBytes (io/file_io.h), every reader
MAX_ERRORS_PER_FILE = 20


# ---------------------------------------------------------------------------------------------
# Loading


class JsonRuleError(ValueError):
    pass


def _no_duplicates(pairs):
    out = {}
    for key, value in pairs:
        if key in out:
            raise JsonRuleError(f"duplicate key \"{key[:60]}\" in one object")
        out[key] = value
    return out


def _no_constant(name):
    raise JsonRuleError(f"{name} is not JSON (numbers must be finite)")


_SURROGATE = re.compile("[\ud800-\udfff]")


def _check_tree(value, check_depth):
    """Nesting depth (containers) and lone surrogates, iteratively."""
    stack = [(value, 1)]
    while stack:
        item, depth = stack.pop()
        if isinstance(item, (dict, list)):
            if check_depth and depth > MAX_DEPTH:
                raise JsonRuleError(f"nested deeper than {MAX_DEPTH} levels")
            children = item.values() if isinstance(item, dict) else item
            if isinstance(item, dict):
                for key in item:
                    if _SURROGATE.search(key):
                        raise JsonRuleError("a key holds a lone UTF-16 surrogate")
            stack.extend((child, depth + 1) for child in children)
        elif isinstance(item, str) and _SURROGATE.search(item):
            raise JsonRuleError("a string holds a lone UTF-16 surrogate")


def parse_json_text(text, input_rules):
    if text.startswith("\ufeff"):
        text = text[1:]  # nlohmann skips a UTF-8 byte order mark
    try:
        value = json.loads(text, object_pairs_hook=_no_duplicates, parse_constant=_no_constant)
    except RecursionError:
        raise JsonRuleError(f"nested deeper than {MAX_DEPTH} levels") from None
    except JsonRuleError:
        raise
    except ValueError as error:
        raise JsonRuleError(f"invalid JSON: {error}") from None
    _check_tree(value, input_rules)
    return value


def load_json(path, input_rules):
    with open(path, "rb") as f:
        data = f.read()
    if len(data) > MAX_BYTES:
        raise JsonRuleError(f"{len(data)} bytes, more than {MAX_BYTES}")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise JsonRuleError(f"not UTF-8: {error}") from None
    return parse_json_text(text, input_rules)


# ---------------------------------------------------------------------------------------------
# The "x-" keywords: reader checks that plain JSON Schema cannot state.


def flatten(value, depth=0):
    """The numbers of `value` row-major, as the adapters' FlattenNumbers reads them, or None."""
    if depth > 4:
        return None
    if isinstance(value, list):
        out = []
        for item in value:
            sub = flatten(item, depth + 1)
            if sub is None:
                return None
            out.extend(sub)
        return out
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    return [value]


def _short(value, limit=80):
    text = json.dumps(value)
    return text if len(text) <= limit else text[:limit] + "..."


def x_flattened(validator, subschema, instance, schema):
    """Applies `subschema` to the row-major flattened numbers of the instance."""
    numbers = flatten(instance)
    if numbers is None:
        return  # the structure itself is checked by the numberTree definition
    for error in validator.evolve(schema=subschema).iter_errors(numbers):
        where = f"number {error.path[0]} " if error.path else ""
        yield ValidationError(
            f"{_short(instance)} flattened to {len(numbers)} numbers: {where}{error.message}")


def x_rotation(validator, options, instance, schema):
    """A 3x3 rotation: |R^T R - I|_F <= tolerance and det R >= 0 (ToPinholeCamera)."""
    numbers = flatten(instance)
    if numbers is None or len(numbers) != 9:
        return
    r = [numbers[0:3], numbers[3:6], numbers[6:9]]
    frobenius = math.sqrt(sum(
        (sum(r[k][i] * r[k][j] for k in range(3)) - (1.0 if i == j else 0.0)) ** 2
        for i in range(3) for j in range(3)))
    det = (r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1]) -
           r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0]) +
           r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]))
    tolerance = options.get("tolerance", 1e-4)
    if not (frobenius <= tolerance) or det < 0:
        yield ValidationError(
            f"{_short(instance)} is not a rotation (|R^T R - I| = {frobenius:.3g}, "
            f"det R = {det:.6g})")


def x_sum(validator, options, instance, schema):
    if not isinstance(instance, list):
        return
    if not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in instance):
        return
    total = math.fsum(instance)
    if not abs(total - options["equals"]) <= options.get("tolerance", 0):
        yield ValidationError(f"{_short(instance)} sums to {total}, not {options['equals']} "
                              f"(within {options.get('tolerance', 0)})")


def x_utf8_max_bytes(validator, limit, instance, schema):
    if isinstance(instance, str):
        size = len(instance.encode("utf-8", "surrogatepass"))
        if size > limit:
            yield ValidationError(f"{_short(instance, 60)} is {size} bytes of UTF-8, more than "
                                  f"{limit}")


def x_unique_by(validator, key, instance, schema):
    if not isinstance(instance, list):
        return
    seen = {}
    for index, item in enumerate(instance):
        if isinstance(item, dict) and isinstance(item.get(key), str):
            value = item[key]
            if value in seen:
                yield ValidationError(f"duplicate {key} {_short(value, 60)} (also at "
                                      f"[{seen[value]}])", path=[index, key])
            else:
                seen[value] = index


def _walk(value, parts, path):
    if not parts:
        yield path, value
        return
    head, rest = parts[0], parts[1:]
    if head == "*":
        if isinstance(value, dict):
            for key, child in value.items():
                yield from _walk(child, rest, path + [key])
        elif isinstance(value, list):
            for index, child in enumerate(value):
                yield from _walk(child, rest, path + [index])
    elif isinstance(value, dict) and head in value:
        yield from _walk(value[head], rest, path + [head])


def x_vertex_ids_below(validator, options, instance, schema):
    """Integers at `paths` must be < instance[bound] (vertex ids < num_vertices)."""
    if not isinstance(instance, dict):
        return
    bound = instance.get(options["bound"])
    if isinstance(bound, bool) or not isinstance(bound, int):
        return
    for pattern in options["paths"]:
        for path, value in _walk(instance, pattern.split("/"), []):
            if isinstance(value, int) and not isinstance(value, bool) and value >= bound:
                yield ValidationError(f"vertex {value} is out of range ({options['bound']} = "
                                      f"{bound})", path=path)


X_KEYWORDS = {
    "x-flattened": x_flattened,
    "x-rotation": x_rotation,
    "x-sum": x_sum,
    "x-utf8-max-bytes": x_utf8_max_bytes,
    "x-unique-by": x_unique_by,
    "x-vertex-ids-below": x_vertex_ids_below,
}

_TYPES = Draft202012Validator.TYPE_CHECKER.redefine(
    "integer", lambda checker, value: isinstance(value, int) and not isinstance(value, bool))
Validator = validators.extend(Draft202012Validator, validators=X_KEYWORDS, type_checker=_TYPES)


# ---------------------------------------------------------------------------------------------
# Schemas


def load_schemas(directory, problems):
    schemas = {}
    for kind in KINDS:
        path = os.path.join(directory, f"{kind}.schema.json")
        try:
            with open(path, encoding="utf-8") as f:
                schema = json.load(f, object_pairs_hook=_no_duplicates)
            Draft202012Validator.check_schema(schema)
        except OSError as error:
            problems.append(f"{path}: cannot read: {error}")
            continue
        except (ValueError, jsonschema.exceptions.SchemaError) as error:
            problems.append(f"{path}: not a valid draft 2020-12 schema: {error}")
            continue
        for key in ("$schema", "title", "description"):
            if key not in schema:
                problems.append(f"{path}: has no \"{key}\"")
        if schema.get("$schema") != "https://json-schema.org/draft/2020-12/schema":
            problems.append(f"{path}: \"$schema\" is not draft 2020-12")
        _check_keywords(schema, path, problems, [])
        schemas[kind] = schema
    extra = sorted(set(os.listdir(directory)) - {f"{k}.schema.json" for k in KINDS})
    for name in extra:
        if name.endswith(".json"):
            problems.append(f"{os.path.join(directory, name)}: a schema no file kind uses "
                            "(add it to KINDS and the naming rules)")
    # A $defs entry of one name must be the same everywhere (shared pieces are copied).
    first = {}
    for kind, schema in schemas.items():
        for name, definition in schema.get("$defs", {}).items():
            if name in first and first[name][1] != definition:
                problems.append(f"{kind}.schema.json: $defs.{name} differs from "
                                f"{first[name][0]}.schema.json's")
            first.setdefault(name, (kind, definition))
    return schemas


def _check_keywords(node, path, problems, where):
    """Every x- keyword must be one this script implements."""
    if isinstance(node, dict):
        for key, value in node.items():
            if key.startswith("x-") and key not in X_KEYWORDS:
                problems.append(f"{path}: {'/'.join(map(str, where))}: unknown keyword {key}")
            _check_keywords(value, path, problems, where + [key])
    elif isinstance(node, list):
        for index, value in enumerate(node):
            _check_keywords(value, path, problems, where + [index])


def json_path(parts):
    out = ""
    for part in parts:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "(top level)"


def errors_of(validator, instance):
    messages = []
    for error in sorted(validator.iter_errors(instance), key=lambda e: list(map(str, e.path))):
        message = error.message
        if error.context:
            detail = best_match(error.context)
            message += f" (closest: {json_path(list(error.path) + list(detail.path))}: " \
                       f"{detail.message})"
        if len(message) > 400:
            message = message[:400] + "..."
        messages.append((json_path(error.path), message))
    return messages


# ---------------------------------------------------------------------------------------------
# Finding files


def classify(path):
    """The kind of a JSON file by its name and folders, or None."""
    parts = os.path.abspath(path).split(os.sep)
    name = parts[-1]
    if name in BY_NAME:
        return BY_NAME[name]
    if len(parts) >= 2 and parts[-2] == "results":
        return "results"
    if len(parts) >= 3 and parts[-3] == "exports":
        return "error_map"
    if len(parts) >= 2 and parts[-2] == "cache" and name == "manifest.json":
        return "manifest"
    if len(parts) >= 3 and parts[-3] == "cache":
        return "cache"
    if len(parts) >= 2 and parts[-2] == "regions":
        return "topology"
    return None


def resolve_topology(reference, base_dir, shipped):
    """As ResolveTopologyPath (regions/shipped.cc); None when nothing matches."""
    if not isinstance(reference, str) or not reference:
        return None
    relative = os.path.join(base_dir, reference)
    if os.path.isfile(relative):
        return relative
    if shipped and "/" not in reference and "\\" not in reference and \
            reference not in (".", ".."):
        for name in (reference, reference + ".json"):
            candidate = os.path.join(shipped, name)
            if os.path.isfile(candidate):
                return candidate
    return None


# ---------------------------------------------------------------------------------------------
# Self-check


def _examples():
    camera = {"K": [[800.0, 0, 320], [0, 800.0, 240], [0, 0, 1]],
              "R": [[1, 0, 0], [0, -1, 0], [0, 0, -1]], "t": [0, 0, 1000]}
    identity = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    config = {"windows": 3, "stride": 1, "min_coverage": 0.5, "cd_alignment": "similarity",
              "cd_every": 1, "strict": False, "heatmap_frames": [0], "heatmap_max": None,
              "tool": "ssme_eval", "tool_version": "0.1.0"}
    method = {"name": "M", "category": "single-image", "adapter": "screen", "folder": "m",
              "id": "m", "temporal_sigma": 0.0}
    sequence_region = {"ssme": 0.5, "ssme_h": [0.4, 0.6, None], "windows_used": 2,
                       "frames_per_h": [3, 2, 0], "coverage": 0.9,
                       "cd": {"mean": 1.0, "median": 0.9, "std": 0.2, "count": 100}}
    null_region = {"ssme": None, "ssme_reason": "not modelled by the prediction",
                   "ssme_h": [None, None, None], "windows_used": 0, "frames_per_h": [0, 0, 0],
                   "coverage": 0.0, "cd": None, "cd_reason": "not modelled by the prediction"}
    summary_region = {"ssme": 0.5, "ssme_h": [0.4, 0.6, None], "windows_used": 2,
                      "sequences_per_h": [1, 1, 0], "coverage": 0.9, "sequences_used": 1,
                      "cd": {"mean": 1.0, "median": 0.9, "std": 0.2, "sequences": 1}}
    sequence = {"id": "s", "frames": 4, "missing_frames": [], "unmatched_files": [],
                "warnings": ["frame gap: 2 -> 4 is a step of 2, the usual step is 1"],
                "head_pose_applied": True, "frame_step": 1,
                "frame_gaps": [{"from": "2", "to": "4", "step": 2}],
                "regions": {"face": sequence_region, "ears": null_region},
                "cd_frames": [{"frame": "0", "scale": 1.0, "rotation": identity,
                               "translation": [0, 0, 0], "iterations": 3, "converged": True,
                               "final_msd": 0.25}],
                "error_maps": [{"frame": "0", "frame_index": 0, "vmax": 8.0,
                                "valid_pixels": 10, "file": "error_maps/m/s_0.png"}]}
    statistics = {"quantiles": "linear interpolation between order statistics (type 7)",
                  "confidence": 0.95, "interval": "bootstrap percentile",
                  "bootstrap_resamples": 2000, "prng": "xoshiro256** seeded by SplitMix64",
                  "seed": 1397968197, "sign_flip_exact_max_pairs": 16, "sign_flip_samples": 9999,
                  "view_bin_degrees": 15}
    spread = {"sequences": 1, "min": 0.5, "q1": 0.5, "median": 0.5, "q3": 0.5, "max": 0.5}
    summary_region = dict(summary_region, ssme_spread=spread, ssme_ci=None,
                          ssme_ci_reason="only 1 sequence has a value", cd_spread=spread,
                          cd_ci=[0.9, 1.1])
    sequence = dict(sequence, segment="E001", view={"yaw": -12.5, "pitch": 3.0})
    paired = {"pairs": 3, "mean_difference": -0.25, "ci": [-0.4, -0.1], "p": 0.25,
              "p_method": "exact", "p_count": 2, "p_total": 8, "significant": False}
    breakdowns = {"yaw": [{"bin": -1, "from": -22.5, "to": -7.5, "sequences": 1,
                           "ssme": {"face": 0.5, "ears": None},
                           "ssme_reason": {"ears": "not modelled by the prediction"}}],
                  "pitch": [{"bin": 0, "from": -7.5, "to": 7.5, "sequences": 1,
                             "ssme": {"face": 0.5}, "ssme_reason": {}}],
                  "segment": [{"segment": "E001", "sequences": 1, "ssme": {"face": 0.5},
                               "ssme_reason": {}}],
                  "sequences_without_view": 0, "sequences_without_segment": 0}
    cached = copy.deepcopy(sequence)
    cached["error_maps"][0]["png_base64"] = "iVBORw0KGgo="
    return {
        "benchmark": {"name": "b", "image_size": [640, 480], "units": "mm", "topology": "t",
                      "sequences": [{"id": "s1", "subject": "a", "segment": "g", "camera": "c",
                                     "frames": ["000", "001"]},
                                    {"id": "s2", "subject": "a", "segment": "g",
                                     "camera": "c"}],
                      "options": {"apply_head_pose": False}},
        "method": {"name": "DECA / coarse", "adapter": "screen", "topology": "t",
                   "category": "sequence",
                   "options": {"y_flip": "H", "depth": "larger-is-closer",
                               "temporal_sigma": 2, "sanity_check": True}},
        "cameras": {"image_size": [640, 480], "frames": {"000": camera, "001": camera}},
        "cams": {"frames": {"000": {"cam": [9.5, 0.01, -0.02], "tform": identity,
                                    "crop_size": 224}}},
        "mpt": {"image_size": [512, 512], "crop": {"x0": -89, "y0": 0, "size": 512},
                "frames": {"000": {"K": [[[800.0, 0, 256], [0, 800.0, 256], [0, 0, 1]]],
                                   "R": identity, "t": [[0], [0], [1]]}}},
        "hrn": {"focal": 1015, "center": 112, "camera_distance": 10, "crop_size": [224],
                "frames": {"000": {"tform": identity}}},
        "topology": {"name": "t", "num_vertices": 3, "regions": {"face": [0, 1, 2], "ears": []},
                     "keypoints7": [{"vertex": 0}] * 6 +
                                   [{"triangle": [0, 1, 2], "bary": [0.2, 0.3, 0.5]}],
                     "triangles": [[0, 1, 2]]},
        "results": {"schema": "ssme-results/1", "benchmark": "b", "method": method,
                    "config": config, "regions": ["face", "ears"],
                    "summary": {"face": summary_region,
                                "ears": dict(null_region, sequences_used=0,
                                             sequences_per_h=[0, 0, 0])},
                    "statistics": statistics, "breakdowns": breakdowns,
                    "sequences": [sequence]},
        "cache": {"schema": "ssme-cache/1", "key": "0123456789abcdef", "entry": "m",
                  "sequence": "s", "result": cached},
        "output_set": {"schema": "ssme-output-set/1",
                       "files": [{"path": "leaderboard.json", "bytes": 10},
                                 {"path": "results/m.json", "bytes": 0}]},
        "failures": {"schema": "ssme-failures/1",
                     "failures": [{"entry": "m", "method": "M", "sequence": "s",
                                   "problem": "m/s/meshes/000.obj:3: not a number"}]},
        "manifest": {"schema": "ssme-manifest/1", "benchmark": "b", "config": config,
                     "regions": ["face"], "sequences": ["s"], "entries": [method],
                     "pairs": [{"entry": "m", "sequence": "s", "key": "0123456789abcdef"}]},
        "leaderboard": {"schema": "ssme-leaderboard/1", "benchmark": "b", "rank_region": "face",
                        "regions": ["face"], "config": config,
                        "entries": [{"rank": None, "id": "m", "method": "M",
                                     "category": "single-image", "adapter": "screen",
                                     "folder": "m", "temporal_sigma": 0.0,
                                     "ssme": {"face": None},
                                     "ssme_reason": {"face": "no window with a defined EPE"},
                                     "cd": {"face": 1.0}, "cd_reason": {},
                                     "coverage": {"face": 0.9},
                                     "ssme_h": {"face": [None, None, None]}, "sequences": 1,
                                     "ssme_sequences": {"face": 0}, "cd_sequences": {"face": 1},
                                     "missing_frames": 0, "results": "results/m.json",
                                     "ssme_spread": {"face": None}, "ssme_ci": {"face": None},
                                     "ssme_ci_reason": {"face": "no sequence has a value"},
                                     "cd_spread": {"face": spread}, "cd_ci": {"face": None},
                                     "cd_ci_reason": {"face": "only 1 sequence has a value"},
                                     "vs_next": dict(paired, id="n", region="face")}],
                        "statistics": statistics},
        "run_comparison": {"schema": "ssme-run-comparison/1", "difference": "a - b",
                           "a": {"run": "out_a", "benchmark": "b", "config": config,
                                 "entries": 2},
                           "b": {"run": "out_b", "benchmark": "b",
                                 "config": dict(config, cd_every=10), "entries": 1},
                           "config_differences": [{"field": "cd_every", "a": "1", "b": "10"}],
                           "regions": ["face"], "only_a": ["n"], "only_b": [],
                           "entries": [{"id": "m", "method": "M", "category": "single-image",
                                        "regions": {"face": {
                                            "ssme": {"a": 0.5, "b": 0.75, "difference": -0.25},
                                            "cd": {"a": 1.0, "b": None,
                                                   "b_reason": "CD not evaluated (--cd-every 0)",
                                                   "difference": None},
                                            "ssme_h": {"a": [0.4, 0.6, None],
                                                       "b": [0.5, 1.0, None],
                                                       "difference": [-0.1, -0.4, None]}}}}]},
        "error_map": {"frame": 30, "width": 334, "height": 512,
                      "quantity": "mean over h of |f - f'| (SSME error map)", "units": "px",
                      "tiff": "s_000130.tiff", "png": "s_000130.png", "colormap": "turbo",
                      "vmin": 0.0, "vmax": 8.0, "invalid_color": "black", "flow_h": 1,
                      "gt_flo": "s_000130_gt.flo", "pred_flo": "s_000130_pred.flo",
                      "flo_unknown": 10000000000.0},
        "comparison": {"schema": "ssme-comparison/1", "benchmark": "b",
                       "a": {"id": "m", "method": "M", "category": "single-image",
                             "file": "out/results/m.json"},
                       "b": {"id": "n", "method": "N", "category": "single-image",
                             "file": "out/results/n.json"},
                       "difference": "a - b", "statistics": statistics,
                       "sequences": {"common": 3, "only_a": [], "only_b": ["s9"]},
                       "regions": {"face": {"ssme": paired,
                                            "cd": dict(paired, pairs=0, mean_difference=None,
                                                       reason="no sequence has a value in both "
                                                              "entries",
                                                       ci=None, ci_reason="no pair", p=1.0,
                                                       p_count=1, p_total=1)}}},
    }


def _set(path, value):
    def apply(doc):
        node = doc
        for part in path[:-1]:
            node = node[part]
        node[path[-1]] = value
    return apply


def _delete(path):
    def apply(doc):
        node = doc
        for part in path[:-1]:
            node = node[part]
        del node[path[-1]]
    return apply


def _mutations():
    """(kind, description, change) that the reader refuses (or the writer never writes)."""
    not_rotation = [[2, 0, 0], [0, 1, 0], [0, 0, 1]]
    return [
        ("benchmark", "image_size as text", _set(["image_size", 0], "640")),
        ("benchmark", "image_size 640.0 (not an integer literal)", _set(["image_size", 0], 640.0)),
        ("benchmark", "image_size 0", _set(["image_size", 1], 0)),
        ("benchmark", "three image_size entries", _set(["image_size"], [640, 480, 3])),
        ("benchmark", "no sequences", _set(["sequences"], [])),
        ("benchmark", "duplicate sequence id", _set(["sequences", 1, "id"], "s1")),
        ("benchmark", "frame '../x'", _set(["sequences", 0, "frames", 0], "../x")),
        ("benchmark", "id with a newline", _set(["sequences", 0, "id"], "s\n")),
        ("benchmark", "id '.hidden'", _set(["sequences", 0, "id"], ".hidden")),
        ("benchmark", "id of 130 UTF-8 bytes", _set(["sequences", 0, "id"], "\u00e9" * 65)),
        ("benchmark", "duplicate frame", _set(["sequences", 0, "frames", 1], "000")),
        ("benchmark", "empty frames", _set(["sequences", 0, "frames"], [])),
        ("benchmark", "empty camera", _set(["sequences", 0, "camera"], "")),
        ("benchmark", "unknown option", _set(["options", "flip"], True)),
        ("benchmark", "apply_head_pose 1", _set(["options", "apply_head_pose"], 1)),
        ("benchmark", "units 'cm'", _set(["units"], "cm")),
        ("method", "unknown adapter", _set(["adapter"], "deca")),
        ("method", "category 'video'", _set(["category"], "video")),
        ("method", "name '../x'", _set(["name"], "../x")),
        ("method", "name 'a\\\\..'", _set(["name"], "a\\..")),
        ("method", "name '/x'", _set(["name"], "/x")),
        ("method", "name with a tab", _set(["name"], "a\tb")),
        ("method", "screen without y_flip", _delete(["options", "y_flip"])),
        ("method", "screen without options", _delete(["options"])),
        ("method", "y_flip 'h'", _set(["options", "y_flip"], "h")),
        ("method", "prescale on screen", _set(["options", "prescale"], 1)),
        ("method", "temporal_sigma 0", _set(["options", "temporal_sigma"], 0)),
        ("method", "temporal_sigma 1e5", _set(["options", "temporal_sigma"], 1e5)),
        ("method", "sanity_check 'strict'", _set(["options", "sanity_check"], "strict")),
        ("method", "min_inside_fraction 1.5", _set(["options", "min_inside_fraction"], 1.5)),
        ("method", "options as a list", _set(["options"], [])),
        ("cameras", "both camera and frames", _set(["camera"], {"K": [[1, 0, 0], [0, 1, 0],
                                                                      [0, 0, 1]],
                                                                "R": [[1, 0, 0], [0, 1, 0],
                                                                      [0, 0, 1]],
                                                                "t": [0, 0, 0]})),
        ("cameras", "neither camera nor frames", _delete(["frames"])),
        ("cameras", "skew in K", _set(["frames", "000", "K", 0, 1], 0.5)),
        ("cameras", "fx 0", _set(["frames", "000", "K", 0, 0], 0)),
        ("cameras", "K[2][2] 2", _set(["frames", "000", "K", 2, 2], 2)),
        ("cameras", "R not a rotation", _set(["frames", "000", "R"], not_rotation)),
        ("cameras", "R a reflection", _set(["frames", "000", "R"], [[-1, 0, 0], [0, -1, 0],
                                                                     [0, 0, -1]])),
        ("cameras", "t of 2 numbers", _set(["frames", "000", "t"], [0, 0])),
        ("cameras", "dist of 6 numbers", _set(["frames", "000", "dist"], [0] * 6)),
        ("cameras", "K flattened", _set(["frames", "000", "K"], [800, 0, 320, 0, 800, 240, 0,
                                                                  0, 1])),
        ("cameras", "frame name 'a/b'", _set(["frames", "a/b"], {})),
        ("cameras", "no frames", _set(["frames"], {})),
        ("cams", "no crop_size anywhere", _delete(["frames", "000", "crop_size"])),
        ("cams", "s = 0", _set(["frames", "000", "cam", 0], 0)),
        ("cams", "cam of 4 numbers", _set(["frames", "000", "cam"], [1, 0, 0, 0])),
        ("cams", "tform last row [0, 0, 2]", _set(["frames", "000", "tform", 2, 2], 2)),
        ("cams", "tform nested 5 deep", _set(["frames", "000", "tform"],
                                             [[[[[1, 0, 0, 0, 1, 0, 0, 0, 1]]]]])),
        ("cams", "cam as text", _set(["frames", "000", "cam"], "1 0 0")),
        ("cams", "crop_size 0", _set(["frames", "000", "crop_size"], 0)),
        ("mpt", "unknown key in a frame", _set(["frames", "000", "dist"], [0, 0, 0, 0])),
        ("mpt", "crop.size 0", _set(["crop", "size"], 0)),
        ("mpt", "crop without x0", _delete(["crop", "x0"])),
        ("mpt", "image_size of 1 number", _set(["image_size"], [512])),
        ("mpt", "R not a rotation", _set(["frames", "000", "R"], not_rotation)),
        ("mpt", "K skew", _set(["frames", "000", "K"], [800, 1, 256, 0, 800, 256, 0, 0, 1])),
        ("mpt", "K with 8 numbers", _set(["frames", "000", "K"], [800, 0, 256, 0, 800, 256, 0,
                                                                   0])),
        ("hrn", "focal -1", _set(["focal"], [-1])),
        ("hrn", "center as text", _set(["center"], "112")),
        ("hrn", "tform of 8 numbers", _set(["frames", "000", "tform"], [1, 0, 0, 0, 1, 0, 0,
                                                                        0])),
        ("hrn", "frame entry without tform", _set(["frames", "000"], {"crop": 1})),
        ("topology", "vertex id = num_vertices", _set(["regions", "face", 2], 3)),
        ("topology", "negative vertex id", _set(["regions", "face", 2], -1)),
        ("topology", "keypoint triangle out of range", _set(["keypoints7", 6, "triangle", 2], 7)),
        ("topology", "bary sums to 1.1", _set(["keypoints7", 6, "bary"], [0.3, 0.3, 0.5])),
        ("topology", "vertex and triangle together", _set(["keypoints7", 6, "vertex"], 0)),
        ("topology", "triangle without bary", _delete(["keypoints7", 6, "bary"])),
        ("topology", "6 keypoints", _delete(["keypoints7", 5])),
        ("topology", "num_vertices 0", _set(["num_vertices"], 0)),
        ("topology", "empty region name", _set(["regions", ""], [])),
        ("topology", "33 regions", _set(["regions"], {f"r{i}": [] for i in range(33)})),
        ("topology", "triangle of 2 ids", _set(["triangles", 0], [0, 1])),
        ("results", "schema ssme-results/2", _set(["schema"], "ssme-results/2")),
        ("results", "null ssme without a reason", _delete(["summary", "ears", "ssme_reason"])),
        ("results", "null cd without a reason",
         _delete(["sequences", 0, "regions", "ears", "cd_reason"])),
        ("results", "coverage as text", _set(["sequences", 0, "regions", "face", "coverage"],
                                             "0.9")),
        ("results", "summary without sequences_used",
         _delete(["summary", "face", "sequences_used"])),
        ("results", "sequence cd without count",
         _delete(["sequences", 0, "regions", "face", "cd", "count"])),
        ("results", "config without windows", _delete(["config", "windows"])),
        ("results", "heatmap_max 0", _set(["config", "heatmap_max"], 0)),
        ("results", "rotation of 2 rows", _set(["sequences", 0, "cd_frames", 0, "rotation"],
                                               [[1, 0, 0], [0, 1, 0]])),
        ("results", "valid_pixels -1", _set(["sequences", 0, "error_maps", 0, "valid_pixels"],
                                            -1)),
        ("results", "frames_per_h with a fraction",
         _set(["sequences", 0, "regions", "face", "frames_per_h", 0], 2.5)),
        ("results", "method without temporal_sigma", _delete(["method", "temporal_sigma"])),
        ("results", "head_pose_applied 1", _set(["sequences", 0, "head_pose_applied"], 1)),
        ("results", "frame_step 1.5", _set(["sequences", 0, "frame_step"], 1.5)),
        ("results", "frame gap without step", _delete(["sequences", 0, "frame_gaps", 0, "step"])),
        ("results", "frame gap from a number", _set(["sequences", 0, "frame_gaps", 0, "from"], 2)),
        ("cache", "schema ssme-results/1", _set(["schema"], "ssme-results/1")),
        ("cache", "key as a number", _set(["key"], 5)),
        ("cache", "bad base64", _set(["result", "error_maps", 0, "png_base64"], "abc")),
        ("cache", "result without error_maps", _delete(["result", "error_maps"])),
        ("cache", "frame_step as text", _set(["result", "frame_step"], "1")),
        ("output_set", "no files", _set(["files"], [])),
        ("output_set", "a path leaving the folder", _set(["files", 0, "path"], "../x.json")),
        ("output_set", "bytes as text", _set(["files", 0, "bytes"], "10")),
        ("output_set", "a path twice", _set(["files", 1, "path"], "leaderboard.json")),
        ("failures", "failure without problem", _delete(["failures", 0, "problem"])),
        ("failures", "no failures", _set(["failures"], [])),
        ("manifest", "pair without key", _delete(["pairs", 0, "key"])),
        ("manifest", "entry temporal_sigma as text", _set(["entries", 0, "temporal_sigma"], "0")),
        ("leaderboard", "unknown key", _set(["entries", 0, "score"], 1)),
        ("leaderboard", "rank 0", _set(["entries", 0, "rank"], 0)),
        ("leaderboard", "results outside results/", _set(["entries", 0, "results"], "m.json")),
        ("leaderboard", "ssme as text", _set(["entries", 0, "ssme", "face"], "x")),
        ("leaderboard", "a seed of its own", _set(["statistics", "seed"], 1)),
        ("leaderboard", "interval of 3 numbers", _set(["entries", 0, "cd_ci", "face"], [1, 2, 3])),
        ("leaderboard", "vs_next p 1.5", _set(["entries", 0, "vs_next", "p"], 1.5)),
        ("leaderboard", "vs_next without id", _delete(["entries", 0, "vs_next", "id"])),
        ("leaderboard", "spread without q3", _delete(["entries", 0, "cd_spread", "face", "q3"])),
        ("results", "null ssme_ci without a reason", _delete(["summary", "face", "ssme_ci_reason"])),
        ("results", "cd_ci as a number", _set(["summary", "face", "cd_ci"], 1.0)),
        ("results", "spread of 0 sequences", _set(["summary", "face", "cd_spread", "sequences"], 0)),
        ("results", "view yaw 200", _set(["sequences", 0, "view", "yaw"], 200)),
        ("results", "null view without a reason", _set(["sequences", 0, "view"], None)),
        ("results", "view bin with a segment",
         _set(["breakdowns", "yaw", 0, "segment"], "E001")),
        ("results", "segment bin without its name",
         _delete(["breakdowns", "segment", 0, "segment"])),
        ("results", "5000 resamples", _set(["statistics", "bootstrap_resamples"], 5000)),
        ("comparison", "p_method 'approximate'",
         _set(["regions", "face", "ssme", "p_method"], "approximate")),
        ("comparison", "no pair without a reason", _delete(["regions", "face", "cd", "reason"])),
        ("comparison", "difference 'b - a'", _set(["difference"], "b - a")),
        ("comparison", "p_total 0", _set(["regions", "face", "ssme", "p_total"], 0)),
        ("comparison", "unknown key", _set(["verdict"], "a wins")),
        ("run_comparison", "difference 'b - a'", _set(["difference"], "b - a")),
        ("run_comparison", "no common entry", _set(["entries"], [])),
        ("run_comparison", "a null value without a reason",
         _delete(["entries", 0, "regions", "face", "cd", "b_reason"])),
        ("run_comparison", "a reason beside a number",
         _set(["entries", 0, "regions", "face", "ssme", "a_reason"], "x")),
        ("run_comparison", "difference as text",
         _set(["entries", 0, "regions", "face", "ssme", "difference"], "-0.25")),
        ("run_comparison", "config without windows", _delete(["a", "config", "windows"])),
        ("run_comparison", "an empty sequence_filter", _set(["a", "config", "sequence_filter"],
                                                            [])),
        ("run_comparison", "entries 0", _set(["b", "entries"], 0)),
        ("error_map", "units 'mm'", _set(["units"], "mm")),
        ("error_map", "vmax 0", _set(["vmax"], 0)),
        ("error_map", "flows without their files", _delete(["gt_flo"])),
        ("error_map", "a flow file without flow_h", _delete(["flow_h"])),
        ("error_map", "png named .jpg", _set(["png"], "s_000130.jpg")),
        ("error_map", "unknown key", _set(["scale"], 8)),
        ("results", "an empty sequence_filter", _set(["config", "sequence_filter"], [])),
    ]


def self_check(checkers):
    problems = []
    examples = _examples()
    count = 0
    for kind in KINDS:
        example = examples[kind]
        found = errors_of(checkers[kind], example)
        if found:
            problems.append(f"self-check: the {kind} example is rejected: {found[:3]}")
            continue
        # Deleting any required top-level key must fail.
        for key in checkers[kind].schema.get("required", []):
            broken = copy.deepcopy(example)
            del broken[key]
            count += 1
            if not errors_of(checkers[kind], broken):
                problems.append(f"self-check: {kind} without \"{key}\" passes")
    for kind, what, change in _mutations():
        broken = copy.deepcopy(examples[kind])
        change(broken)
        count += 1
        if not errors_of(checkers[kind], broken):
            problems.append(f"self-check: {kind} with {what} passes")
    # Valid variants the readers accept must pass.
    variants = [
        ("mpt", "t as a (1, 3) array", _set(["frames", "000", "t"], [[0, 0, 1]])),
        ("cams", "crop_size at the top level", lambda d: (d.__setitem__("crop_size", 224),
                                                          d["frames"]["000"].pop("crop_size"))),
        ("method", "empty name", _set(["name"], "")),
        ("method", "name '...x/..y'", _set(["name"], "...x/..y")),
        ("cameras", "one shared camera", lambda d: (d.pop("frames"),
                                                    d.__setitem__("camera",
                                                                  _examples()["cameras"]
                                                                  ["frames"]["000"]))),
        ("topology", "no keypoints", _delete(["keypoints7"])),
        ("leaderboard", "no entries", lambda d: (d.__setitem__("entries", []),
                                                 d.__setitem__("config", {}))),
        ("leaderboard", "last rank: vs_next null", _set(["entries", 0, "vs_next"], None)),
        ("results", "a file written before protocol 8",
         lambda d: (d.pop("statistics"), d.pop("breakdowns"),
                    [d["sequences"][0].pop(k) for k in ("segment", "view")],
                    [d["summary"]["face"].pop(k) for k in ("ssme_spread", "ssme_ci",
                                                            "ssme_ci_reason", "cd_spread",
                                                            "cd_ci")])),
        ("results", "a --sequences selection", _set(["config", "sequence_filter"], ["s*"])),
        ("error_map", "a TIFF only", lambda d: [d.pop(k) for k in ("png", "flow_h", "gt_flo",
                                                                   "pred_flo", "flo_unknown")]),
        ("run_comparison", "runs that agree", _set(["config_differences"], [])),
        ("results", "a sequence without a view",
         lambda d: d["sequences"][0].update(view=None, view_reason="no keypoints7")),
    ]
    for kind, what, change in variants:
        variant = copy.deepcopy(examples[kind])
        change(variant)
        found = errors_of(checkers[kind], variant)
        if found:
            problems.append(f"self-check: valid {kind} with {what} is rejected: {found[:2]}")
    # The loader's JSON rules.
    for text, what in [('{"a": 1, "a": 2}', "a duplicate key"), ('{"a": NaN}', "NaN"),
                       ('{"a": -Infinity}', "-Infinity"), ('"\\ud800"', "a lone surrogate"),
                       ("[" * 65 + "]" * 65, "65 nested arrays")]:
        count += 1
        try:
            parse_json_text(text, True)
            problems.append(f"self-check: JSON with {what} is accepted")
        except JsonRuleError:
            pass
    try:
        parse_json_text("[" * 64 + "]" * 64, True)
    except JsonRuleError as error:
        problems.append(f"self-check: 64 nested arrays are refused: {error}")
    if classify(os.path.join("x", "notes.json")) is not None:
        problems.append("self-check: an unknown JSON file name is classified")
    return problems, count


# ---------------------------------------------------------------------------------------------


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--schemas", required=True, help="the schemas/ folder")
    parser.add_argument("--tree", action="append", required=True,
                        help="a folder whose JSON files are validated (repeatable)")
    parser.add_argument("--shipped", help="the shipped regions/ folder, to resolve topology "
                                          "names")
    args = parser.parse_args()

    problems = []
    schemas = load_schemas(args.schemas, problems)
    if len(schemas) != len(KINDS):
        for problem in problems:
            print(f"FAIL {problem}")
        return 1
    checkers = {kind: Validator(schema) for kind, schema in schemas.items()}
    check_problems, mutations = self_check(checkers)
    problems += check_problems

    # Collect files: path -> set of kinds.
    files = {}
    for tree in args.tree:
        if not os.path.isdir(tree):
            problems.append(f"{tree}: --tree is not a folder")
            continue
        for root, dirs, names in os.walk(tree):
            dirs.sort()
            for name in sorted(names):
                if name.endswith(".json"):
                    path = os.path.join(root, name)
                    files.setdefault(os.path.realpath(path), [path, set()])
    loaded = {}

    def load(real, kinds):
        input_rules = bool(kinds & INPUT_KINDS)
        if (real, input_rules) not in loaded:
            try:
                loaded[(real, input_rules)] = (load_json(real, input_rules), None)
            except (OSError, JsonRuleError) as error:
                loaded[(real, input_rules)] = (None, str(error))
        return loaded[(real, input_rules)]

    for real, (path, kinds) in list(files.items()):
        kind = classify(path)
        if kind:
            kinds.add(kind)
    # Topology references of benchmark.json and method.json.
    notes = []
    for real, (path, kinds) in list(files.items()):
        if not kinds & {"benchmark", "method"}:
            continue
        value, error = load(real, kinds)
        if not isinstance(value, dict) or "topology" not in value:
            continue
        target = resolve_topology(value["topology"], os.path.dirname(path), args.shipped)
        if target is None:
            message = (f"{path}: topology {json.dumps(value['topology'])} is neither a file "
                       f"relative to {os.path.dirname(path)} nor a shipped descriptor")
            if args.shipped:
                problems.append(message)
            else:
                notes.append(message + " (no --shipped given: not checked)")
            continue
        files.setdefault(os.path.realpath(target), [target, set()])[1].add("topology")

    counts = {}
    mutated_real = set()
    for real, (path, kinds) in sorted(files.items(), key=lambda item: item[1][0]):
        if not kinds:
            problems.append(f"{path}: unrecognised JSON file (no schema for its name or place; "
                            "add one to schemas/ and tests/schemas/validate_schemas.py)")
            continue
        value, error = load(real, kinds)
        for kind in sorted(kinds):
            counts[kind] = counts.get(kind, 0) + 1
            if error:
                problems.append(f"{path}: (top level): [{kind}] {error}")
                continue
            found = errors_of(checkers[kind], value)
            for where, message in found[:MAX_ERRORS_PER_FILE]:
                problems.append(f"{path}: {where}: [{kind}] {message}")
            if len(found) > MAX_ERRORS_PER_FILE:
                problems.append(f"{path}: ... {len(found) - MAX_ERRORS_PER_FILE} more errors")
            if not found and kind not in mutated_real:
                # One real instance per kind must fail once a required key is gone.
                mutated_real.add(kind)
                for key in checkers[kind].schema.get("required", [])[:1]:
                    broken = copy.deepcopy(value)
                    broken.pop(key, None)
                    mutations += 1
                    if not errors_of(checkers[kind], broken):
                        problems.append(f"self-check: {path} without \"{key}\" passes [{kind}]")

    for note in notes:
        print(f"note: {note}")
    for problem in problems:
        print(f"FAIL {problem}")
    summary = ", ".join(f"{counts[k]} {k}" for k in KINDS if k in counts) or "no files"
    print(f"validate_schemas: {sum(counts.values())} validations ({summary}); self-check: "
          f"{mutations} broken instances; {len(problems)} problems")
    if sum(counts.values()) == 0:
        print("FAIL no JSON file found under the trees")
        return 1
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
