"""URDF import and export, and linear joint couplings (URDF's ``<mimic>``).

Reading (:func:`load_urdf`, :func:`read_urdf`): every URDF link but the root
becomes a :class:`~icubkin.model.segment.Segment` of the same name, hung on its
parent link; the tree's root is the URDF's root link; joint names are the URDF's.
A link's frame is the URDF link frame, so ``tree.fk(q, link)`` is the link's pose
in the root link's frame. A URDF joint with ``<origin>`` ``T`` and axis ``a``
becomes a segment whose ``f_tip`` is ``T`` and whose joint turns (or slides)
about ``R_T a`` through the origin's translation. Joint types: ``revolute``,
``continuous`` (unlimited), ``prismatic``, ``fixed``, and ``floating`` when it
joins the root link to a single child (the tree's ``floating_base``: the URDF
root link plays the tree's ``world`` frame); ``planar`` is refused. Segments are
ordered as their joints appear in the file (stably sorted so a parent comes
first); meshes and other geometry are read only with ``geometry=True``.

Safety: the text is parsed with ``defusedxml`` (entity declarations, external
references and DTD tricks are refused before any expansion), files above
``max_bytes`` (10 MiB by default) are refused before they are read, and every
number is checked (count, syntax, finiteness). Structural faults (missing
links, a link with two parents, cycles, two roots) raise :class:`UrdfError`,
a :class:`~icubkin.errors.ModelError`, with the names involved.

Mimic joints: the :class:`~icubkin.model.tree.Tree` has no coupled joints, so a
mimic joint stays an ordinary joint of the tree (as pinocchio does by default),
and :class:`Coupling` describes the constraint ``q_full = A q_act + b``;
:class:`CoupledTree` evaluates the tree from the actuated coordinates
(``J_act = J_full A``). :func:`read_urdf` returns both.

Writing (:func:`save_urdf`): limits, simple geometry (a sphere at each link
frame, a cylinder from it to each child joint, a box on end links; visual and
collision alike) and inertials *estimated* from that geometry at the density of
water, flagged as estimates in an XML comment. A URDF revolute joint's axis
passes through its child link's origin; where a segment's tip frame is off its
joint's axis (DH frames), the joint moves an extra link ``<segment>__axis``
joined to the segment's link by a fixed joint, and :func:`read_urdf` folds such
pairs back, so that export then import gives the same segments, joints, limits
and order, and the same poses to rounding (joint offsets are folded into the
frames: URDF joints have none).
"""

from __future__ import annotations

import difflib
import heapq
import math
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ModelError, ShapeError
from ..model.joint import Joint, JointType
from ..model.segment import Segment
from ..model.tree import FLOATING_BASE_JOINTS, Tree

__all__ = [
    "UrdfError", "Coupling", "CoupledTree", "UrdfModel", "Geometry",
    "load_urdf", "read_urdf", "save_urdf", "urdf_string", "MAX_BYTES", "AXIS_SUFFIX",
]

#: Files (and strings) above this size are refused before parsing [bytes].
MAX_BYTES = 10 * 1024 * 1024
#: At most this many links (a guard against pathological files well under MAX_BYTES).
MAX_LINKS = 20_000
#: Suffix of the extra link the exporter writes where a joint axis misses the segment's frame.
AXIS_SUFFIX = "__axis"

_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_NONFINITE = re.compile(r"[+-]?(?:nan|inf|infinity)", re.IGNORECASE)
_XACRO_NS = "{http://www.ros.org/wiki/xacro}"


class UrdfError(ModelError):
    """A URDF that cannot be read or written: malformed, hostile, too large, or not a tree."""


