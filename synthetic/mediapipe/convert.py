#!/usr/bin/env python3
"""Reproducible conversion of the MediaPipe canonical face model (Apache-2.0) for the synthetic set.

Source: the npm package @mediapipe/face_mesh (pinned version and integrity hash below).
  face_mesh_solution_packed_assets.data packs, at the byte range that
  face_mesh_solution_packed_assets_loader.js lists for
  .../face_geometry/data/geometry_pipeline_metadata_landmarks.binarypb, a GeometryPipelineMetadata
  protobuf (mediapipe/modules/face_geometry/protos/geometry_pipeline_metadata.proto):
    GeometryPipelineMetadata { Mesh3d canonical_mesh = 1; ... }
    Mesh3d { VertexType vertex_type = 1; PrimitiveType primitive_type = 2;
             repeated float vertex_buffer = 3 [packed]; repeated uint32 index_buffer = 4 [packed]; }
  with vertex_type VERTEX_PT: 5 floats per vertex (x y z u v), x y z in centimetres.
  face_mesh.js holds the published landmark groups (FACEMESH_LIPS, FACEMESH_LEFT_EYE, ...) as
  edge lists.

Outputs (committed; the build never needs the network):
  canonical_face.obj       468 vertices in mm (x to the subject's left, y up, z out of the face),
                           "vt" texture coordinates, 898 triangles
  landmark_groups.json     vertex sets of the landmark groups (sorted unique ids)
  canonical_face_data.cc   the same mesh and groups as C++ arrays for the ssme_synthetic library

Usage: python3 convert.py [--tarball FILE]   (default: runs `npm pack` in a temporary folder)
Python 3 standard library only.
"""

import argparse
import base64
import hashlib
import json
import os
import re
import struct
import subprocess
import sys
import tarfile
import tempfile

PACKAGE = "@mediapipe/face_mesh"
VERSION = "0.4.1657299874"
INTEGRITY = ("sha512-Jdza+77HjDH4SQ6/DAYmnKUYdh2fU1GbhuGqXZbkK5rnJKpZLZe5KQeJmwUq9dmkYkCPSq4oe9vmcu"
             "veRPpwag==")
ASSET = "geometry_pipeline_metadata_landmarks.binarypb"
GROUPS = ["FACEMESH_LIPS", "FACEMESH_LEFT_EYE", "FACEMESH_LEFT_EYEBROW", "FACEMESH_RIGHT_EYE",
          "FACEMESH_RIGHT_EYEBROW", "FACEMESH_FACE_OVAL"]
HERE = os.path.dirname(os.path.abspath(__file__))


def fail(message):
    sys.exit("convert.py: " + message)


def fetch_tarball(workdir):
    package_spec = f"{PACKAGE}@{VERSION}"
    out = subprocess.run(["npm", "pack", package_spec, "--json"], cwd=workdir, check=True,
                         capture_output=True, text=True).stdout
    info = json.loads(out)[0]
    if info.get("version") != VERSION:
        fail(f"npm returned version {info.get('version')}, expected {VERSION}")
    if info.get("integrity") != INTEGRITY:
        fail(f"npm reports integrity {info.get('integrity')}, expected {INTEGRITY}")
    return os.path.join(workdir, info["filename"])


def check_integrity(path):
    digest = hashlib.sha512(open(path, "rb").read()).digest()
    actual = "sha512-" + base64.b64encode(digest).decode()
    if actual != INTEGRITY:
        fail(f"{path}: sha512 {actual} does not match the pinned {INTEGRITY}")


# --- minimal protobuf wire-format decoder -------------------------------------------------------
def read_varint(data, pos):
    value, shift = 0, 0
    while True:
        if pos >= len(data):
            fail(f"protobuf: truncated varint at byte {pos}")
        byte = data[pos]
        pos += 1
        value |= (byte & 0x7F) << shift
        if not byte & 0x80:
            return value, pos
        shift += 7
        if shift > 63:
            fail(f"protobuf: varint too long at byte {pos}")


def fields(data):
    """Yields (field number, wire type, value) of a message; value is bytes for wire type 2."""
    pos = 0
    while pos < len(data):
        key, pos = read_varint(data, pos)
        number, wire = key >> 3, key & 7
        if wire == 0:
            value, pos = read_varint(data, pos)
        elif wire == 1:
            value, pos = data[pos:pos + 8], pos + 8
        elif wire == 2:
            length, pos = read_varint(data, pos)
            value, pos = data[pos:pos + length], pos + length
        elif wire == 5:
            value, pos = data[pos:pos + 4], pos + 4
        else:
            fail(f"protobuf: unsupported wire type {wire} at byte {pos}")
        if pos > len(data):
            fail("protobuf: truncated field")
        yield number, wire, value


