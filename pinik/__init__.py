"""pinik: global inverse kinematics for any serial chain, built on Pinocchio."""

from pinik._version import __version__
from pinik.analysis.design import compare_designs, evaluate_design
from pinik.analysis.options import DesignOptions, PlacementOptions
from pinik.analysis.placement import BasePlacement, BaseRegion, place_base
from pinik.analysis.reach import ReachabilityMap, reachability
from pinik.analysis.report import DesignComparison, DesignReport
from pinik.apps.datasets import Dataset, load_dataset
from pinik.batch.many import grasp_many, track_many
from pinik.batch.solve import BatchResult, ErrorResult, solve_many
from pinik.collision.shapes import Box, Cylinder, Sphere
from pinik.collision.world import Obstacle, World
from pinik.core.box import Box as SearchBox
from pinik.core.errors import (
    CheckpointMismatchError,
    FrameNotFoundError,
    FrameNotOnPathError,
    InvalidArgumentError,
    InvalidDatasetError,
    InvalidGoalError,
    InvalidHandError,
    InvalidPoseError,
    InvalidSRDFError,
    InvalidTargetError,
    InvalidURDFError,
    InvalidWorldError,
    JointLimitError,
    MissingDependencyError,
    MissingFileError,
    NoCollisionGeometryError,
    NoMovableJointError,
    OutputPathError,
    PinikError,
    PinikWarning,
    UnknownDatasetError,
    UnknownRobotError,
    UnsupportedJointError,
)
from pinik.core.kinds import OrientationMetric, TargetKind
from pinik.hands.goals import grasp_goals
from pinik.hands.grasp import GraspResult, grasp
from pinik.hands.hand import Hand, load_hand
from pinik.ik.options import CollisionOptions, SolveOptions
from pinik.ik.result import IKResult, Solution
from pinik.ik.settings import PRESETS, Settings
from pinik.ik.solve import solve
from pinik.ik.targets import Target, Targets
from pinik.ik.targetset import TargetError, TargetSet
from pinik.model.loading import load_robot
from pinik.model.robot import Robot
from pinik.parallel.pool import Pool
from pinik.path.tunnel import PathResult, TrackOptions, track

__all__ = [
    "__version__",
    "BatchResult",
    "ErrorResult",
    "Pool",
    "grasp_many",
    "track_many",
    "TargetError",
    "TargetSet",
    "Targets",
    "ReachabilityMap",
    "reachability",
    "solve_many",
    "Box",
    "CollisionOptions",
    "Cylinder",
    "GraspResult",
    "Hand",
    "Sphere",
    "grasp",
    "grasp_goals",
    "load_hand",
    "Dataset",
    "BasePlacement",
    "BaseRegion",
    "DesignComparison",
    "DesignOptions",
    "DesignReport",
    "PlacementOptions",
    "compare_designs",
    "evaluate_design",
    "place_base",
    "PathResult",
    "load_dataset",
    "track",
    "IKResult",
    "OrientationMetric",
    "PRESETS",
    "Settings",
    "Solution",
    "SolveOptions",
    "TrackOptions",
    "Target",
    "TargetKind",
    "solve",
    "CheckpointMismatchError",
    "FrameNotFoundError",
    "InvalidArgumentError",
    "InvalidDatasetError",
    "InvalidGoalError",
    "InvalidHandError",
    "InvalidSRDFError",
    "InvalidPoseError",
    "InvalidTargetError",
    "InvalidURDFError",
    "InvalidWorldError",
    "PinikError",
    "JointLimitError",
    "NoCollisionGeometryError",
    "NoMovableJointError",
    "OutputPathError",
    "FrameNotOnPathError",
    "MissingDependencyError",
    "MissingFileError",
    "PinikWarning",
    "Robot",
    "UnknownDatasetError",
    "UnknownRobotError",
    "UnsupportedJointError",
    "load_robot",
    "Obstacle",
    "SearchBox",
    "World",
]