# ----------------------------------------------------------------------------------------------
# couplings
# ----------------------------------------------------------------------------------------------
class Coupling:
    """A linear map from actuated coordinates to a tree's joints: ``q_full = A @ q_act + b``.

    Args:
        joints: the tree's joint names (``q_full`` order, ``Tree.joint_names``).
        actuated: names of the actuated coordinates (``q_act`` order).
        A: (len(joints), len(actuated)); b: (len(joints),), zeros by default.
        lower, upper: limits of the actuated coordinates (default: unlimited).

    URDF's mimic joint ``j`` following ``m`` is the row ``q_j = multiplier q_m + offset``;
    iKin's eyes are two rows on two coordinates (pan = version +- vergence / 2).
    """

    def __init__(self, joints: Sequence[str], actuated: Sequence[str], A, b=None, lower=None, upper=None):
        self.joints = tuple(joints)
        self.actuated = tuple(actuated)
        n, m = len(self.joints), len(self.actuated)
        A = np.array(A, dtype=np.float64, copy=True)
        b = np.zeros(n) if b is None else np.array(b, dtype=np.float64, copy=True)
        if A.shape != (n, m):
            raise ShapeError(f"coupling matrix A must have shape ({n}, {m}), got {A.shape}")
        if b.shape != (n,):
            raise ShapeError(f"coupling offset b must have shape ({n},), got {b.shape}")
        if not (np.all(np.isfinite(A)) and np.all(np.isfinite(b))):
            raise ModelError("a coupling's A and b must be finite")
        if len(set(self.actuated)) != m:
            raise ModelError(f"actuated coordinate names must be unique: {self.actuated}")
        lo = np.full(m, -np.inf) if lower is None else np.array(lower, dtype=np.float64, copy=True)
        up = np.full(m, np.inf) if upper is None else np.array(upper, dtype=np.float64, copy=True)
        if lo.shape != (m,) or up.shape != (m,) or np.any(np.isnan(lo)) or np.any(np.isnan(up)) or np.any(lo > up):
            raise ModelError("coupling limits must be (lower <= upper) arrays of one value per actuated coordinate")
        for arr in (A, b, lo, up):
            arr.setflags(write=False)
        self.A, self.b, self.lower, self.upper = A, b, lo, up

    # --- constructors ------------------------------------------------------------------
    @classmethod
    def identity(cls, tree: Tree) -> Coupling:
        """Every joint actuated by itself."""
        return cls(tree.joint_names, tree.joint_names, np.eye(tree.nq), None, tree.lower, tree.upper)

    @classmethod
    def from_mimic(cls, tree: Tree, mimic: Mapping[str, tuple[str, float, float]]) -> Coupling:
        """URDF mimic rows ``{joint: (followed joint, multiplier, offset)}`` over ``tree``.

        Chains of mimics (a joint mimicking a mimic joint) are resolved; a cycle,
        an unknown or a fixed joint raise :class:`UrdfError`.
        """
        names = tree.joint_names
        col = {n: i for i, n in enumerate(names)}
        for j, (m, _, _) in mimic.items():
            if j not in col:
                raise UrdfError(f"mimic joint {j!r} is not a moving joint of the tree")
            if m not in col:
                raise UrdfError(f"joint {j!r} mimics {m!r}, which is not a moving joint"
                                + _suggest(m, names))
        # resolve each mimic joint to its final master: q_j = k q_master + c
        resolved: dict[str, tuple[str, float, float]] = {}

        def resolve(j, path=()):
            if j in resolved:
                return resolved[j]
            if j not in mimic:
                return (j, 1.0, 0.0)
            if j in path:
                raise UrdfError("mimic joints form a cycle: " + " -> ".join(path + (j,)))
            m, k, c = mimic[j]
            mm, k2, c2 = resolve(m, path + (j,))
            resolved[j] = (mm, k * k2, k * c2 + c)
            return resolved[j]

        for j in mimic:
            resolve(j)
        actuated = [n for n in names if n not in mimic]
        acol = {n: i for i, n in enumerate(actuated)}
        A = np.zeros((len(names), len(actuated)))
        b = np.zeros(len(names))
        for i, n in enumerate(names):
            if n in mimic:
                m, k, c = resolved[n]
                A[i, acol[m]] = k
                b[i] = c
            else:
                A[i, acol[n]] = 1.0
        lo = np.array([tree.lower[col[n]] for n in actuated])
        up = np.array([tree.upper[col[n]] for n in actuated])
        return cls(names, actuated, A, b, lo, up)

    # --- queries ------------------------------------------------------------------------
    @property
    def n_full(self) -> int:
        return len(self.joints)

    @property
    def n_act(self) -> int:
        return len(self.actuated)

    @property
    def is_identity(self) -> bool:
        return self.joints == self.actuated and np.array_equal(self.A, np.eye(self.n_full)) and not np.any(self.b)

    def mimic_rows(self) -> dict[str, tuple[str, float, float]]:
        """The rows a URDF ``<mimic>`` can express: ``{joint: (followed joint, multiplier, offset)}``.

        A row qualifies when it reads one actuated coordinate that is itself a
        joint of the tree driven one-to-one (so the followed joint exists in the file).
        """
        col = {n: i for i, n in enumerate(self.joints)}
        direct = {}
        for k, a in enumerate(self.actuated):
            if a in col and self.A[col[a], k] == 1.0 and self.b[col[a]] == 0.0 and np.count_nonzero(self.A[col[a]]) == 1:
                direct[k] = a
        out = {}
        for i, n in enumerate(self.joints):
            nz = np.flatnonzero(self.A[i])
            if n in self.actuated or len(nz) != 1 or nz[0] not in direct or direct[nz[0]] == n:
                continue
            out[n] = (direct[nz[0]], float(self.A[i, nz[0]]), float(self.b[i]))
        return out

    def independent_rows(self) -> tuple[str, ...]:
        """Joints whose value is neither an actuated coordinate nor expressible as a mimic."""
        mimic = self.mimic_rows()
        return tuple(n for n in self.joints if n not in self.actuated and n not in mimic)

    def full(self, q_act) -> np.ndarray:
        """``q_full`` (..., n_full) from actuated coordinates (..., n_act)."""
        q = np.asarray(q_act, dtype=np.float64)
        if q.ndim == 0 or q.shape[-1] != self.n_act:
            raise ShapeError(f"q must have shape (..., {self.n_act}) over {', '.join(self.actuated)}; got {q.shape}")
        return q @ self.A.T + self.b

    def actuated_from_full(self, q_full, tol: float = 1e-9) -> np.ndarray:
        """The actuated coordinates that give ``q_full`` (least squares); raises when none does within ``tol``."""
        q = np.asarray(q_full, dtype=np.float64)
        if q.ndim == 0 or q.shape[-1] != self.n_full:
            raise ShapeError(f"q_full must have shape (..., {self.n_full}); got {q.shape}")
        rhs = (q - self.b).reshape(-1, self.n_full).T
        sol, *_ = np.linalg.lstsq(self.A, rhs, rcond=None)
        res = np.abs(self.A @ sol - rhs).max(initial=0.0)
        if res > tol:
            raise ModelError(f"q_full breaks the coupling (residual {res:.3g} > {tol:g})")
        return sol.T.reshape(q.shape[:-1] + (self.n_act,))

    def jacobian(self, J_full) -> np.ndarray:
        """``J_act = J_full @ A``: (..., 6, n_full) -> (..., 6, n_act)."""
        return np.asarray(J_full) @ self.A

    def __repr__(self) -> str:
        return f"Coupling({self.n_act} actuated -> {self.n_full} joints)"