def decode_canonical_mesh(blob):
    meshes = [v for n, w, v in fields(blob) if n == 1 and w == 2]
    if len(meshes) != 1:
        fail(f"expected one canonical_mesh, found {len(meshes)}")
    vertex_buffer, index_buffer = [], []
    for number, wire, value in fields(meshes[0]):
        if number in (1, 2) and value != 0:
            fail(f"Mesh3d field {number} = {value}: expected VERTEX_PT / TRIANGLE (0)")
        if number == 3:
            if wire == 2:
                vertex_buffer += struct.unpack(f"<{len(value) // 4}f", value)
            else:
                vertex_buffer += struct.unpack("<f", value)
        elif number == 4:
            if wire == 2:
                pos = 0
                while pos < len(value):
                    index, pos = read_varint(value, pos)
                    index_buffer.append(index)
            else:
                index_buffer.append(value)
    if len(vertex_buffer) % 5 or len(index_buffer) % 3:
        fail("vertex or index buffer length is not a multiple of 5 / 3")
    vertices = [vertex_buffer[5 * i:5 * i + 5] for i in range(len(vertex_buffer) // 5)]
    triangles = [index_buffer[3 * i:3 * i + 3] for i in range(len(index_buffer) // 3)]
    return vertices, triangles


def extract(tarball):
    with tarfile.open(tarball, "r:gz") as tar:
        loader = tar.extractfile("package/face_mesh_solution_packed_assets_loader.js").read().decode()
        packed = tar.extractfile("package/face_mesh_solution_packed_assets.data").read()
        face_mesh_js = tar.extractfile("package/face_mesh.js").read().decode()
    match = re.search(r'"filename":\s*"[^"]*/' + re.escape(ASSET) +
                      r'",\s*"start":\s*(\d+),\s*"end":\s*(\d+)', loader)
    if not match:
        fail(f"{ASSET} is not listed in the loader")
    start, end = int(match.group(1)), int(match.group(2))
    vertices, triangles = decode_canonical_mesh(packed[start:end])

    groups = {}
    for name in GROUPS:
        var = re.search(r'H\("' + name + r'",(\w+)\)', face_mesh_js)
        if not var:
            fail(f"{name} not found in face_mesh.js")
        body = re.search(r"\b" + var.group(1) + r"=(\[\[[0-9,\[\]\s]*\]\])", face_mesh_js)
        if not body:
            fail(f"definition of {name} ({var.group(1)}) not found")
        edges = json.loads(body.group(1))
        groups[name] = sorted({i for edge in edges for i in edge})
    return vertices, triangles, groups


def fmt(x):
    return repr(float(x)) if x != 0 else "0"


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--tarball", help="an already downloaded package tarball")
    parser.add_argument("--out", default=HERE)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tarball = args.tarball or fetch_tarball(tmp)
        check_integrity(tarball)
        vertices, triangles, groups = extract(tarball)
    if len(vertices) != 468 or len(triangles) != 898:
        fail(f"expected 468 vertices / 898 triangles, got {len(vertices)} / {len(triangles)}")
    if any(i >= len(vertices) for t in triangles for i in t):
        fail("triangle index out of range")

    # cm -> mm, rounded through float32 so that the OBJ, the C++ arrays and the reader agree.
    def f32(x):
        return struct.unpack("<f", struct.pack("<f", x))[0]

    mm = [[f32(10.0 * c) for c in v[:3]] for v in vertices]
    uv = [[f32(c) for c in v[3:5]] for v in vertices]
    header = (f"MediaPipe canonical face model, from npm {PACKAGE}@{VERSION} "
              f"({ASSET}), converted by synthetic/mediapipe/convert.py; Apache-2.0, see NOTICE")
    with open(os.path.join(args.out, "canonical_face.obj"), "w", newline="\n") as f:
        f.write(f"# {header}\n# units: mm; x to the subject's left, y up, z out of the face\n")
        for p in mm:
            f.write("v {} {} {}\n".format(*(fmt(c) for c in p)))
        for t in uv:
            f.write("vt {} {}\n".format(*(fmt(c) for c in t)))
        for a, b, c in triangles:
            f.write(f"f {a + 1}/{a + 1} {b + 1}/{b + 1} {c + 1}/{c + 1}\n")
    with open(os.path.join(args.out, "landmark_groups.json"), "w", newline="\n") as f:
        f.write("{\n" + ",\n".join(f'  "{k}": {json.dumps(v)}' for k, v in groups.items()) +
                "\n}\n")

    def array(values, per_line):
        lines = []
        for i in range(0, len(values), per_line):
            lines.append("    " + ", ".join(values[i:i + per_line]) + ",")
        return "\n".join(lines)

    cc = ["// clang-format off",
          f"// Generated by synthetic/mediapipe/convert.py from {PACKAGE}@{VERSION}. Do not edit.",
          "// MediaPipe canonical face model, Apache-2.0 (synthetic/mediapipe/NOTICE).",
          "", '#include "synthetic/canonical_face.h"', "", "namespace ssme::synthetic {", "",
          "const std::array<float, 3 * kCanonicalNumVertices> kCanonicalVerticesMm = {",
          array([repr(float(c)) + "f" for p in mm for c in p], 6), "};", "",
          "const std::array<float, 2 * kCanonicalNumVertices> kCanonicalUv = {",
          array([repr(float(c)) + "f" for p in uv for c in p], 8), "};", "",
          "const std::array<uint32_t, 3 * kCanonicalNumTriangles> kCanonicalTriangles = {",
          array([str(i) for t in triangles for i in t], 18), "};", ""]
    for name, ids in groups.items():
        cc += [f"const std::vector<uint32_t> k{name.title().replace('_', '')} = {{",
               array([str(i) for i in ids], 18), "};", ""]
    cc += ["}  // namespace ssme::synthetic", ""]
    with open(os.path.join(HERE, "..", "canonical_face_data.cc"), "w", newline="\n") as f:
        f.write("\n".join(cc))
    print(f"wrote {len(vertices)} vertices, {len(triangles)} triangles, groups "
          + ", ".join(f"{k}: {len(v)}" for k, v in groups.items()))


if __name__ == "__main__":
    main()
