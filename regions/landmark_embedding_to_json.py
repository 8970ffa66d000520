#!/usr/bin/env python3
"""FLAME landmark embeddings -> keypoints7 of a FLAME topology descriptor (protocol 3.1, 5).

    python3 landmark_embedding_to_json.py landmark_embedding.npy | flame_static_embedding.pkl
        --faces head_template.obj -o flame.json [--into flame.json] [--num-vertices 5023]
        [--name flame] [--landmarks auto|full|static]

landmark_embedding.npy (DECA's data/) is a pickled dict saved with numpy; numpy is required to read
it (the script stops with a clear message without it). DECA's copy also holds torch tensors
("dynamic_lmk_faces_idx", "dynamic_lmk_bary_coords": DECA's FLAME.py calls .long() on them), so a
plain numpy.load needs torch; without torch those entries are read as placeholders (they are not
used here) and only the numpy arrays are kept. Its "full_lmk_faces_idx" (1 x 68) indexes
FLAME's triangle list and "full_lmk_bary_coords" (1 x 68 x 3) gives the barycentric weights of the
68 iBUG landmarks. The triangle list is read from an OBJ with FLAME's face order (DECA's
data/head_template.obj; FLAME's generic_model.pkl needs chumpy, so it is not read here) or from the
"triangles" key of a descriptor (--faces x.json).

The 51-point static embeddings are accepted as well: DECA's "static_lmk_faces_idx" (51) and
"static_lmk_bary_coords" (51 x 3) in the same file, and FLAME's own flame_static_embedding.pkl
(a pickled dict, Python 2 style: read with encoding="latin1"; "lmk_face_idx" (51) and
"lmk_b_coords" (51 x 3)). They leave out the 17 jaw-contour landmarks, which FLAME computes
dynamically from the head pose (DECA's FLAME.py puts the 17 dynamic ones first:
torch.cat([dyn_lmk_faces_idx, lmk_faces_idx], 1)), so their landmark i is iBUG 17 + i: iBUG k is
entry k - 17. `--landmarks auto` (the default) takes the full 68-point embedding when the file has
one, else a static one; `full` or `static` insist on one.

NoW's seven keypoints in protocol 3.1 order are the 0-based iBUG indices
    36 right-eye outer corner (the subject's right eye, on the image left for a frontal view),
    39 right-eye inner, 42 left-eye inner, 45 left-eye outer, 33 subnasale (nose bottom),
    48 right mouth corner, 54 left mouth corner.
"""
import argparse
import json
import pickle
import sys

NOW_IBUG = [36, 39, 42, 45, 33, 48, 54]
# (faces key, barycentric key, landmark count, iBUG index of the first entry), in the order
# `--landmarks auto` tries them.
EMBEDDINGS = {
    "full": [("full_lmk_faces_idx", "full_lmk_bary_coords", 68, 0)],
    "static": [("static_lmk_faces_idx", "static_lmk_bary_coords", 51, 17),  # DECA
               ("lmk_face_idx", "lmk_b_coords", 51, 17)],  # FLAME's flame_static_embedding.pkl
}


class _Placeholder:
    """Stands in for an object whose module (torch) is not installed."""

    def __init__(self, *args, **kwargs):
        pass

    def __setstate__(self, state):
        pass

    def __call__(self, *args, **kwargs):
        return _Placeholder()


class _TorchTolerantUnpickler(pickle.Unpickler):
    def find_class(self, module, name):
        if module == "torch" or module.startswith("torch."):
            return _Placeholder
        return super().find_class(module, name)

    def persistent_load(self, pid):
        return _Placeholder()


def load_embedding(numpy, path):
    """The dict of landmark_embedding.npy, with torch tensors as placeholders if torch is absent,
    or of a pickled dict (flame_static_embedding.pkl)."""
    if path.lower().endswith(".pkl"):
        with open(path, "rb") as f:
            return pickle.load(f, encoding="latin1")
    try:
        return numpy.load(path, allow_pickle=True, encoding="latin1")[()]
    except ModuleNotFoundError as e:
        if not (e.name or "").startswith("torch"):
            raise
    # The .npy layout: magic, header, then (object arrays) one pickle stream.
    with open(path, "rb") as f:
        version = numpy.lib.format.read_magic(f)
        if version == (1, 0):
            _, _, dtype = numpy.lib.format.read_array_header_1_0(f)
        else:
            _, _, dtype = numpy.lib.format.read_array_header_2_0(f)
        if not dtype.hasobject:
            raise ValueError("not a pickled object array")
        return _TorchTolerantUnpickler(f, encoding="latin1").load()[()]


