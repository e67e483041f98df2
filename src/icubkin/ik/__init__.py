"""Inverse kinematics over a compiled model: position (default, KDL's NR, NR_JL, LMA) and velocity.

``ik(model, targets, q0, ...)`` and ``ik_velocity(model, q, twist, ...)`` are the entry points
(:mod:`icubkin.ik.api` holds the options vocabulary); :mod:`icubkin.ik.weights` says what a joint
or task weight means, once for every method; :class:`LinearConstraints` are the default method's
hard joint inequalities (``constraints=``, :mod:`icubkin.ik.constraints`).
"""

from .api import IKMethod, VelocityMethod, ik, ik_velocity
from .constraints import LinearConstraints
from .result import IKReason, IKResult, pose_errors
from .velocity import VelocityInfo, solve_velocity

__all__ = [
    "ik",
    "ik_velocity",
    "IKMethod",
    "VelocityMethod",
    "IKResult",
    "IKReason",
    "VelocityInfo",
    "solve_velocity",
    "pose_errors",
    "LinearConstraints",
]
