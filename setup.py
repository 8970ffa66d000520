"""Builds the extension module ssme._ssme with the project's CMake (python/CMakeLists.txt).

pip install --no-build-isolation . configures a release tree in build/python-wheel (only the
libraries and the module: no tests, programs' tests or bench programs) and packs python/ssme, the
module and the shipped topology descriptors. SSME_CMAKE_BUILD_DIR=<a configured tree with
SSME_BUILD_PYTHON=ON> builds the module there instead (e.g. build/release after ./run build).
SSME_BUILD_JOBS sets the build parallelism (default: the CPU count).
"""

import os
import pathlib
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext
from setuptools.command.build_py import build_py

ROOT = pathlib.Path(__file__).resolve().parent


def shipped_descriptors():
    return sorted((ROOT / "regions").glob("*.json"))


class CMakeBuild(build_ext):
    """Builds the target _ssme with CMake and copies it where setuptools expects the module."""

    def build_extension(self, ext):
        build_dir = os.environ.get("SSME_CMAKE_BUILD_DIR")
        if build_dir:
            build_dir = pathlib.Path(build_dir).resolve()
        else:
            build_dir = ROOT / "build" / "python-wheel"
            generator = ["-G", "Ninja"] if shutil.which("ninja") else []
            subprocess.run(
                ["cmake", "-S", str(ROOT), "-B", str(build_dir), *generator,
                 "-DCMAKE_BUILD_TYPE=Release", "-DSSME_BUILD_PYTHON=ON", "-DSSME_BUILD_TESTS=OFF",
                 "-DSSME_BUILD_BENCH_PROGRAMS=OFF", f"-DSSME_PYTHON_EXECUTABLE={sys.executable}"],
                check=True)
        jobs = os.environ.get("SSME_BUILD_JOBS", str(os.cpu_count() or 1))
        subprocess.run(["cmake", "--build", str(build_dir), "--target", "_ssme", "-j", jobs],
                       check=True)
        built = sorted((build_dir / "python" / "ssme").glob("_ssme*.so"))
        if not built:
            raise RuntimeError(f"{build_dir}/python/ssme: no _ssme*.so after the build")
        target = pathlib.Path(self.get_ext_fullpath(ext.name))
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(built[0], target)


class BuildPyWithDescriptors(build_py):
    """The pure-Python modules plus the shipped topology descriptors in ssme/regions."""

    def run(self):
        super().run()
        regions = pathlib.Path(self.build_lib) / "ssme" / "regions"
        regions.mkdir(parents=True, exist_ok=True)
        for descriptor in shipped_descriptors():
            shutil.copyfile(descriptor, regions / descriptor.name)


setup(
    packages=["ssme"],
    package_dir={"": "python"},
    ext_modules=[Extension("ssme._ssme", sources=[])],
    cmdclass={"build_ext": CMakeBuild, "build_py": BuildPyWithDescriptors},
    zip_safe=False,
)
