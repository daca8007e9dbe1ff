"""Helpers shared by the tests (importable as ``helpers``)."""

from __future__ import annotations

import functools

import numpy as np
import yourdfpy

import pinik
from pinik import urdfgen


@functools.cache
def robot(name: str, tip: str | None = None) -> pinik.Robot:
    return pinik.load_robot(name, tip=tip)


def prismatic_urdf() -> str:
    """A 4-DoF arm with a prismatic joint (R P R R), written with yourdfpy."""
    links = [
        yourdfpy.Link(name=n, inertial=urdfgen.inertial())
        for n in ("base", "l1", "l2", "l3", "l4", "tool")
    ]
    joints = [
        yourdfpy.Joint(
            name="j1",
            type="revolute",
            parent="base",
            child="l1",
            origin=urdfgen.placement((0, 0, 0.1)),
            axis=np.array([0, 0, 1.0]),
            limit=yourdfpy.Limit(effort=1, velocity=1, lower=-2.5, upper=2.5),
        ),
        yourdfpy.Joint(
            name="slide",
            type="prismatic",
            parent="l1",
            child="l2",
            origin=urdfgen.placement((0, 0, 0.2)),
            axis=np.array([0, 0, 1.0]),
            limit=yourdfpy.Limit(effort=1, velocity=1, lower=0.0, upper=0.4),
        ),
        yourdfpy.Joint(
            name="j3",
            type="revolute",
            parent="l2",
            child="l3",
            origin=urdfgen.placement((0.3, 0, 0)),
            axis=np.array([0, 1.0, 0]),
            limit=yourdfpy.Limit(effort=1, velocity=1, lower=-2.0, upper=2.0),
        ),
        yourdfpy.Joint(
            name="j4",
            type="continuous",
            parent="l3",
            child="l4",
            origin=urdfgen.placement((0.25, 0, 0)),
            axis=np.array([1.0, 0, 0]),
        ),
        yourdfpy.Joint(
            name="tool_joint",
            type="fixed",
            parent="l4",
            child="tool",
            origin=urdfgen.placement((0.1, 0, 0.05)),
        ),
    ]
    return urdfgen.to_xml(yourdfpy.Robot(name="rprr", links=links, joints=joints))


def interrupted_run(code: str, folder, chunks: int = 1, timeout: float = 30.0):
    """Run ``code`` (given ``folder`` as argv[1]) in its own process group, press Ctrl-C on it.

    The script prints "ready" before its batch; the whole group gets SIGINT, as
    from a terminal, once ``chunks`` checkpoint files are in ``folder`` (workers
    start slowly on a busy machine). Returns the return code, stdout and stderr.
    """
    import os
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    env = {**os.environ, "PYTHONPATH": str(Path(pinik.__file__).resolve().parents[1])}
    folder = Path(folder)
    proc = subprocess.Popen(
        [sys.executable, "-c", code, str(folder)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        start_new_session=True,  # its own process group, as a terminal gives a command
    )
    try:
        assert proc.stdout is not None and proc.stdout.readline().strip() == "ready"
        waited = time.perf_counter()
        while len(list(folder.glob("chunk_*.npz"))) < chunks and time.perf_counter() - waited < 120:
            time.sleep(0.05)
        os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C does: the whole group gets it
        out, err = proc.communicate(timeout=timeout)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    return proc.returncode, out, err
