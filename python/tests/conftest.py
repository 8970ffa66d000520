"""Shared fixtures of the Python package's tests (ctest python_pytest, python/CMakeLists.txt).

The programs come from the environment (SSME_EVAL, SSME_SYNTH: ctest sets them), else from the
build tree the imported package lives in (<build>/python/ssme -> <build>/bin).
"""

import json
import os
import pathlib
import subprocess

import pytest

import ssme

# The demo subset of exe/demo.sh, cut to one sequence of 32 frames so that the suite stays well
# under a minute: every simulated tracker and adapter, with demo.sh's evaluation options.
DEMO_SYNTH_ARGS = ["--size", "demo", "--seed", "1", "--sequences", "1", "--frames", "32"]
DEMO_EVAL_ARGS = ["--cd-every", "10", "--heatmaps", "0,30", "--heatmap-max", "8"]
DEMO_EVAL_OPTIONS = {"cd_every": 10, "heatmaps": (0, 30), "heatmap_max": 8.0}


def _program(variable, name):
    path = os.environ.get(variable)
    if path:
        return pathlib.Path(path)
    candidate = pathlib.Path(ssme.__file__).resolve().parents[2] / "bin" / name
    if candidate.is_file():
        return candidate
    pytest.skip(f"{name} not found: set {variable} or run from a build tree")


@pytest.fixture(scope="session")
def ssme_eval_exe():
    return _program("SSME_EVAL", "ssme_eval")


@pytest.fixture(scope="session")
def ssme_synth_exe():
    return _program("SSME_SYNTH", "ssme_synth")


@pytest.fixture(scope="session")
def demo_data(tmp_path_factory, ssme_synth_exe):
    """The generated demo subset: <dir>/gt and <dir>/pred."""
    out = tmp_path_factory.mktemp("demo_data")
    subprocess.run([str(ssme_synth_exe), *DEMO_SYNTH_ARGS, "--out", str(out)], check=True,
                   capture_output=True)
    # One missing predicted frame (protocol 2.9), for the raw and the smoothed entry of an
    # ortho_crop method: its windows, coverage and the temporal filter around it.
    meshes = sorted((out / "pred" / "deca_like").glob("*/meshes/*.obj"))
    meshes[5].unlink()
    return out


@pytest.fixture(scope="session")
def tiny_data(tmp_path_factory, ssme_synth_exe):
    """The tiny subset (2 sequences x 12 frames), for the bad-file tests that edit a copy."""
    out = tmp_path_factory.mktemp("tiny_data")
    subprocess.run([str(ssme_synth_exe), "--size", "tiny", "--out", str(out)], check=True,
                   capture_output=True)
    return out


@pytest.fixture(scope="session")
def cli_run(tmp_path_factory, demo_data, ssme_eval_exe):
    """ssme_eval on the demo subset with demo.sh's options: the reference results."""
    out = tmp_path_factory.mktemp("cli_out")
    subprocess.run([str(ssme_eval_exe), "--gt", str(demo_data / "gt"), "--pred",
                    str(demo_data / "pred"), "--out", str(out), "--quiet", *DEMO_EVAL_ARGS],
                   check=True, capture_output=True)
    results = {}
    for path in sorted((out / "results").glob("*.json")):
        entry = json.loads(path.read_text())
        results[entry["method"]["id"]] = entry
    return {"out": out, "results": results}


def run_cli(ssme_eval_exe, *args):
    """ssme_eval's exit code and the message of its last stderr line."""
    process = subprocess.run([str(ssme_eval_exe), *map(str, args)], capture_output=True,
                             text=True)
    lines = process.stderr.strip().splitlines()
    return process.returncode, lines[-1] if lines else ""
