"""Shared steps of the converters from a baseline's published files to a topology descriptor.

Imported by tddfa_to_json.py, deep3d_to_json.py and prnet_to_json.py (installed beside them in
share/ssme/regions/converters). A descriptor (protocol 5.14 of docs/protocol.md) gets:
  - keypoints7: the iBUG 68 landmarks 36, 39, 42, 45, 33, 48, 54 (0-based) of the method's own
    68-landmark vertex list, as vertices (protocol 3.1 order);
  - regions: by label transfer from the synthetic GT face (`ssme_topology transfer`,
    regions/topology_transfer.h) onto the method's neutral mesh, given those 7 keypoints;
  - triangles: the method's own triangle list.
Needs numpy. Python's standard library does the rest (json, subprocess, tempfile).
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile

# protocol 3.1 order: right-eye outer, right-eye inner, left-eye inner, left-eye outer, subnasale,
# right mouth corner, left mouth corner (the subject's right), as 0-based iBUG 68 indices.
NOW_IBUG = [36, 39, 42, 45, 33, 48, 54]


def fail(message):
    """Stops the converter with a one-line message (exit 1, as the FLAME converters)."""
    sys.exit(f"error: {message}")


def import_numpy(what):
    try:
        import numpy
    except ImportError:
        fail(f"numpy is required to read {what}; install python3-numpy (apt) or "
             "`python3 -m pip install numpy`")
    return numpy


def integer_ids(numpy, values, source, what):
    """values (any numeric array) as a flat int64 array; refuses fractions (a wrong file)."""
    array = numpy.asarray(values)
    if array.dtype.kind not in "iuf" or array.size == 0:
        fail(f"{source}: {what} is not a numeric array (dtype {array.dtype}, size {array.size})")
    flat = array.reshape(-1)
    rounded = numpy.rint(flat)
    if array.dtype.kind == "f" and not numpy.all(rounded == flat):
        fail(f"{source}: {what} holds non-integer values (e.g. {flat[rounded != flat][0]})")
    return rounded.astype(numpy.int64)


def keypoints7_from_landmarks(landmark_vertices, num_vertices, source):
    """The 7 NoW vertex ids out of 68 iBUG landmark vertex ids (0-based)."""
    if len(landmark_vertices) != 68:
        fail(f"{source}: {len(landmark_vertices)} landmarks, 68 (iBUG) expected")
    keypoints = [int(landmark_vertices[i]) for i in NOW_IBUG]
    for ibug, v in zip(NOW_IBUG, keypoints):
        if v < 0 or v >= num_vertices:
            fail(f"{source}: landmark {ibug} is vertex {v}, outside [0, {num_vertices})")
    if len(set(keypoints)) != 7:
        fail(f"{source}: the NoW landmarks {NOW_IBUG} are not 7 distinct vertices: {keypoints}")
    return keypoints


def check_triangles(numpy, triangles, num_vertices, source):
    """triangles as an (M, 3) int64 array with ids in [0, num_vertices)."""
    triangles = numpy.asarray(triangles, dtype=numpy.int64)
    if triangles.ndim != 2 or triangles.shape[1] != 3 or triangles.shape[0] == 0:
        fail(f"{source}: triangles of shape {triangles.shape}, (M, 3) expected")
    if triangles.min() < 0 or triangles.max() >= num_vertices:
        fail(f"{source}: triangle vertex ids span [{triangles.min()}, {triangles.max()}], outside "
             f"[0, {num_vertices}) (1-based ids where 0-based are expected, or the wrong file?)")
    return triangles


def is_mirrored(numpy, vertices, keypoints):
    """Whether the mesh is a mirror image of a right-handed face (e.g. image axes, y down).

    The eye axis (towards the subject's left) crossed with the mouth-to-eyes direction points out
    of the face in a right-handed frame, which is where the subnasale stands out from the plane
    of the other six keypoints (by about 25 mm on a human face).
    """
    p = numpy.asarray(vertices, dtype=float)[keypoints]
    eye_right, eye_left = (p[0] + p[1]) / 2, (p[2] + p[3]) / 2
    out = numpy.cross(eye_left - eye_right, (eye_left + eye_right) / 2 - (p[5] + p[6]) / 2)
    nose = p[4] - numpy.mean(p[[0, 1, 2, 3, 5, 6]], axis=0)
    return float(numpy.dot(out, nose)) < 0


def write_obj(path, vertices, triangles):
    with open(path, "w") as f:
        f.writelines("v {:.9g} {:.9g} {:.9g}\n".format(*v) for v in vertices)
        f.writelines("f {} {} {}\n".format(a + 1, b + 1, c + 1) for a, b, c in triangles)


def find_ssme_topology(explicit):
    """The ssme_topology program: --ssme-topology, else on PATH, else the build tree beside this
    script's repository (build/release/bin), else the install tree (PREFIX/bin, the script being
    in PREFIX/share/ssme/regions/converters)."""
    if explicit:
        return explicit
    found = shutil.which("ssme_topology")
    if found:
        return found
    here = os.path.dirname(os.path.abspath(__file__))
    for candidate in (os.path.join(here, "..", "build", "release", "bin", "ssme_topology"),
                      os.path.join(here, "..", "..", "..", "..", "bin", "ssme_topology")):
        if os.access(candidate, os.X_OK):
            return os.path.normpath(candidate)
    fail("ssme_topology not found (on PATH, in build/release/bin or PREFIX/bin): give "
         "--ssme-topology PROGRAM, or --no-regions for a descriptor without regions")


def transfer_regions(program, vertices, triangles, keypoints, name, source):
    """Regions of the mesh by `ssme_topology transfer` with the 7 keypoint vertices given.

    Prints the program's report (alignment and registration RMS, region sizes) for the user to
    judge. Returns the regions in the transfer's order.
    """
    with tempfile.TemporaryDirectory(prefix="ssme_convert_") as work:
        mesh = os.path.join(work, "neutral.obj")
        out = os.path.join(work, "transfer.json")
        write_obj(mesh, vertices, triangles)
        command = [program, "transfer", "--mesh", mesh, "--keypoints",
                   ",".join(str(k) for k in keypoints), "--name", name, "--out", out]
        try:
            result = subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                    text=True)
        except OSError as e:
            fail(f"cannot run {program}: {e}")
        if result.returncode != 0:
            fail(f"{source}: the label transfer failed ({program} exited {result.returncode}): "
                 f"{result.stderr.strip()}")
        sys.stdout.write("".join("  transfer: " + line + "\n"
                                 for line in result.stdout.splitlines()))
        with open(out) as f:
            transferred = json.load(f)
    if transferred.get("num_vertices") != len(vertices):
        fail(f"{program} wrote {transferred.get('num_vertices')} vertices, not {len(vertices)}")
    return transferred.get("regions", {})


def descriptor_text(descriptor):
    """The layout of the shipped descriptors (io/dataset_json.cc TopologyJsonText): one key per
    line, one region per line, arrays compact."""
    def compact(value):
        return json.dumps(value, separators=(",", ":"))
    lines = ["{", f'  "name": {json.dumps(descriptor["name"])},',
             f'  "num_vertices": {descriptor["num_vertices"]},']
    regions = descriptor["regions"]
    if regions:
        lines.append('  "regions": {')
        lines.append(",\n".join(f"    {json.dumps(r)}: {compact(v)}" for r, v in regions.items()))
        lines.append("  }" + ("," if len(descriptor) > 3 else ""))
    else:
        lines.append('  "regions": {}' + ("," if len(descriptor) > 3 else ""))
    if "keypoints7" in descriptor:
        lines.append('  "keypoints7": [')
        lines.append(",\n".join(f"    {compact(k)}" for k in descriptor["keypoints7"]))
        lines.append("  ]" + ("," if "triangles" in descriptor else ""))
    if "triangles" in descriptor:
        lines.append(f'  "triangles": {compact(descriptor["triangles"])}')
    return "\n".join(lines) + "\n}\n"


def add_output_arguments(parser, default_name):
    parser.add_argument("-o", "--output", required=True, help="the descriptor to write")
    parser.add_argument("--name", default=default_name, help="the descriptor's name")
    parser.add_argument("--ssme-topology", metavar="PROGRAM",
                        help="the ssme_topology program for the regions (default: on PATH, "
                             "build/release/bin or PREFIX/bin)")
    parser.add_argument("--no-regions", action="store_true",
                        help="skip the label transfer: a descriptor without regions (a "
                             "prediction topology without regions models none, protocol 2.8)")
    parser.add_argument("--mesh-out", metavar="OBJ",
                        help="also write the neutral mesh the regions were transferred onto")


def finish(args, numpy, num_vertices, vertices, triangles, keypoints, source,
           list_triangles=True):
    """Transfers the regions onto the neutral mesh (vertices, triangles) unless --no-regions
    (then `vertices` may be None), then writes the descriptor: keypoints7 as the given vertices,
    the triangles when `list_triangles`."""
    regions = {}
    if vertices is not None:
        vertices = numpy.asarray(vertices, dtype=float)
        if is_mirrored(numpy, vertices, keypoints):
            # The transfer aligns by a similarity, which cannot undo a reflection (protocol
            # 3.2); mirroring the copy it sees changes no vertex id.
            print(f"{source}: the neutral mesh is a mirror image (image axes): y negated for "
                  "the transfer")
            vertices = vertices * numpy.array([1.0, -1.0, 1.0])
        if args.mesh_out:
            write_obj(args.mesh_out, vertices, triangles)
    if args.no_regions:
        print("warning: --no-regions: the descriptor declares no region", file=sys.stderr)
    else:
        program = find_ssme_topology(args.ssme_topology)
        regions = transfer_regions(program, vertices, triangles, keypoints, args.name, source)
    descriptor = {"name": args.name, "num_vertices": num_vertices, "regions": regions,
                  "keypoints7": [{"vertex": int(k)} for k in keypoints]}
    if list_triangles:
        descriptor["triangles"] = [[int(a), int(b), int(c)] for a, b, c in triangles]
    with open(args.output, "w") as f:
        f.write(descriptor_text(descriptor))
    sizes = ", ".join(f"{r} {len(v)}" for r, v in regions.items()) or "none"
    listed = f"{len(triangles)} triangles" if list_triangles else "no triangles"
    print(f"wrote {args.output}: \"{args.name}\", {num_vertices} vertices, {listed}, keypoints7 "
          f"vertices {keypoints}, regions: {sizes}")
