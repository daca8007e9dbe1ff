"""Obstacles of a World JSON entry as plain Pinocchio + coal objects, for scripts that check pinik.

Imports nothing from pinik: the benchmark's independent check
(``scripts/bench_collision.py``) and the pyroboplan runners, which run in
pyroboplan's own environment, build the scene's obstacles with it.
"""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin


def placement(spec: dict) -> pin.SE3:
    """Obstacle centre from ``position`` and ``rpy`` (or ``quaternion`` [x, y, z, w])."""
    position = np.asarray(spec.get("position", [0.0, 0.0, 0.0]), dtype=float)
    if "quaternion" in spec:
        x, y, z, w = spec["quaternion"]
        rotation = pin.Quaternion(w, x, y, z).normalized().matrix()
    else:
        rotation = pin.rpy.rpyToMatrix(*np.asarray(spec.get("rpy", [0.0, 0.0, 0.0]), float))
    return pin.SE3(rotation, position)


def shape(spec: dict) -> coal.CollisionGeometry:
    """The coal shape of a box, sphere, cylinder or capsule entry."""
    kind = spec["type"]
    if kind == "box":
        return coal.Box(*[float(s) for s in spec["size"]])
    if kind == "sphere":
        return coal.Sphere(float(spec["radius"]))
    if kind == "cylinder":
        return coal.Cylinder(float(spec["radius"]), float(spec["length"]))
    if kind == "capsule":
        return coal.Capsule(float(spec["radius"]), float(spec["length"]))
    raise ValueError(f"obstacle type {kind!r} is not supported by the scripts' checks")


def geometry_object(spec: dict) -> pin.GeometryObject:
    """The entry as a geometry object fixed to the world (joint 0)."""
    return pin.GeometryObject(spec["name"], 0, 0, placement(spec), shape(spec))
