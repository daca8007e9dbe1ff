"""pinik's build backend: setuptools, with what compiling the kernels into a wheel needs.

Only a wheel is built with the kernels compiled into it (``setup.py`` runs
``python -m pinik.apps.warmup --ship``), which needs pinik's own dependencies in the
build environment. An sdist and an editable install need setuptools alone, so
they do not install them.
"""

from setuptools import build_meta
from setuptools.build_meta import *  # noqa: F403 (the hooks this backend does not change)
from setuptools.config.pyprojecttoml import read_configuration


def get_requires_for_build_wheel(config_settings=None):
    """What setuptools needs, and pinik's dependencies (``pyproject.toml``) for the kernels."""
    dependencies = read_configuration("pyproject.toml")["project"]["dependencies"]
    return build_meta.get_requires_for_build_wheel(config_settings) + list(dependencies)
