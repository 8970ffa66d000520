#!/usr/bin/env bash
# tests/regions/topology_cli.sh SSME_TOPOLOGY VALIDATE_TOPOLOGY WORK_DIR
# Runs the real ssme_topology program: the reference mesh it writes, transfers onto it from an
# OBJ (given keypoints) and from a Multiface-style .bin with --triangles (automatic), each
# descriptor checked by validate_topology against the mesh; then the exit codes of usage errors
# (2) and invalid inputs (3, the message naming the file), and that a failed run leaves no
# descriptor behind.
set -uo pipefail
if [ $# -ne 3 ]; then
  echo "usage: topology_cli.sh SSME_TOPOLOGY VALIDATE_TOPOLOGY WORK_DIR" >&2
  exit 2
fi
TOPOLOGY=$1 VALIDATE=$2 WORK=$3
rm -rf "$WORK"
mkdir -p "$WORK"
cd "$WORK" || exit 1
failures=0

fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}

# expect CODE PATTERN ARGS...: ssme_topology ARGS exits with CODE; PATTERN (grep -F) appears in
# its stderr (for failures) or stdout (for success).
expect() {
  local code=$1 pattern=$2
  shift 2
  timeout 300 "$TOPOLOGY" "$@" >out.txt 2>err.txt
  local got=$?
  if [ "$got" -ne "$code" ]; then
    fail "ssme_topology $* exited $got, expected $code"
    cat out.txt err.txt >&2
    return
  fi
  local where=err.txt
  [ "$code" -eq 0 ] && where=out.txt
  if ! grep -qF -- "$pattern" "$where"; then
    fail "ssme_topology $*: '$pattern' not in its output"
    cat out.txt err.txt >&2
  fi
}

expect 0 "wrote ref.obj" reference --out ref.obj
[ -s ref.obj ] || fail "reference: ref.obj not written"

# Given keypoints (the reference's own NoW vertices): the descriptor keeps them as vertices.
expect 0 "alignment: 7 keypoints" transfer --mesh ref.obj --keypoints 33,133,362,263,2,61,291 \
  --name gt_copy --out out/gt_copy.json
"$VALIDATE" out/gt_copy.json --mesh ref.obj >validate.txt 2>&1 || {
  fail "validate_topology rejects out/gt_copy.json"
  cat validate.txt >&2
}
grep -qF '{"vertex":33}' out/gt_copy.json || fail "gt_copy.json: keypoint vertex 33 missing"
grep -q '"triangles"' out/gt_copy.json && fail "gt_copy.json lists triangles without --write-triangles"

# A Multiface-style .bin (float32 V x 3) with the triangles of an OBJ: automatic alignment, the
# descriptor lists the triangles.
python3 - <<'EOF' || fail "could not write ref.bin"
import struct
with open("ref.obj") as f, open("ref.bin", "wb") as out:
    for line in f:
        if line.startswith("v "):
            out.write(struct.pack("<3f", *map(float, line.split()[1:4])))
EOF
expect 0 "alignment: automatic" transfer --mesh ref.bin --triangles ref.obj --name bin_copy \
  --out bin_copy.json
grep -q '"triangles"' bin_copy.json || fail "bin_copy.json lists no triangles"
"$VALIDATE" bin_copy.json --mesh ref.bin >validate.txt 2>&1 || {
  fail "validate_topology rejects bin_copy.json"
  cat validate.txt >&2
}

# Usage errors: exit 2.
expect 2 "name" transfer --mesh ref.obj --out x.json
expect 2 "7 needed" transfer --mesh ref.obj --keypoints 1,2,3 --name x --out x.json
expect 2 "--triangles" transfer --mesh ref.bin --name x --out x.json
expect 2 "go together" transfer --mesh ref.obj --reference-mesh ref.obj --name x --out x.json
expect 2 "" transfer --mesh ref.obj --name x --out x.json --no-such-option
expect 2 "" --mesh ref.obj

# Invalid inputs: exit 3, naming the file.
expect 3 "missing.obj" transfer --mesh missing.obj --name x --out x.json
expect 3 "ref.obj" transfer --mesh ref.obj --keypoints 33,133,362,263,2,61,99999 --name x \
  --out x.json
expect 3 "same vertex" transfer --mesh ref.obj --keypoints 33,133,362,263,2,61,33 --name x \
  --out x.json
expect 3 "NoW order" transfer --mesh ref.obj --keypoints 263,362,133,33,2,291,61 --name x \
  --out x.json
printf 'v 0 0 0\nv 1 0 0\nv 2 0 0\nv 3 0 0\nf 1 2 3\nf 2 3 4\n' >line.obj
expect 3 "line.obj: degenerate mesh" transfer --mesh line.obj --name x --out x.json
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' >small.obj
expect 3 "small.obj" transfer --mesh ref.bin --triangles small.obj --name x --out x.json
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 5\n' >bad.obj
expect 3 "bad.obj" transfer --mesh bad.obj --name x --out x.json
[ -e x.json ] && fail "a failed run wrote x.json"

if [ "$failures" -ne 0 ]; then
  echo "topology_cli: $failures failure(s)" >&2
  exit 1
fi
echo "topology_cli: all cases passed"