class CoupledTree:
    """A :class:`~icubkin.model.tree.Tree` driven through a :class:`Coupling`.

    ``q`` is the actuated coordinates (``joint_names``, the coupling's
    ``actuated``); ``fk``, ``fk_all`` and ``jacobian`` evaluate the tree at
    ``A q + b``; Jacobian columns are per actuated coordinate. ``tree`` is the
    uncoupled tree (chains and IK work there).
    """

    def __init__(self, tree: Tree, coupling: Coupling | None = None):
        coupling = Coupling.identity(tree) if coupling is None else coupling
        if coupling.joints != tree.joint_names:
            raise ModelError("the coupling's joints must be the tree's joint_names, in order")
        self.tree = tree
        self.coupling = coupling

    # --- description -----------------------------------------------------------------
    @property
    def joint_names(self) -> tuple[str, ...]:
        return self.coupling.actuated

    @property
    def nq(self) -> int:
        return self.coupling.n_act

    @property
    def lower(self) -> np.ndarray:
        return self.coupling.lower

    @property
    def upper(self) -> np.ndarray:
        return self.coupling.upper

    @property
    def segment_names(self) -> tuple[str, ...]:
        return self.tree.segment_names

    @property
    def base_name(self) -> str:
        return self.tree.base_name

    @property
    def root(self) -> str:
        return self.tree.root

    @property
    def floating_base(self) -> bool:
        return self.tree.floating_base

    def segment(self, name: str) -> Segment:
        return self.tree.segment(name)

    def parent_of(self, name: str) -> str:
        return self.tree.parent_of(name)

    def children_of(self, name: str) -> tuple[str, ...]:
        return self.tree.children_of(name)

    def __repr__(self) -> str:
        return f"CoupledTree({self.tree!r}, {self.nq} actuated coordinates)"

    def q_from_dict(self, values, default=0.0) -> np.ndarray:
        from ..model import _names

        return _names.q_from_mapping(values, self.joint_names, default)

    def q_to_dict(self, q) -> dict[str, float]:
        q = np.asarray(q, dtype=np.float64)
        if q.shape != (self.nq,):
            raise ShapeError(f"q must have shape ({self.nq},), got {q.shape}")
        return dict(zip(self.joint_names, q.tolist()))

    def sample_q(self, n: int | None = None, seed=None) -> np.ndarray:
        from ..model import _names

        return _names.sample_within(self.lower, self.upper, n, seed)

    # --- evaluation -------------------------------------------------------------------
    def full_q(self, q) -> np.ndarray:
        """The tree's joint values (..., tree.nq) at actuated ``q`` (..., nq)."""
        return self.coupling.full(q)

    def fk(self, q, tip: str) -> np.ndarray:
        return self.tree.fk(self.full_q(q), tip)

    def fk_all(self, q) -> np.ndarray:
        return self.tree.fk_all(self.full_q(q))

    def jacobian(self, q, tip: str, with_pose: bool = False):
        out = self.tree.jacobian(self.full_q(q), tip, with_pose=with_pose)
        if with_pose:
            return self.coupling.jacobian(out[0]), out[1]
        return self.coupling.jacobian(out)


# ----------------------------------------------------------------------------------------------
# reading
# ----------------------------------------------------------------------------------------------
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


@dataclass(frozen=True)
class UrdfModel:
    """What :func:`read_urdf` returns.

    Attributes:
        name: the ``<robot name>``.
        tree: the kinematic tree (mimic joints are ordinary joints of it).
        coupling: mimic constraints as a :class:`Coupling` (the identity when there are none).
        mimic: ``{joint: (followed joint, multiplier, offset)}`` as written in the file.
        world: the URDF's root link when a floating joint hangs the tree on it (the tree calls it ``world``).
        geometry: ``{link: [Geometry, ...]}`` with ``geometry=True``, else None.
    """

    name: str
    tree: Tree
    coupling: Coupling
    mimic: dict = field(default_factory=dict)
    world: str | None = None
    geometry: dict | None = None

    @property
    def coupled(self) -> CoupledTree:
        """The tree driven by its actuated joints (mimic joints follow)."""
        return CoupledTree(self.tree, self.coupling)


def _suggest(name, names) -> str:
    close = difflib.get_close_matches(str(name), list(names), n=3, cutoff=0.6)
    return f"; did you mean {', '.join(map(repr, close))}?" if close else ""


def _read_source(source, max_bytes: int) -> tuple[bytes, str]:
    """The bytes of ``source`` (path, XML text, or bytes) and a label for messages."""
    if isinstance(source, (bytes, bytearray, memoryview)):
        data = bytes(source)
        where = "<URDF bytes>"
    elif isinstance(source, str) and source.lstrip("\ufeff \t\r\n").startswith("<"):
        if len(source) > max_bytes:
            raise UrdfError(f"<URDF string>: {len(source)} characters is above the limit of {max_bytes} "
                            f"(max_bytes); refusing to parse it")
        return source.encode("utf-8"), "<URDF string>"
    elif isinstance(source, (str, os.PathLike)):
        path = Path(source)
        where = str(path)
        try:
            size = path.stat().st_size
        except FileNotFoundError:
            raise UrdfError(f"no such URDF file: {where}") from None
        except OSError as exc:
            raise UrdfError(f"cannot read {where}: {exc.strerror or exc}") from None
        if not path.is_file():
            raise UrdfError(f"{where} is not a file")
        if size > max_bytes:
            raise UrdfError(f"{where}: {size} bytes is above the limit of {max_bytes} bytes (max_bytes); "
                            f"refusing to parse it")
        with open(path, "rb") as fh:
            data = fh.read(max_bytes + 1)
    else:
        raise UrdfError(f"a URDF source is a path, XML text or bytes, got {type(source).__name__}")
    if len(data) > max_bytes:
        raise UrdfError(f"{where}: {len(data)} bytes is above the limit of {max_bytes} bytes (max_bytes); "
                        f"refusing to parse it")
    return data, where


