"""`pip install .` of the Python module graspsim (docs/api.md, "Python"): setuptools drives CMake.

No download happens: pip's build isolation would fetch setuptools from PyPI, so install with the
setuptools of the interpreter itself (Debian: python3-setuptools, python3-wheel):

    python3 -m venv --system-site-packages ~/graspsim-env     # numpy from Debian's python3-numpy
    ~/graspsim-env/bin/pip install --no-build-isolation .

(or, into Debian's own python3: `pip install --no-build-isolation --break-system-packages .`).

The extension is built by CMake (the C++ dependencies of scripts/install-deps.sh must be installed)
in build/pip (Release, no tests, no benchmarks), for the interpreter running pip. With
GRASPSIM_BUILD_DIR=build/default the extension of an existing build tree configured with
-DGRASPSIM_BUILD_PYTHON=ON is built there (incrementally) and taken instead.
"""
import os
import re
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HERE = os.path.dirname(os.path.abspath(__file__))


def version():
    with open(os.path.join(HERE, "CMakeLists.txt"), encoding="utf-8") as f:
        return re.search(r"project\(graspsim VERSION ([0-9.]+)", f.read()).group(1)


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        build_dir = os.environ.get("GRASPSIM_BUILD_DIR")
        if build_dir:
            build_dir = os.path.abspath(build_dir)
            if not os.path.exists(os.path.join(build_dir, "CMakeCache.txt")):
                sys.exit(f"setup.py: GRASPSIM_BUILD_DIR={build_dir} is not a configured CMake build tree")
        else:
            build_dir = os.path.join(HERE, "build", "pip")
            generator = ["-G", "Ninja"] if shutil.which("ninja") else []
            subprocess.check_call(["cmake", "-S", HERE, "-B", build_dir, *generator, "-DCMAKE_BUILD_TYPE=Release",
                                   "-DGRASPSIM_BUILD_PYTHON=ON", "-DGRASPSIM_BUILD_TESTS=OFF",
                                   "-DGRASPSIM_BUILD_BENCH=OFF", f"-DPython3_EXECUTABLE={sys.executable}"])
        jobs = os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL", str(os.cpu_count() or 1))
        subprocess.check_call(["cmake", "--build", build_dir, "--target", "graspsim_python", "-j", jobs])
        built = os.path.join(build_dir, "python", "graspsim")
        names = [n for n in os.listdir(built) if n.startswith("_graspsim") and n.endswith(".so")]
        if len(names) != 1:
            sys.exit(f"setup.py: expected one _graspsim*.so in {built}, found {names}")
        target = self.get_ext_fullpath(ext.name)
        os.makedirs(os.path.dirname(target), exist_ok=True)
        shutil.copyfile(os.path.join(built, names[0]), target)


setup(
    name="graspsim",
    version=version(),
    description="Plan grasps on point clouds and prove them in a zero-gravity Bullet world",
    packages=["graspsim"],
    package_dir={"": "python"},
    ext_modules=[Extension("graspsim._graspsim", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    python_requires=">=3.9",
    install_requires=["numpy"],
    zip_safe=False,
)
