#!/usr/bin/env python3
"""Deep3DFaceRecon / HRN's BFM_model_front.mat -> topology descriptor (protocol 5.14).

    python3 deep3d_to_json.py BFM/BFM_model_front.mat -o bfm_front.json [--name bfm_front]
        [--ssme-topology PROGRAM] [--no-regions] [--mesh-out neutral.obj]

BFM_model_front.mat is the BFM 2009 front face that Deep3DFaceRecon_pytorch's util/load_mats.py
(transferBFM09) writes from the user's 01_MorphableModel.mat, and that HRN reads from
assets/3dmm_assets/BFM (both models/bfm.py, ParametricFaceModel). Read as models/bfm.py reads it
(sicxu/Deep3DFaceRecon_pytorch at 9167c713; youngLBW/HRN at 58833698):
  'meanshape'  1 x 3N (N = 35709), vertex j at meanshape[3j:3j+3] (reshape([-1, 3]));
  'tri'        F x 3 triangles, 1-based (MATLAB): face_buf = tri - 1 (F = 70789), the triangles of
               every mesh both write (HRN's *_hrn_mid_mesh.obj: face_buf + 1);
  'keypoints'  1 x 68 iBUG landmark vertices, 1-based: keypoints = squeeze(keypoints) - 1.
keypoints7 are the vertices of iBUG 36, 39, 42, 45, 33, 48, 54; the regions are transferred
onto the mean shape. The repository's BFM/facemodel_info.mat holds the same 'tri' and
'keypoints' but no 'meanshape': with it only --no-regions works.

The mean shape is BFM data: neither the .mat nor a descriptor made from it may be redistributed.
Needs numpy and scipy (scipy.io.loadmat; Debian: python3-scipy).
"""
import argparse
import os
import sys

sys.dont_write_bytecode = True  # no __pycache__ beside the converters (source or install tree)
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import converter_common as common  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("model", help="BFM_model_front.mat (Deep3DFaceRecon BFM/, HRN "
                                      "assets/3dmm_assets/BFM/)")
    common.add_output_arguments(parser, "bfm_front")
    args = parser.parse_args()
    numpy = common.import_numpy("BFM_model_front.mat")
    try:
        from scipy.io import loadmat
    except ImportError:
        common.fail("scipy is required to read .mat files; install python3-scipy (apt) or "
                    "`python3 -m pip install scipy`")
    try:
        model = loadmat(args.model)
    except Exception as e:  # scipy raises several types for a missing or foreign file
        common.fail(f"{args.model}: cannot read as a MATLAB file: {e}")
    for key in ("tri", "keypoints"):
        if key not in model:
            common.fail(f"{args.model}: no {key!r} (keys: "
                        f"{sorted(k for k in model if not k.startswith('__'))})")

    vertices = None
    if "meanshape" in model:
        shape = numpy.asarray(model["meanshape"], dtype=float).reshape(-1)
        if shape.size == 0 or shape.size % 3 or not numpy.all(numpy.isfinite(shape)):
            common.fail(f"{args.model}: 'meanshape' has {shape.size} values, not 3 finite values "
                        "per vertex")
        vertices = shape.reshape(-1, 3)
        num_vertices = len(vertices)
    elif not args.no_regions:
        common.fail(f"{args.model}: no 'meanshape' (facemodel_info.mat?): the regions need it; "
                    "give BFM_model_front.mat, or --no-regions")

    tri = common.integer_ids(numpy, model["tri"], args.model, "'tri'")
    if tri.size % 3:
        common.fail(f"{args.model}: 'tri' has {tri.size} entries, not F x 3")
    tri = tri.reshape(-1, 3)
    if vertices is None:
        num_vertices = int(tri.max())  # 1-based: the largest id is the last vertex
    if tri.min() < 1:
        common.fail(f"{args.model}: 'tri' holds vertex id {tri.min()}; MATLAB's ids start at 1")
    triangles = common.check_triangles(numpy, tri - 1, num_vertices, f"{args.model} 'tri'")

    keypoints_1 = common.integer_ids(numpy, model["keypoints"], args.model, "'keypoints'")
    if keypoints_1.min() < 1:
        common.fail(f"{args.model}: 'keypoints' holds vertex id {keypoints_1.min()}; MATLAB's "
                    "ids start at 1")
    keypoints = common.keypoints7_from_landmarks(keypoints_1 - 1, num_vertices, args.model)
    common.finish(args, numpy, num_vertices, vertices, triangles, keypoints, args.model)


if __name__ == "__main__":
    main()
