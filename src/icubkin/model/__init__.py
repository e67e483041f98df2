"""Describe a robot in KDL's vocabulary: joints, segments, chains, trees; and compile it."""

from .chain import Chain
from .compiled import Model, ModelKind, StepCode, compile
from .dh import DHConvention, DHRow, segments_from_dh
from .inertia import Inertia
from .joint import Joint, JointType
from .segment import Segment
from .tree import FLOATING_BASE_JOINTS, Tree

__all__ = [
    "Joint",
    "JointType",
    "Segment",
    "Inertia",
    "Chain",
    "Tree",
    "DHRow",
    "DHConvention",
    "segments_from_dh",
    "Model",
    "ModelKind",
    "StepCode",
    "compile",
    "FLOATING_BASE_JOINTS",
]
