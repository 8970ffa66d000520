#!/usr/bin/env python3
"""Checks that data flows one way through the libraries (README.md, "Layout").

Every #include "<module>/..." of a library's sources must name the module itself or one the
module may depend on (ALLOWED below, the same graph the CMake targets link). The program layers
(PROGRAMS: exe/, perf/ and the Python package's extension module in python/) and the tests may
include any library; no library may include them. metrics/ computes numbers only: it includes no file,
image or JSON library. Exit 1 with one line per offending include, 0 when clean.

usage: check_layers.py REPO_ROOT
"""
import pathlib
import re
import sys

# module -> the modules below it that it may include.
ALLOWED = {
    "core": set(),
    "io": {"core"},
    "regions": {"core", "io", "metrics"},
    "adapters": {"core", "io", "regions"},
    "metrics": {"core"},
    "benchmark": {"core", "io", "regions", "adapters", "metrics"},
    "reports": {"core", "io", "regions", "adapters", "metrics", "benchmark"},
    "synthetic": {"core", "io", "regions"},
}
# Layers above every library: they may include any library, and no library includes them.
PROGRAMS = {"exe", "perf", "python"}
# Headers a numbers-only module must not include.
NUMBERS_ONLY = {"metrics"}
FILE_HEADERS = re.compile(r"#include\s*<(fstream|filesystem|opencv2/[^>]*|nlohmann/[^>]*|CLI/[^>]*)>")
PROJECT_INCLUDE = re.compile(r'#include\s*"([a-z_]+)/[^"]+"')


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    root = pathlib.Path(sys.argv[1])
    problems = []
    for module, allowed in ALLOWED.items():
        folder = root / module
        if not folder.is_dir():
            problems.append(f"{module}/: the module folder is missing")
            continue
        for source in sorted(folder.rglob("*")):
            if source.suffix not in (".h", ".cc"):
                continue
            for number, line in enumerate(source.read_text(encoding="utf-8").splitlines(), 1):
                where = f"{source.relative_to(root)}:{number}"
                match = PROJECT_INCLUDE.match(line.strip())
                if match:
                    target = match.group(1)
                    if target != module and target in ALLOWED and target not in allowed:
                        problems.append(f"{where}: {module} includes {target}/, a layer it may "
                                        f"not depend on (allowed: {sorted(allowed) or 'none'})")
                    elif target in PROGRAMS:
                        problems.append(f"{where}: {module} includes {target}/, a program layer "
                                        "(programs, the Python package and tests are above every "
                                        "library)")
                    elif target not in ALLOWED:
                        problems.append(f"{where}: {module} includes {target}/, which is not a "
                                        "library")
                if module in NUMBERS_ONLY and FILE_HEADERS.match(line.strip()):
                    problems.append(f"{where}: {module} computes numbers only, but includes "
                                    f"{line.strip()[9:]} (file output belongs in io/ or reports/)")
    for problem in problems:
        print(problem)
    if problems:
        print(f"check_layers: {len(problems)} include(s) against the layering", file=sys.stderr)
        return 1
    print(f"check_layers: {len(ALLOWED)} library modules, every include follows the layering")
    return 0


if __name__ == "__main__":
    sys.exit(main())
