#!/usr/bin/env bash
# python/tests/install_routes.sh PYTHON SOURCE_DIR BUILD_DIR WORK_DIR
# The two documented ways to install the Python package (docs/python.md), each followed by an
# import outside the source and build trees that reads a shipped descriptor and computes a metric:
#   1. pip: PYTHON -m venv --system-site-packages VENV; VENV/bin/pip install --no-build-isolation
#      SOURCE_DIR (Debian 12's pip refuses to install into the system Python, PEP 668). The module
#      is built in BUILD_DIR (SSME_CMAKE_BUILD_DIR), which the test run has just built.
#   2. cmake --install BUILD_DIR --prefix PREFIX, with PYTHONPATH=PREFIX/<SSME_PYTHON_INSTALL_DIR>.
set -euo pipefail
# The package under test only: not a build tree on PYTHONPATH, not another descriptor folder.
unset PYTHONPATH SSME_REGIONS_DIR
PYTHON=$1 SOURCE=$2 BUILD=$3 WORK=$4
rm -rf "$WORK"
mkdir -p "$WORK"
cd "$WORK"

check_import() {  # check_import PYTHON: import ssme from $WORK and use it
  "$1" - <<'PY'
import numpy as np
import ssme
topology = ssme.load_topology("synthetic_gt")
assert topology.num_vertices == 7614, topology
xs = np.linspace(-1000, 1000, 5)
x, y = np.meshgrid(xs, xs)
plane = np.stack([x.ravel(), y.ravel(), np.full(25, 1000.0)], axis=1)
triangles = [(j * 5 + i, j * 5 + i + 1, j * 5 + i + 6) for j in range(4) for i in range(4)]
triangles += [(j * 5 + i, j * 5 + i + 6, j * 5 + i + 5) for j in range(4) for i in range(4)]
frames = np.stack([plane + [t, 0, 0] for t in range(4)])
camera = ssme.PinholeCamera(K=[[100, 0, 15.5], [0, 100, 11.5], [0, 0, 1]], image_size=(32, 24))
result = ssme.compute_ssme(frames, triangles, camera, frames * [1, 1, 1], triangles, camera,
                           windows=2)
assert result["regions"]["face"]["ssme"] == 0.0, result["regions"]["face"]
print("import ssme:", ssme.__file__, "version", ssme.__version__)
PY
}

echo "[install] pip route" >&2
"$PYTHON" -m venv --system-site-packages venv
SSME_CMAKE_BUILD_DIR="$BUILD" venv/bin/pip install --quiet --no-build-isolation --no-deps \
  "$SOURCE"
check_import venv/bin/python
case "$(venv/bin/python -c 'import ssme; print(ssme.__file__)')" in
  "$WORK"/venv/*) ;;
  *) echo "install_routes: the venv imported ssme from outside the venv" >&2; exit 1 ;;
esac

echo "[install] cmake --install route" >&2
cmake --install "$BUILD" --prefix "$WORK/prefix" >/dev/null
PYDIR=$(sed -n 's/^SSME_PYTHON_INSTALL_DIR:STRING=//p' "$BUILD/CMakeCache.txt")
PYTHONPATH="$WORK/prefix/$PYDIR" check_import "$PYTHON"
test -f "$WORK/prefix/share/doc/ssme_benchmark/python.md"
echo "[install] both routes import ssme" >&2