def _parse_xml(data: bytes, where: str):
    try:
        from defusedxml import DefusedXmlException
        from defusedxml import ElementTree as SafeET
    except ImportError as exc:  # pragma: no cover - a hard dependency
        raise ImportError("reading URDF needs the 'defusedxml' package (pip install defusedxml)") from exc
    import xml.etree.ElementTree as ET

    try:
        return SafeET.fromstring(data, forbid_dtd=False, forbid_entities=True, forbid_external=True)
    except DefusedXmlException as exc:
        raise UrdfError(f"{where}: refused: {exc} (URDF needs no entities, DTDs or external references; "
                        f"the file may be an entity-expansion attack)") from None
    except ET.ParseError as exc:
        raise UrdfError(f"{where}: not well-formed XML: {exc}") from None


def _tag(el) -> str:
    t = el.tag if isinstance(el.tag, str) else ""
    return t.rsplit("}", 1)[-1]


def _numbers(text, n: int, what: str) -> tuple[float, ...]:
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


def _rpy_matrix(r: float, p: float, y: float) -> np.ndarray:
    """``Rz(y) Ry(p) Rx(r)``: URDF's fixed-axis roll, pitch, yaw."""
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def _matrix_rpy(R: np.ndarray) -> tuple[float, float, float]:
    """Roll, pitch, yaw with ``Rz(y) Ry(p) Rx(r) = R``, stable at gimbal lock (roll absorbs the rest)."""
    y = math.atan2(R[1, 0], R[0, 0])
    c, s = math.cos(y), math.sin(y)
    p = math.atan2(-R[2, 0], c * R[0, 0] + s * R[1, 0])
    r = math.atan2(s * R[0, 2] - c * R[1, 2], c * R[1, 1] - s * R[0, 1])
    return r, p, y


def _origin(el, what: str) -> np.ndarray:
    T = np.eye(4)
    o = el.find("origin") if el is not None else None
    if o is None:
        return T
    xyz = _numbers(o.get("xyz", "0 0 0"), 3, f"{what}: <origin xyz>")
    rpy = _numbers(o.get("rpy", "0 0 0"), 3, f"{what}: <origin rpy>")
    T[:3, :3] = _rpy_matrix(*rpy)
    T[:3, 3] = xyz
    return T


def _attr_number(el, key: str, default: float, what: str) -> float:
    v = el.get(key)
    return default if v is None else _numbers(v, 1, f"{what}: {key}")[0]


def _geometry(link_el, lname: str) -> list[Geometry]:
    out = []
    for role in ("visual", "collision"):
        for k, v in enumerate(link_el.findall(role)):
            what = f"link {lname!r}: <{role}> {k}"
            g = v.find("geometry")
            if g is None or len(g) == 0:
                raise UrdfError(f"{what} has no <geometry>")
            shape = g[0]
            kind = _tag(shape)
            filename = None
            if kind == "box":
                size = _numbers(shape.get("size", ""), 3, f"{what}: box size")
            elif kind in ("cylinder", "capsule"):
                size = (_attr_number(shape, "radius", 0.0, what), _attr_number(shape, "length", 0.0, what))
            elif kind == "sphere":
                size = (_attr_number(shape, "radius", 0.0, what),)
            elif kind == "mesh":
                filename = shape.get("filename")
                size = _numbers(shape.get("scale", "1 1 1"), 3, f"{what}: mesh scale")
            else:
                raise UrdfError(f"{what}: unknown geometry <{kind}>")
            out.append(Geometry(role, kind, size, _origin(v, what), filename, v.get("name")))
    return out


@dataclass
class _J:
    name: str
    type: str
    parent: str
    child: str
    origin: np.ndarray
    axis: np.ndarray
    lower: float
    upper: float
    index: int


