"""An independent collision check: plain Pinocchio + coal on the robot's own meshes.

Used by the tests to re-check pinik's collision-free answers: the robot's
collision meshes as its URDF gives them (not the convex hulls pinik measures),
all pairs minus the SRDF's (``pinocchio.removeCollisionPairs``) and minus shapes
on one joint, and obstacles built here as coal shapes from their sizes.
"""

from pathlib import Path

import coal
import numpy as np
import pinocchio as pin


def _srdf(robot) -> Path:
    urdf = Path(robot._source.path)
    return urdf.parent.parent / "srdf" / "panda.srdf"


class IndependentCheck:
    """Plain Pinocchio + coal: the robot's meshes, the SRDF's pairs, boxes and spheres."""

    def __init__(self, robot, boxes=(), spheres=(), self_collision=True):
        self.model = robot.model
        self.data = robot.model.createData()
        geom = pin.GeometryModel(robot.geometry("collision"))
        n_robot = geom.ngeoms
        if self_collision:
            geom.addAllCollisionPairs()
            pin.removeCollisionPairs(self.model, geom, str(_srdf(robot)))
            # shapes on the same joint, and shapes both fixed to the world, never move apart
            for p in list(geom.collisionPairs):
                a, b = geom.geometryObjects[p.first], geom.geometryObjects[p.second]
                if a.parentJoint == b.parentJoint:
                    geom.removeCollisionPair(p)
        placement = robot.base_placement
        obstacles = []
        for size, position in boxes:
            obstacles.append((coal.Box(*size), position))
        for radius, position in spheres:
            obstacles.append((coal.Sphere(radius), position))
        for k, (shape, position) in enumerate(obstacles):
            M = placement * pin.SE3(np.eye(3), np.asarray(position, float))
            oid = geom.addGeometryObject(pin.GeometryObject(f"obstacle{k}", 0, 0, M, shape))
            for g in range(n_robot):
                if geom.geometryObjects[g].parentJoint != 0:
                    geom.addCollisionPair(pin.CollisionPair(g, oid))
        self.geom = geom
        self.gdata = geom.createData()

    def free(self, q) -> bool:
        return not pin.computeCollisions(self.model, self.data, self.geom, self.gdata, q, False)
