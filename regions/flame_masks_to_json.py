#!/usr/bin/env python3
"""FLAME_masks.pkl -> topology descriptor regions (protocol 5).

    python3 flame_masks_to_json.py FLAME_masks.pkl -o flame.json [--num-vertices 5023]
        [--name flame] [--keep-all] [--into existing.json]

FLAME_masks.pkl (from the FLAME website; never commit it or its output's vertex lists from it if
your licence forbids redistribution) is a pickled dict of numpy arrays of vertex ids. It needs numpy
to unpickle (pickle.load(f, encoding="latin1") rebuilds numpy arrays): without numpy the script
stops with a clear message (a pickle of plain lists is read with the standard library alone).

Mapping of FLAME mask names to our regions (documented in regions/README.md):
    face  <- face
    eyes  <- left_eye_region | right_eye_region | eye_region | left_eyeball | right_eyeball
    nose  <- nose
    mouth <- lips
    ears  <- left_ear | right_ear
Masks absent from the file are skipped (a region with no source mask is omitted, with a warning).
--keep-all also keeps every FLAME mask as a region "flame_<name>".
--into merges the regions into an existing descriptor (e.g. one holding keypoints7).
"""
import argparse
import json
import pickle
import sys

MAPPING = [
    ("face", ["face"]),
    ("eyes", ["left_eye_region", "right_eye_region", "eye_region", "left_eyeball", "right_eyeball"]),
    ("nose", ["nose"]),
    ("mouth", ["lips"]),
    ("ears", ["left_ear", "right_ear"]),
]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("masks", help="FLAME_masks.pkl")
    parser.add_argument("-o", "--output", required=True)
    parser.add_argument("--num-vertices", type=int, default=5023)
    parser.add_argument("--name", default="flame")
    parser.add_argument("--keep-all", action="store_true")
    parser.add_argument("--into", help="existing descriptor to add the regions to")
    args = parser.parse_args()
    try:
        import numpy  # pickle needs it to rebuild the arrays of the real FLAME_masks.pkl
    except ImportError:
        numpy = None  # a pickle of plain lists still works
    with open(args.masks, "rb") as f:
        try:
            masks = pickle.load(f, encoding="latin1")
        except ModuleNotFoundError as e:
            sys.exit(f"error: {args.masks}: needs the module {e.name!r} to unpickle; FLAME_masks.pkl "
                     "stores numpy arrays, so numpy is required: install python3-numpy "
                     "(apt) or `python3 -m pip install numpy`")
        except Exception as e:  # a truncated or foreign file
            sys.exit(f"error: {args.masks}: cannot unpickle: {e}")
    if not isinstance(masks, dict):
        sys.exit(f"error: {args.masks}: expected a dict of vertex-id arrays, found {type(masks)}")
    ids = {}
    for key, value in masks.items():
        if numpy is not None:
            flat = [int(v) for v in numpy.asarray(value).reshape(-1)]
        else:
            flat = [int(v) for v in value]
        bad = [v for v in flat if v < 0 or v >= args.num_vertices]
        if bad:
            sys.exit(f"error: {args.masks}: mask {key!r} has vertex id {bad[0]} outside "
                     f"[0, {args.num_vertices}) (wrong --num-vertices?)")
        ids[key] = flat
    regions = {}
    for region, sources in MAPPING:
        present = [s for s in sources if s in ids]
        if not present:
            print(f"warning: no FLAME mask for region {region!r} (looked for {sources})",
                  file=sys.stderr)
            continue
        regions[region] = sorted(set(v for s in present for v in ids[s]))
    if args.keep_all:
        for key in sorted(ids):
            regions["flame_" + key] = sorted(set(ids[key]))
    if len(regions) > 32:
        sys.exit("error: more than 32 regions")
    if args.into:
        with open(args.into) as f:
            descriptor = json.load(f)
        if descriptor.get("num_vertices") != args.num_vertices:
            sys.exit(f"error: {args.into}: num_vertices {descriptor.get('num_vertices')} != "
                     f"{args.num_vertices}")
        descriptor.setdefault("regions", {}).update(regions)
    else:
        descriptor = {"name": args.name, "num_vertices": args.num_vertices, "regions": regions}
    with open(args.output, "w") as f:
        json.dump(descriptor, f)
    for region, vertices in regions.items():
        print(f"{region}: {len(vertices)} vertices")


if __name__ == "__main__":
    main()