def read_urdf(source, *, geometry: bool = False, mimic: bool = True, max_bytes: int = MAX_BYTES,
              merge_axis_links: bool = True) -> UrdfModel:
    """Read a URDF into a tree, its mimic coupling and (optionally) its geometry.

    Args:
        source: a path, the XML text (starting with ``<``), or bytes.
        geometry: also read each link's visual and collision shapes (meshes are not opened).
        mimic: build the :class:`Coupling` of the ``<mimic>`` tags (a mimic naming no moving
            joint raises); False leaves the coupling the identity, as :func:`load_urdf` does.
        max_bytes: refuse larger inputs before parsing them.
        merge_axis_links: fold the ``<segment>__axis`` links that :func:`save_urdf` writes.

    Raises:
        UrdfError: malformed, hostile or too large input, bad numbers, or links that do not form one tree.
    """
    data, where = _read_source(source, max_bytes)
    root_el = _parse_xml(data, where)
    if _tag(root_el) != "robot":
        raise UrdfError(f"{where}: the root element is <{_tag(root_el)}>, not <robot>")
    if any(isinstance(el.tag, str) and el.tag.startswith(_XACRO_NS) for el in root_el.iter()):
        raise UrdfError(f"{where}: this is a xacro file; expand it first (xacro model.urdf.xacro > model.urdf)")
    robot_name = root_el.get("name", "")

    links: dict[str, object] = {}
    for el in root_el.findall("link"):
        name = el.get("name")
        if not name:
            raise UrdfError(f"{where}: a <link> without a name")
        if name in links:
            raise UrdfError(f"{where}: two links are named {name!r}")
        links[name] = el
        if len(links) > MAX_LINKS:
            raise UrdfError(f"{where}: more than {MAX_LINKS} links; refusing to build it")
    if not links:
        raise UrdfError(f"{where}: no <link> elements")

    joints: list[_J] = []
    names_seen: set[str] = set()
    mimics: dict[str, tuple[str, float, float]] = {}
    for idx, el in enumerate(root_el.findall("joint")):
        jname = el.get("name")
        if not jname:
            raise UrdfError(f"{where}: joint {idx} has no name")
        what = f"joint {jname!r}"
        if jname in names_seen:
            raise UrdfError(f"{where}: two joints are named {jname!r}")
        names_seen.add(jname)
        jtype = el.get("type")
        if jtype not in ("revolute", "continuous", "prismatic", "fixed", "floating", "planar"):
            raise UrdfError(f"{where}: {what} has type {jtype!r}; expected revolute, continuous, prismatic, "
                            f"fixed or floating")
        if jtype == "planar":
            raise UrdfError(f"{where}: {what} is planar; icubkin trees have no planar joints")
        ends = {}
        for end in ("parent", "child"):
            e = el.find(end)
            lname = e.get("link") if e is not None else None
            if not lname:
                raise UrdfError(f"{where}: {what} has no <{end} link=...>")
            if lname not in links:
                raise UrdfError(f"{where}: {what} names {end} link {lname!r}, which is not declared"
                                + _suggest(lname, links))
            ends[end] = lname
        T = _origin(el, what)
        axis = np.array([1.0, 0.0, 0.0])
        a_el = el.find("axis")
        if a_el is not None and jtype in ("revolute", "continuous", "prismatic"):
            axis = np.array(_numbers(a_el.get("xyz", "1 0 0"), 3, f"{what}: <axis xyz>"))
            n = float(np.linalg.norm(axis))
            if n < 1e-12:
                raise UrdfError(f"{where}: {what} has a zero axis")
            axis = axis / n
        lo, up = -math.inf, math.inf
        lim = el.find("limit")
        if jtype in ("revolute", "prismatic") and lim is not None:
            lo = _attr_number(lim, "lower", 0.0, f"{what}: <limit>")
            up = _attr_number(lim, "upper", 0.0, f"{what}: <limit>")
            if lo > up:
                raise UrdfError(f"{where}: {what} has lower limit {lo} above upper limit {up}")
        m_el = el.find("mimic")
        if m_el is not None and jtype in ("revolute", "continuous", "prismatic"):
            master = m_el.get("joint")
            if not master:
                raise UrdfError(f"{where}: {what} has a <mimic> without joint=")
            mimics[jname] = (master, _attr_number(m_el, "multiplier", 1.0, f"{what}: <mimic>"),
                            _attr_number(m_el, "offset", 0.0, f"{what}: <mimic>"))
        joints.append(_J(jname, jtype, ends["parent"], ends["child"], T, axis, lo, up, idx))

    # --- topology: one root, every other link exactly one parent, no cycles --------------
    parent_joint: dict[str, _J] = {}
    children: dict[str, list[_J]] = {n: [] for n in links}
    for j in joints:
        if j.child in parent_joint:
            raise UrdfError(f"{where}: link {j.child!r} has two parent joints, {parent_joint[j.child].name!r} "
                            f"and {j.name!r} (a URDF must be a tree)")
        parent_joint[j.child] = j
        children[j.parent].append(j)
    roots = [n for n in links if n not in parent_joint]
    if not roots:
        raise UrdfError(f"{where}: no root link: the joints form a cycle " + _cycle(next(iter(links)), parent_joint))
    if len(roots) > 1:
        shown = ", ".join(map(repr, roots[:6])) + (", ..." if len(roots) > 6 else "")
        raise UrdfError(f"{where}: {len(roots)} root links (links no joint hangs from a parent): {shown}; "
                        f"a URDF has exactly one")
    root = roots[0]
    order: list[_J] = []
    heap = [(j.index, j.name) for j in children[root]]
    by_name = {j.name: j for j in joints}
    heapq.heapify(heap)
    while heap:
        _, jn = heapq.heappop(heap)
        j = by_name[jn]
        order.append(j)
        for c in children[j.child]:
            heapq.heappush(heap, (c.index, c.name))
    if len(order) != len(joints):
        placed = {j.child for j in order} | {root}
        stray = next(n for n in links if n not in placed)
        raise UrdfError(f"{where}: links unreachable from the root {root!r}: the joints form a cycle "
                        + _cycle(stray, parent_joint))

    # --- floating joint ------------------------------------------------------------------
    floating = [j for j in joints if j.type == "floating"]
    world = None
    tree_root = root
    if floating:
        f = floating[0]
        if len(floating) > 1 or f.parent != root or len(children[root]) != 1:
            raise UrdfError(f"{where}: floating joint {f.name!r}: a floating joint must be the only joint of the "
                            f"root link (the tree's floating base); icubkin has no other floating joints")
        if not np.allclose(f.origin, np.eye(4), rtol=0.0, atol=1e-12):
            raise UrdfError(f"{where}: floating joint {f.name!r} has a non-identity <origin>; the tree's floating "
                            f"base starts at its world frame")
        if f.name in mimics:
            raise UrdfError(f"{where}: floating joint {f.name!r} cannot mimic")
        world, tree_root = root, f.child
        order = order[1:]

    # --- segments ------------------------------------------------------------------------
    segs: list[Segment] = []
    parents: list[str] = []
    for j in order:
        R, p = j.origin[:3, :3], j.origin[:3, 3]
        try:
            if j.type == "fixed":
                joint = Joint.fixed(j.name)
            elif j.type in ("revolute", "continuous"):
                lo, up = (j.lower, j.upper) if j.type == "revolute" else (-math.inf, math.inf)
                joint = Joint.revolute(j.name, R @ j.axis, p, lower=lo, upper=up)
            else:
                joint = Joint.prismatic(j.name, R @ j.axis, lower=j.lower, upper=j.upper)
            segs.append(Segment(j.child, joint, j.origin))
        except ModelError as exc:
            raise UrdfError(f"{where}: joint {j.name!r}: {exc}") from None
        parents.append(j.parent)

    if merge_axis_links:
        segs, parents = _merge_axis_links(segs, parents, children)

    tree = _make_tree(tree_root, bool(floating), segs, parents, where)
    coupling = Coupling.identity(tree)
    if mimic and mimics:
        try:
            coupling = Coupling.from_mimic(tree, mimics)
        except UrdfError as exc:
            raise UrdfError(f"{where}: {exc} (read_urdf(..., mimic=False) reads the joints uncoupled)") from None
    geo = None
    if geometry:
        geo = {n: _geometry(el, n) for n, el in links.items()}
    return UrdfModel(robot_name, tree, coupling, mimics, world, geo)


