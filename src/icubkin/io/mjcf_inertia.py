"""The masses of an MJCF export: the tree's own inertias when it carries them, geometry estimates otherwise.

A tree whose segments carry :class:`~icubkin.model.inertia.Inertia` (a URDF's ``<inertial>``, or
the DH models after :func:`icubkin.robots.icub.masses.with_official_masses`) is exported with an
explicit ``<inertial>`` in every body: ``pos`` the centre of mass and ``fullinertia`` the tensor
about it, both in the body frame (the segment's tip frame, the frame the inertia is expressed in),
``mass`` in kg. A moving body without an inertia (a massless segment) gets :data:`MIN_MASS` and
:data:`MIN_INERTIA` (MuJoCo refuses a moving body with no mass); the geoms then weigh nothing.
Without inertias the export keeps its volume-times-density estimates (:mod:`icubkin.io.mjcf`).

:func:`joint_inertia` is the inertia a joint moves at q = 0, from the inertias when the tree has
them, which the servo gains are tuned from.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np

__all__ = ["MIN_INERTIA", "MIN_MASS", "carries_inertia", "inertial_attrs", "joint_inertia"]

MIN_MASS = 1e-6  # [kg]
MIN_INERTIA = 1e-10  # [kg m^2], on the diagonal


def _fmt(x: float) -> str:
    return "0" if x == 0.0 else repr(float(x))


def carries_inertia(tree) -> bool:
    """Whether ``tree`` has any body with a mass."""
    return tree.mass > 0.0


def inertial_attrs(inertia) -> dict[str, str]:
    """The ``<inertial>`` attributes of ``inertia`` (None: the floor values), in the body frame."""
    if inertia is None or inertia.mass <= 0.0:
        return {"pos": "0 0 0", "mass": _fmt(MIN_MASS), "diaginertia": " ".join([_fmt(MIN_INERTIA)] * 3)}
    c = np.asarray(inertia.com, dtype=np.float64)
    I = np.asarray(inertia.rotational, dtype=np.float64) + MIN_INERTIA * np.eye(3)
    full = (I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2])  # MuJoCo's order
    return {"pos": " ".join(_fmt(x) for x in c), "mass": _fmt(inertia.mass), "fullinertia": " ".join(map(_fmt, full))}


def joint_inertia(
    tree, bodies: Iterable[str], frames: Mapping[str, np.ndarray], point: np.ndarray, axis: np.ndarray
) -> float:
    """The inertia [kg m^2] the bodies ``bodies`` (at their q = 0 ``frames``, base frame) have about the
    line through ``point`` along the unit ``axis``: each one's tensor about that line plus ``m d^2``."""
    total = 0.0
    for b in bodies:
        inertia = tree.segment(b).inertia
        if inertia is None or inertia.mass <= 0.0:
            continue
        R, p = frames[b][:3, :3], frames[b][:3, 3]
        c = R @ np.asarray(inertia.com) + p
        d = np.cross(c - point, axis)
        total += float(axis @ (R @ np.asarray(inertia.rotational) @ R.T) @ axis) + inertia.mass * float(d @ d)
    return total
