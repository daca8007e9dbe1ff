"""Shared fixtures: robots are loaded once per test session."""

from __future__ import annotations

import os
import tempfile

import pytest
from helpers import prismatic_urdf, robot

import pinik

# computed self-collision pairs are cached on disk: the tests keep theirs out of the user's cache
os.environ.setdefault("PINIK_CACHE_DIR", tempfile.mkdtemp(prefix="pinik-tests-"))


@pytest.fixture(scope="session")
def ur5() -> pinik.Robot:
    return robot("ur5", "tool0")


@pytest.fixture(scope="session")
def panda() -> pinik.Robot:
    return robot("panda", "panda_hand")


@pytest.fixture(scope="session")
def kinova() -> pinik.Robot:
    return robot("kinova")


@pytest.fixture(scope="session")
def paper_arm() -> pinik.Robot:
    return robot("paper_arm")


@pytest.fixture(scope="session")
def rprr() -> pinik.Robot:
    return pinik.load_robot(prismatic_urdf())