def _cycle(start: str, parent_joint: Mapping[str, _J]) -> str:
    seen: list[str] = []
    n = start
    while n in parent_joint and n not in seen:
        seen.append(n)
        n = parent_joint[n].parent
    if n in seen:
        loop = seen[seen.index(n):] + [n]
        return "(" + " <- ".join(map(repr, loop)) + ")"
    return ""


def _merge_axis_links(segs, parents, children):
    """Fold ``X__axis`` (moving joint) + fixed joint to ``X`` back into one segment ``X``."""
    index = {s.name: k for k, s in enumerate(segs)}
    segs = list(segs)
    drop: set[int] = set()
    for k, s in enumerate(segs):
        if not s.name.endswith(AXIS_SUFFIX) or not s.joint.is_moving:
            continue
        target = s.name[: -len(AXIS_SUFFIX)]
        kids = children.get(s.name, [])
        if not target or len(kids) != 1 or kids[0].type != "fixed" or kids[0].child != target:
            continue
        t = index[target]
        # the pair's pose: motion(q) @ f_axis @ f_fixed, i.e. one segment with the moving joint
        segs[k] = Segment(target, s.joint, segs[k].f_tip @ segs[t].f_tip)
        drop.add(t)
    keep = [k for k in range(len(segs)) if k not in drop]
    # X keeps its name, so X's children need no renaming; X takes the axis link's place
    return [segs[k] for k in keep], [parents[k] for k in keep]


def _make_tree(root: str, floating: bool, segs: Sequence[Segment], parents: Sequence[str], where: str) -> Tree:
    """One Tree in one step (add_segment per link would be quadratic)."""
    reserved = set(FLOATING_BASE_JOINTS) if floating else set()
    for s in segs:
        if s.name in reserved:
            raise UrdfError(f"{where}: link {s.name!r} clashes with a name the tree reserves "
                            f"({', '.join(FLOATING_BASE_JOINTS)} with a floating base)")
    return Tree.from_segments(zip(segs, parents), root, floating)


def load_urdf(source, *, max_bytes: int = MAX_BYTES) -> Tree:
    """The kinematic tree of a URDF (see :func:`read_urdf`; mimic joints are ordinary joints here)."""
    return read_urdf(source, mimic=False, max_bytes=max_bytes).tree


# ----------------------------------------------------------------------------------------------
# writing
# ----------------------------------------------------------------------------------------------
def _f(v: float) -> str:
    v = float(v)
    if v == 0.0:
        return "0"
    return repr(v)


def _origin_xml(T: np.ndarray) -> str:
    r, p, y = _matrix_rpy(T[:3, :3])
    xyz = " ".join(_f(v) for v in T[:3, 3])
    return f'<origin xyz="{xyz}" rpy="{_f(r)} {_f(p)} {_f(y)}"/>'


def _esc(s: str) -> str:
    from xml.sax.saxutils import quoteattr

    return quoteattr(str(s))


def _bone_frame(v: np.ndarray) -> np.ndarray:
    """A frame at the middle of bone ``v`` (from the link origin) whose z axis runs along it."""
    L = float(np.linalg.norm(v))
    z = v / L
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, y, z])
    T[:3, 3] = v / 2
    return T


def _shapes_inertia(shapes, density: float):
    """Mass [kg], centre of mass (3,) and inertia (3, 3) about it of solid shapes, overlaps ignored."""
    parts = []
    for kind, size, T in shapes:
        if kind == "sphere":
            r = size[0]
            m = density * 4.0 / 3.0 * math.pi * r ** 3
            I = np.eye(3) * 0.4 * m * r * r
        elif kind == "cylinder":
            r, h = size
            m = density * math.pi * r * r * h
            I = np.diag([m * (3 * r * r + h * h) / 12.0] * 2 + [0.5 * m * r * r])
        else:
            a, b, c = size
            m = density * a * b * c
            I = np.diag([m * (b * b + c * c), m * (a * a + c * c), m * (a * a + b * b)]) / 12.0
        R = T[:3, :3]
        parts.append((m, T[:3, 3], R @ I @ R.T))
    M = sum(p[0] for p in parts)
    com = sum(p[0] * p[1] for p in parts) / M
    I = np.zeros((3, 3))
    for m, c, Ic in parts:
        d = c - com
        I += Ic + m * (np.dot(d, d) * np.eye(3) - np.outer(d, d))
    return M, com, I


