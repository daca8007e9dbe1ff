"""Build hook: a built wheel ships pinik's kernels compiled (see pinik/kernels/jit.py).

Everything else of the build is declared in pyproject.toml. After the package is
copied into the build folder, ``python -m pinik.apps.warmup --ship`` runs there and
compiles the kernels of the common calls into ``pinik/kernels/compiled``, so that
the first call of a fresh install does not wait for the compiler. An editable
install compiles on first use instead. If compiling fails, the wheel is built
without them and says so; its kernels then compile on first use.
"""

import os
import subprocess
import sys

from setuptools import setup
from setuptools.command.build_py import build_py


class BuildWithKernels(build_py):
    """``build_py``, then the kernels compiled into the built package."""

    def run(self):
        """Copy the package, then compile the kernels into the copy (not when editable)."""
        super().run()
        if self.editable_mode:
            return
        built = os.path.abspath(self.build_lib)
        env = dict(os.environ, PYTHONPATH=built)
        command = [sys.executable, "-m", "pinik.apps.warmup", "--ship"]
        done = subprocess.run(command, env=env, cwd=built)
        if done.returncode != 0:
            sys.stderr.write("pinik: kernels not compiled into the wheel (first use compiles)\n")


setup(cmdclass={"build_py": BuildWithKernels})
