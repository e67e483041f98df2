"""Values read from URDF elements: numbers, origins, geometry and inertials, each checked.

Numbers must be finite decimal literals (count and syntax checked); ``rpy`` is URDF's fixed-axis
roll, pitch, yaw, ``Rz(y) Ry(p) Rx(r)`` [rad]; origins are 4x4 frames in the parent (link) frame;
lengths [m], masses [kg], inertias [kg m^2]. Faults raise :class:`~icubkin.errors.UrdfError` with
the element's place.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from ..errors import ModelError, UrdfError
from ..model.inertia import Inertia

__all__ = ["Geometry", "tag", "numbers", "rpy_matrix", "origin", "attr_number", "geometry", "inertial"]

_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_NONFINITE = re.compile(r"[+-]?(?:nan|inf|infinity)", re.IGNORECASE)


@dataclass(frozen=True)
class Geometry:
    """One ``<visual>`` or ``<collision>`` shape of a link (read with ``geometry=True``).

    ``kind``: box, cylinder, sphere, capsule or mesh; ``size``: (x, y, z) for a box,
    (radius, length) for a cylinder or capsule, (radius,) for a sphere, the scale for
    a mesh; ``origin``: 4x4 in the link frame; ``filename``: a mesh's URI.
    """

    role: str
    kind: str
    size: tuple[float, ...]
    origin: np.ndarray
    filename: str | None = None
    name: str | None = None


def tag(el) -> str:
    t = el.tag if isinstance(el.tag, str) else ""
    return t.rsplit("}", 1)[-1]


def numbers(text, n: int, what: str) -> tuple[float, ...]:
    parts = str(text).split()
    if len(parts) != n:
        raise UrdfError(f"{what}: expected {n} number{'s' if n > 1 else ''}, got {text!r}")
    out = []
    for p in parts:
        if _NONFINITE.fullmatch(p):
            raise UrdfError(f"{what}: {text!r} holds NaN or infinity")
        if not _NUMBER.fullmatch(p):
            raise UrdfError(f"{what}: {p!r} is not a number (in {text!r})")
        v = float(p)
        if not math.isfinite(v):
            raise UrdfError(f"{what}: {p!r} overflows a double")
        out.append(v)
    return tuple(out)


def rpy_matrix(r: float, p: float, y: float) -> np.ndarray:
    """``Rz(y) Ry(p) Rx(r)``: URDF's fixed-axis roll, pitch, yaw."""
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def origin(el, what: str) -> np.ndarray:
    T = np.eye(4)
    o = el.find("origin") if el is not None else None
    if o is None:
        return T
    xyz = numbers(o.get("xyz", "0 0 0"), 3, f"{what}: <origin xyz>")
    rpy = numbers(o.get("rpy", "0 0 0"), 3, f"{what}: <origin rpy>")
    T[:3, :3] = rpy_matrix(*rpy)
    T[:3, 3] = xyz
    return T


def attr_number(el, key: str, default: float, what: str) -> float:
    v = el.get(key)
    return default if v is None else numbers(v, 1, f"{what}: {key}")[0]


def geometry(link_el, lname: str) -> list[Geometry]:
    out = []
    for role in ("visual", "collision"):
        for k, v in enumerate(link_el.findall(role)):
            what = f"link {lname!r}: <{role}> {k}"
            g = v.find("geometry")
            if g is None or len(g) == 0:
                raise UrdfError(f"{what} has no <geometry>")
            shape = g[0]
            kind = tag(shape)
            filename = None
            if kind == "box":
                size = numbers(shape.get("size", ""), 3, f"{what}: box size")
            elif kind in ("cylinder", "capsule"):
                size = (attr_number(shape, "radius", 0.0, what), attr_number(shape, "length", 0.0, what))
            elif kind == "sphere":
                size = (attr_number(shape, "radius", 0.0, what),)
            elif kind == "mesh":
                filename = shape.get("filename")
                size = numbers(shape.get("scale", "1 1 1"), 3, f"{what}: mesh scale")
            else:
                raise UrdfError(f"{what}: unknown geometry <{kind}>")
            out.append(Geometry(role, kind, size, origin(v, what), filename, v.get("name")))
    return out


def inertial(link_el, lname: str, where: str, strict: bool, odd: list[str]) -> Inertia | None:
    """The link's ``<inertial>`` as an :class:`Inertia` in the link frame, or None when it has none.

    A tensor no rigid body has raises with ``strict``; otherwise it is kept and its problem is
    appended to ``odd``.
    """
    el = link_el.find("inertial")
    if el is None:
        return None
    what = f"link {lname!r}: <inertial>"
    m_el = el.find("mass")
    mass = 0.0 if m_el is None else attr_number(m_el, "value", 0.0, what + " <mass>")
    i_el = el.find("inertia")
    keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    moments = [0.0] * 6 if i_el is None else [attr_number(i_el, k, 0.0, what + " <inertia>") for k in keys]
    try:
        inertia = Inertia.from_urdf(mass, origin(el, what), moments, what=f"{where}: {what}", check=strict)
    except ModelError as exc:
        raise UrdfError(str(exc)) from None
    if not strict:
        problem = inertia.problem(f"link {lname!r}")
        if problem:
            odd.append(problem)
    return inertia
