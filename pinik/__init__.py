"""pinik: global inverse kinematics for any serial chain, built on Pinocchio."""

from ._version import __version__
from .batch import BatchResult, ErrorResult, solve_many
from .datasets import Dataset, load_dataset
from .design import DesignComparison, DesignReport, compare_designs, evaluate_design
from .errors import (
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
from .grasp import GraspResult, grasp
from .hand import Hand, load_hand
from .many import grasp_many, track_many
from .objects import Box, Cylinder, Sphere, grasp_goals
from .placement import BasePlacement, BaseRegion, place_base
from .pool import Pool
from .reach import ReachabilityMap, reachability
from .robot import Robot, load_robot
from .settings import PRESETS, Settings
from .solve import IKResult, Solution, solve
from .targets import OrientationMetric, Target, TargetKind, Targets
from .targetset import TargetError, TargetSet
from .tunnel import PathResult, track
from .world import Obstacle, World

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
    "DesignReport",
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
    "World",
]
