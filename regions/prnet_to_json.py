#!/usr/bin/env python3
"""PRNet / SADRNet UV files -> topology descriptor (protocol 5.14).

    python3 prnet_to_json.py PRNet/Data/uv-data -o prnet.json [--name prnet]
        [--ssme-topology PROGRAM] [--no-regions] [--mesh-out neutral.obj] [--resolution 256]

The folder is PRNet's Data/uv-data or SADRNet's data/uv_data (the same files). Read as PRNet's
api.py reads them (YadiraF/PRNet at fc12fe5e):
  face_ind.txt   (line 38) the position-map pixels kept as vertices: vertex i of a PRNet mesh is
                 pos.reshape(256 * 256, 3)[face_ind[i]] (get_vertices, lines 151-152), i.e. the
                 pixel in row face_ind[i] // 256, column face_ind[i] % 256: 43867 vertices;
  triangles.txt  (line 39) ntri x 3 vertex ids, the triangles of every mesh PRNet writes;
  uv_kpt_ind.txt (line 37) 2 x 68: row 0 the column (u, x), row 1 the row (v, y) of each iBUG
                 landmark's pixel (get_landmarks, line 140:
                 pos[uv_kpt_ind[1, :], uv_kpt_ind[0, :]]), so landmark k is the vertex i with
                 face_ind[i] = uv_kpt_ind[1, k] * 256 + uv_kpt_ind[0, k];
  canonical_vertices.npy  43867 x 3, PRNet's mean face (used by utils/estimate_pose.py) in image
                 axes (y down), the neutral mesh the regions are transferred onto.
keypoints7 are the vertices of iBUG 36, 39, 42, 45, 33, 48, 54. Without triangles.txt (it is
large and some copies lack it) the descriptor has no triangles (predictions bring theirs) and the
transfer triangulates the pixel grid the way SADRNet's get_uv_triangles does
(src/dataset/uv_face.py): for each kept pixel (r, c), the triangle (r, c), (r + 1, c), (r, c + 1)
and the triangle (r, c), (r, c + 1), (r - 1, c + 1) when their pixels are kept.
"""
import argparse
import os
import sys

sys.dont_write_bytecode = True  # no __pycache__ beside the converters (source or install tree)
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import converter_common as common  # noqa: E402


def load_text(numpy, path):
    try:
        return numpy.loadtxt(path, ndmin=2)
    except (OSError, ValueError) as e:
        common.fail(f"{path}: cannot read: {e}")


def grid_triangles(face_ind, resolution):
    """The kept pixels' grid triangulation (SADRNet's get_uv_triangles rule), as vertex ids."""
    vertex_of = {int(p): i for i, p in enumerate(face_ind)}
    triangles = []
    for p, i in vertex_of.items():
        r, c = divmod(p, resolution)
        if c + 1 >= resolution:
            continue
        right = vertex_of.get(p + 1)
        if right is None:
            continue
        below = vertex_of.get(p + resolution) if r + 1 < resolution else None
        if below is not None:
            triangles.append((i, below, right))
        above_right = vertex_of.get(p - resolution + 1) if r > 0 else None
        if above_right is not None:
            triangles.append((i, right, above_right))
    return triangles


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("uv_data", help="PRNet's Data/uv-data (or SADRNet's data/uv_data) folder")
    parser.add_argument("--resolution", type=int, default=256,
                        help="side of the position map (PRNet's resolution_op)")
    common.add_output_arguments(parser, "prnet")
    args = parser.parse_args()
    numpy = common.import_numpy("PRNet's UV files")
    res = args.resolution

    face_ind_path = os.path.join(args.uv_data, "face_ind.txt")
    face_ind = common.integer_ids(numpy, load_text(numpy, face_ind_path), face_ind_path,
                                  "face_ind")
    if face_ind.min() < 0 or face_ind.max() >= res * res:
        common.fail(f"{face_ind_path}: pixel ids span [{face_ind.min()}, {face_ind.max()}], "
                    f"outside the {res} x {res} position map (--resolution?)")
    if len(numpy.unique(face_ind)) != len(face_ind):
        common.fail(f"{face_ind_path}: a pixel is listed twice")
    num_vertices = len(face_ind)
    vertex_of = {int(p): i for i, p in enumerate(face_ind)}

    kpt_path = os.path.join(args.uv_data, "uv_kpt_ind.txt")
    kpt = load_text(numpy, kpt_path)
    if kpt.shape != (2, 68):
        common.fail(f"{kpt_path}: shape {kpt.shape}, 2 x 68 (row 0 u, row 1 v) expected")
    kpt = common.integer_ids(numpy, kpt, kpt_path, "uv_kpt_ind").reshape(2, 68)
    if kpt.min() < 0 or kpt.max() >= res:
        common.fail(f"{kpt_path}: pixel coordinates outside [0, {res})")
    landmarks = []
    for k in range(68):
        pixel = int(kpt[1, k]) * res + int(kpt[0, k])
        if pixel not in vertex_of:
            common.fail(f"{kpt_path}: landmark {k} at u {kpt[0, k]}, v {kpt[1, k]} (pixel "
                        f"{pixel}) is not a pixel of {face_ind_path}")
        landmarks.append(vertex_of[pixel])
    keypoints = common.keypoints7_from_landmarks(landmarks, num_vertices, kpt_path)

    triangles_path = os.path.join(args.uv_data, "triangles.txt")
    if os.path.exists(triangles_path):
        triangles = common.check_triangles(
            numpy, common.integer_ids(numpy, load_text(numpy, triangles_path), triangles_path,
                                      "triangles").reshape(-1, 3), num_vertices, triangles_path)
        list_triangles = True
    else:
        print(f"warning: {triangles_path} not found: no triangles in the descriptor; the "
              "transfer uses the pixel grid's triangles", file=sys.stderr)
        triangles = numpy.asarray(grid_triangles(face_ind, res), dtype=numpy.int64)
        list_triangles = False

    canonical_path = os.path.join(args.uv_data, "canonical_vertices.npy")
    vertices = None
    if not args.no_regions or os.path.exists(canonical_path):
        try:
            vertices = numpy.load(canonical_path)
        except (OSError, ValueError) as e:
            common.fail(f"{canonical_path}: cannot read: {e} (--no-regions skips the regions)")
        if vertices.shape != (num_vertices, 3):
            common.fail(f"{canonical_path}: shape {vertices.shape}, ({num_vertices}, 3) expected "
                        f"(one point per pixel of {face_ind_path})")
    common.finish(args, numpy, num_vertices, vertices, triangles, keypoints, canonical_path,
                  list_triangles)


if __name__ == "__main__":
    main()