def _exported_segments(tree: Tree) -> list[Segment]:
    segs = list(tree.segments)
    return segs[len(FLOATING_BASE_JOINTS):] if tree.floating_base else segs


def urdf_string(model, *, name: str = "icubkin_robot", geometry: bool = True, coupling: Coupling | None = None,
                bone_radius: float | None = None, density: float = 1000.0,
                effort: float = 100.0, velocity: float = 10.0) -> str:
    """The URDF text of a tree (see :func:`save_urdf`)."""
    if isinstance(model, CoupledTree):
        tree, coupling = model.tree, (model.coupling if coupling is None else coupling)
    elif isinstance(model, UrdfModel):
        tree, coupling = model.tree, (model.coupling if coupling is None else coupling)
    elif isinstance(model, Tree):
        tree = model
    else:
        raise UrdfError(f"save_urdf takes a Tree or a CoupledTree, got {type(model).__name__}")
    if coupling is not None and coupling.joints != tree.joint_names:
        raise UrdfError("the coupling does not belong to this tree (its joints differ)")
    mimic = coupling.mimic_rows() if coupling is not None else {}
    unexpressed = coupling.independent_rows() if coupling is not None else ()

    segs = _exported_segments(tree)
    root = tree.root
    link_names = {root} | {s.name for s in segs}
    used_joint_names: set[str] = set(tree.joint_names)

    def fixed_joint_name(preferred: str) -> str:
        """A unique name for a fixed joint (moving joints keep theirs; URDF names every joint)."""
        n, k = preferred, 1
        while n in used_joint_names:
            n, k = f"{preferred}_{k}", k + 1
        used_joint_names.add(n)
        return n

    # per link: the URDF frame of each of its child joints, to draw bones to
    joints_xml: list[str] = []
    child_origins: dict[str, list[np.ndarray]] = {n: [] for n in link_names}
    extra_links: list[str] = []
    for s in segs:
        parent = tree.parent_of(s.name)
        if tree.floating_base and parent == tree.base_name:
            parent = root
        j = s.joint
        P = s.pose(0.0)
        if j.type == JointType.FIXED:
            jn = fixed_joint_name(j.name or f"{s.name}_joint")
            joints_xml.append(f'  <joint name={_esc(jn)} type="fixed">\n    {_origin_xml(s.f_tip)}\n'
                              f'    <parent link={_esc(parent)}/>\n    <child link={_esc(s.name)}/>\n  </joint>')
            child_origins[parent].append(s.f_tip[:3, 3])
            continue
        a = np.asarray(j.axis)
        lo, up = j.lower, j.upper
        if j.type == JointType.REVOLUTE:
            kind = "continuous" if (lo == -math.inf and up == math.inf) else "revolute"
        else:
            kind = "prismatic"
        if kind != "continuous" and not (math.isfinite(lo) and math.isfinite(up)):
            raise UrdfError(f"joint {j.name!r} has limits [{lo}, {up}]; URDF cannot write an unlimited "
                            f"{'prismatic joint' if kind == 'prismatic' else 'side of a revolute joint'}")
        limit = "" if kind == "continuous" else \
            f'\n    <limit lower="{_f(lo)}" upper="{_f(up)}" effort="{_f(effort)}" velocity="{_f(velocity)}"/>'
        if j.name in mimic:
            m, k, c = mimic[j.name]
            limit += f'\n    <mimic joint={_esc(m)} multiplier="{_f(k)}" offset="{_f(c)}"/>'
        on_axis = True
        if j.type == JointType.REVOLUTE:
            o = np.asarray(j.origin)
            d = P[:3, 3] - o
            off = d - np.dot(d, a) * a
            on_axis = float(np.linalg.norm(off)) <= 1e-12 * max(1.0, float(np.linalg.norm(P[:3, 3])))
        if on_axis:
            J = P
            child = s.name
        else:
            J = np.eye(4)
            J[:3, :3] = P[:3, :3]
            J[:3, 3] = j.origin
            child = s.name + AXIS_SUFFIX
            if child in link_names:
                raise UrdfError(f"cannot write the axis link {child!r}: a segment has that name")
            extra_links.append(child)
            child_origins[child] = []
        axis_u = P[:3, :3].T @ a
        joints_xml.append(f'  <joint name={_esc(j.name)} type="{kind}">\n    {_origin_xml(J)}\n'
                          f'    <axis xyz="{" ".join(_f(v) for v in axis_u)}"/>\n'
                          f'    <parent link={_esc(parent)}/>\n    <child link={_esc(child)}/>{limit}\n  </joint>')
        child_origins[parent].append(J[:3, 3])
        if not on_axis:
            X = np.eye(4)
            X[:3, 3] = P[:3, :3].T @ (P[:3, 3] - np.asarray(j.origin))
            fn = fixed_joint_name(f"{s.name}{AXIS_SUFFIX}_fixed")
            joints_xml.append(f'  <joint name={_esc(fn)} type="fixed">\n    {_origin_xml(X)}\n'
                              f'    <parent link={_esc(child)}/>\n    <child link={_esc(s.name)}/>\n  </joint>')
            child_origins[child].append(X[:3, 3])

    # geometry sizes from the robot's scale
    bones = [float(np.linalg.norm(v)) for vs in child_origins.values() for v in vs]
    bones = [b for b in bones if b > 1e-6]
    if bone_radius is None:
        bone_radius = min(0.03, max(0.002, 0.1 * float(np.median(bones)))) if bones else 0.01
    r = float(bone_radius)

    def link_xml(lname: str, with_inertial: bool) -> str:
        if not geometry:
            return f"  <link name={_esc(lname)}/>"
        shapes = [("sphere", (r,), np.eye(4))]
        for v in child_origins.get(lname, []):
            L = float(np.linalg.norm(v))
            if L > 2 * r:
                shapes.append(("cylinder", (0.7 * r, L), _bone_frame(v)))
        if not child_origins.get(lname) and lname != root:
            shapes.append(("box", (2.4 * r, 2.4 * r, 2.4 * r), np.eye(4)))
        body = []
        for role in ("visual", "collision"):
            for kind, size, T in shapes:
                if kind == "sphere":
                    g = f'<sphere radius="{_f(size[0])}"/>'
                elif kind == "cylinder":
                    g = f'<cylinder radius="{_f(size[0])}" length="{_f(size[1])}"/>'
                else:
                    g = f'<box size="{" ".join(_f(v) for v in size)}"/>'
                mat = '\n      <material name="icubkin_grey"/>' if role == "visual" else ""
                body.append(f"    <{role}>\n      {_origin_xml(T)}\n      <geometry>{g}</geometry>{mat}\n    </{role}>")
        if with_inertial:
            m, com, I = _shapes_inertia(shapes, density)
            body.insert(0, f'    <inertial>\n      <origin xyz="{" ".join(_f(v) for v in com)}" rpy="0 0 0"/>\n'
                           f'      <mass value="{_f(m)}"/>\n'
                           f'      <inertia ixx="{_f(I[0, 0])}" ixy="{_f(I[0, 1])}" ixz="{_f(I[0, 2])}" '
                           f'iyy="{_f(I[1, 1])}" iyz="{_f(I[1, 2])}" izz="{_f(I[2, 2])}"/>\n    </inertial>')
        return f"  <link name={_esc(lname)}>\n" + "\n".join(body) + "\n  </link>"

    out = ['<?xml version="1.0"?>',
           "<!-- Written by icubkin (kinematics). Joint origins, axes and limits are the model's. -->"]
    if geometry:
        out.append(f"<!-- Geometry is schematic (spheres at link frames, cylinders of radius {r:.4g} m to the child "
                   f"joints, boxes on end links). INERTIALS ARE ESTIMATES: uniform density {density:g} kg/m^3 over "
                   f"those shapes, not the robot's masses. -->")
    out.append(f"<!-- <limit> effort and velocity are placeholders ({effort:g}, {velocity:g}): icubkin models no "
               f"dynamics. -->")
    if any(s.name + AXIS_SUFFIX in extra_links for s in segs):
        out.append(f"<!-- Links ending in '{AXIS_SUFFIX}' carry a joint whose axis misses the frame of the link "
                   f"after them (DH frames); icubkin folds each pair back into one segment on import. -->")
    if unexpressed:
        out.append("<!-- COUPLING NOT EXPRESSIBLE AS <mimic>: q_full = A q_act + b with actuated coordinates "
                   + ", ".join(coupling.actuated) + "; rows "
                   + "; ".join(f"{n} = " + " + ".join(f"{coupling.A[i, k]:g}*{coupling.actuated[k]}"
                                                       for k in np.flatnonzero(coupling.A[i]))
                               + (f" + {coupling.b[i]:g}" if coupling.b[i] else "")
                               for i, n in enumerate(coupling.joints) if n in unexpressed)
                   + ". These joints are written as independent joints. -->")
    if tree.floating_base:
        out.append("<!-- The tree has a floating base: link 'world' and a floating joint. -->")
    out.append(f"<robot name={_esc(name)}>")
    if geometry:
        out.append('  <material name="icubkin_grey">\n    <color rgba="0.7 0.7 0.72 1"/>\n  </material>')
    if tree.floating_base:
        world = "world" if "world" not in link_names else "world_frame"
        fname = "floating_base_joint"
        out.append(f"  <link name={_esc(world)}/>")
        out.append(f'  <joint name={_esc(fname)} type="floating">\n    <parent link={_esc(world)}/>\n'
                   f"    <child link={_esc(root)}/>\n  </joint>")
    out.append(link_xml(root, with_inertial=tree.floating_base))
    joint_iter = iter(joints_xml)
    for s in segs:
        if s.name + AXIS_SUFFIX in extra_links:
            out.append(f"  <link name={_esc(s.name + AXIS_SUFFIX)}/>")
            out.append(next(joint_iter))
            out.append(next(joint_iter))
        else:
            out.append(next(joint_iter))
        out.append(link_xml(s.name, with_inertial=True))
    out.append("</robot>\n")
    return "\n".join(out)


def save_urdf(model, path, **options) -> str:
    """Write a tree (or a :class:`CoupledTree`) as URDF to ``path``; returns the text.

    Options (keywords): ``name`` (robot name), ``geometry`` (default True),
    ``coupling`` (mimic rows where expressible; others are noted in a comment),
    ``bone_radius`` [m] (default: a tenth of the median bone), ``density`` [kg/m^3]
    for the estimated inertials, ``effort``/``velocity`` placeholders of ``<limit>``.
    Unlimited revolute joints are written as continuous; an unlimited prismatic
    joint (or one unlimited side of a revolute joint) raises :class:`UrdfError`.
    """
    text = urdf_string(model, **options)
    Path(path).write_text(text, encoding="utf-8")
    return text
