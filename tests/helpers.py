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