def read_faces(path):
    if path.endswith(".json"):
        with open(path) as f:
            triangles = json.load(f).get("triangles")
        if not triangles:
            sys.exit(f"error: {path}: no \"triangles\" key")
        return [tuple(t) for t in triangles]
    faces = []
    with open(path) as f:
        for line_number, line in enumerate(f, 1):
            if not line.startswith("f "):
                continue
            ids = [int(tok.split("/")[0]) - 1 for tok in line.split()[1:]]
            if len(ids) != 3:
                sys.exit(f"error: {path}:{line_number}: expected a triangle, found {len(ids)} "
                         "corners (FLAME's face list is all triangles)")
            faces.append(tuple(ids))
    return faces


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("embedding", help="landmark_embedding.npy")
    parser.add_argument("--faces", required=True, help="OBJ with FLAME's faces, or a descriptor")
    parser.add_argument("-o", "--output", required=True)
    parser.add_argument("--into", help="existing descriptor to add keypoints7 to")
    parser.add_argument("--num-vertices", type=int, default=5023)
    parser.add_argument("--name", default="flame")
    parser.add_argument("--landmarks", choices=["auto", "full", "static"], default="auto",
                        help="which embedding of the file to use (default: full if present)")
    args = parser.parse_args()
    try:
        import numpy
    except ImportError:
        sys.exit("error: numpy is required to read landmark_embedding.npy (a pickled dict of numpy "
                 "arrays); install python3-numpy")
    try:
        embedding = load_embedding(numpy, args.embedding)
    except Exception as e:
        sys.exit(f"error: {args.embedding}: cannot read: {e}")
    if not isinstance(embedding, dict):
        sys.exit(f"error: {args.embedding}: expected a pickled dict, found {type(embedding).__name__}")
    kinds = ["full", "static"] if args.landmarks == "auto" else [args.landmarks]
    candidates = [c for kind in kinds for c in EMBEDDINGS[kind]]
    present = [c for c in candidates if c[0] in embedding and c[1] in embedding]
    if not present:
        wanted = " or ".join(f"{a!r} + {b!r}" for a, b, _, _ in candidates)
        sys.exit(f"error: {args.embedding}: no {wanted} (keys: {sorted(embedding)})")
    faces_key, bary_key, count, first_ibug = present[0]
    faces_idx = numpy.asarray(embedding[faces_key]).reshape(-1).astype(int)
    bary = numpy.asarray(embedding[bary_key], dtype=float)
    if faces_idx.size != count or bary.size != 3 * count or bary.shape[-1] != 3:
        sys.exit(f"error: {args.embedding}: {faces_key!r} has {faces_idx.size} landmarks and "
                 f"{bary_key!r} the shape {bary.shape}: {count} and ({count}, 3) expected")
    bary = bary.reshape(-1, 3)
    print(f"{args.embedding}: {count}-point embedding {faces_key!r} (entry i = iBUG "
          f"{first_ibug} + i)")
    faces = read_faces(args.faces)
    keypoints = []
    for k, ibug in enumerate(NOW_IBUG):
        face = int(faces_idx[ibug - first_ibug])
        if face < 0 or face >= len(faces):
            sys.exit(f"error: landmark {ibug}: triangle {face} outside the {len(faces)} faces of "
                     f"{args.faces}")
        triangle = [int(v) for v in faces[face]]
        if max(triangle) >= args.num_vertices:
            sys.exit(f"error: {args.faces}: vertex {max(triangle)} >= {args.num_vertices}")
        w = [float(x) for x in bary[ibug - first_ibug]]
        # DECA's float32 weights sum to 1 only up to rounding: renormalise them in double
        # precision (so the descriptor's weights sum to 1), reject anything further off.
        if not abs(sum(w) - 1) <= 1e-3 or min(w) < -1e-6:
            sys.exit(f"error: {args.embedding}: landmark {ibug}: barycentric weights {w} (sum "
                     f"{sum(w)}) are not a point of the triangle")
        w = [x / sum(w) for x in w]
        keypoints.append({"triangle": triangle, "bary": w})
    if args.into:
        with open(args.into) as f:
            descriptor = json.load(f)
        if descriptor.get("num_vertices") != args.num_vertices:
            sys.exit(f"error: {args.into}: num_vertices differs from {args.num_vertices}")
    else:
        descriptor = {"name": args.name, "num_vertices": args.num_vertices, "regions": {}}
    descriptor["keypoints7"] = keypoints
    with open(args.output, "w") as f:
        json.dump(descriptor, f)
    print(f"keypoints7 (iBUG {NOW_IBUG}) written to {args.output}")


if __name__ == "__main__":
    main()
