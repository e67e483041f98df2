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

import heapq
import math
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ModelError, UrdfError, did_you_mean
from ..model.coupling import CoupledTree, Coupling
from ..model.joint import Joint
from ..model.segment import Segment
from ..model.tree import FLOATING_BASE_JOINTS, Tree
from .urdf_types import AXIS_SUFFIX, UrdfModel, matrix_rpy

__all__ = [
    "UrdfError",
    "Coupling",
    "CoupledTree",
    "UrdfModel",
    "Geometry",
    "load_urdf",
    "read_urdf",
    "save_urdf",
    "urdf_string",
    "MAX_BYTES",
    "AXIS_SUFFIX",
]

#: Files (and strings) above this size are refused before parsing [bytes].
MAX_BYTES = 10 * 1024 * 1024
#: At most this many links (a guard against pathological files well under MAX_BYTES).
MAX_LINKS = 20_000
#: Suffix of the extra link the exporter writes where a joint axis misses the segment's frame.

_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_NONFINITE = re.compile(r"[+-]?(?:nan|inf|infinity)", re.IGNORECASE)
_XACRO_NS = "{http://www.ros.org/wiki/xacro}"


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


def _read_source(source, max_bytes: int) -> tuple[bytes, str]:
    """The bytes of ``source`` (path, XML text, or bytes) and a label for messages."""
    if isinstance(source, (bytes, bytearray, memoryview)):
        data = bytes(source)
        where = "<URDF bytes>"
        if not data.strip():
            raise UrdfError("the URDF source is empty: give a file path, the XML text or bytes")
    elif isinstance(source, str) and source.lstrip("\ufeff \t\r\n").startswith("<"):
        if len(source) > max_bytes:
            raise UrdfError(
                f"<URDF string>: {len(source)} characters is above the limit of {max_bytes} "
                f"(max_bytes); refusing to parse it"
            )
        return source.encode("utf-8"), "<URDF string>"
    elif isinstance(source, (str, os.PathLike)):
        if not os.fspath(source).strip():
            raise UrdfError("the URDF source is empty: give a file path, the XML text or bytes")
        path = Path(source)
        where = str(path)
        try:
            size = path.stat().st_size
        except FileNotFoundError:
            raise UrdfError(f"no such URDF file: {where}") from None
        except OSError as exc:
            raise UrdfError(f"cannot read {where}: {exc.strerror or exc}") from None
        except ValueError as exc:  # a NUL character: no file system has such a path
            raise UrdfError(f"not a file path, nor XML text: {where[:80]!r} ({exc})") from None
        if not path.is_file():
            raise UrdfError(f"{where} is not a file")
        if size > max_bytes:
            raise UrdfError(
                f"{where}: {size} bytes is above the limit of {max_bytes} bytes (max_bytes); refusing to parse it"
            )
        with open(path, "rb") as fh:
            data = fh.read(max_bytes + 1)
    else:
        raise UrdfError(f"a URDF source is a path, XML text or bytes, got {type(source).__name__}")
    if len(data) > max_bytes:
        raise UrdfError(
            f"{where}: {len(data)} bytes is above the limit of {max_bytes} bytes (max_bytes); refusing to parse it"
        )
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
        raise UrdfError(
            f"{where}: refused: {exc} (URDF needs no entities, DTDs or external references; "
            f"the file may be an entity-expansion attack)"
        ) from None
    except ET.ParseError as exc:
        raise UrdfError(f"{where}: not well-formed XML: {exc}") from None
    except (LookupError, ValueError) as exc:  # an unknown encoding in the XML declaration, say
        raise UrdfError(f"{where}: cannot be parsed: {exc}") from None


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
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


_matrix_rpy = matrix_rpy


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


def read_urdf(
    source, *, geometry: bool = False, mimic: bool = True, max_bytes: int = MAX_BYTES, merge_axis_links: bool = True
) -> UrdfModel:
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
            raise UrdfError(
                f"{where}: {what} has type {jtype!r}; expected revolute, continuous, prismatic, fixed or floating"
            )
        if jtype == "planar":
            raise UrdfError(f"{where}: {what} is planar; icubkin trees have no planar joints")
        ends = {}
        for end in ("parent", "child"):
            e = el.find(end)
            lname = e.get("link") if e is not None else None
            if not lname:
                raise UrdfError(f"{where}: {what} has no <{end} link=...>")
            if lname not in links:
                raise UrdfError(
                    f"{where}: {what} names {end} link {lname!r}, which is not declared" + did_you_mean(lname, links)
                )
            ends[end] = lname
        T = _origin(el, what)
        axis = np.array([1.0, 0.0, 0.0])
        a_el = el.find("axis")
        if a_el is not None and jtype in ("revolute", "continuous", "prismatic"):
            axis = np.array(_numbers(a_el.get("xyz", "1 0 0"), 3, f"{what}: <axis xyz>"))
            n = math.hypot(*axis)  # no overflow for a huge axis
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
            mimics[jname] = (
                master,
                _attr_number(m_el, "multiplier", 1.0, f"{what}: <mimic>"),
                _attr_number(m_el, "offset", 0.0, f"{what}: <mimic>"),
            )
        joints.append(_J(jname, jtype, ends["parent"], ends["child"], T, axis, lo, up, idx))

    # --- topology: one root, every other link exactly one parent, no cycles --------------
    parent_joint: dict[str, _J] = {}
    children: dict[str, list[_J]] = {n: [] for n in links}
    for j in joints:
        if j.child in parent_joint:
            raise UrdfError(
                f"{where}: link {j.child!r} has two parent joints, {parent_joint[j.child].name!r} "
                f"and {j.name!r} (a URDF must be a tree)"
            )
        parent_joint[j.child] = j
        children[j.parent].append(j)
    roots = [n for n in links if n not in parent_joint]
    if not roots:
        raise UrdfError(f"{where}: no root link: the joints form a cycle " + _cycle(next(iter(links)), parent_joint))
    if len(roots) > 1:
        shown = ", ".join(map(repr, roots[:6])) + (", ..." if len(roots) > 6 else "")
        raise UrdfError(
            f"{where}: {len(roots)} root links (links no joint hangs from a parent): {shown}; a URDF has exactly one"
        )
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
        raise UrdfError(
            f"{where}: links unreachable from the root {root!r}: the joints form a cycle " + _cycle(stray, parent_joint)
        )

    # --- floating joint ------------------------------------------------------------------
    floating = [j for j in joints if j.type == "floating"]
    world = None
    tree_root = root
    if floating:
        f = floating[0]
        if len(floating) > 1 or f.parent != root or len(children[root]) != 1:
            raise UrdfError(
                f"{where}: floating joint {f.name!r}: a floating joint must be the only joint of the "
                f"root link (the tree's floating base); icubkin has no other floating joints"
            )
        if not np.allclose(f.origin, np.eye(4), rtol=0.0, atol=1e-12):
            raise UrdfError(
                f"{where}: floating joint {f.name!r} has a non-identity <origin>; the tree's floating "
                f"base starts at its world frame"
            )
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
        loop = seen[seen.index(n) :] + [n]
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
            raise UrdfError(
                f"{where}: link {s.name!r} clashes with a name the tree reserves "
                f"({', '.join(FLOATING_BASE_JOINTS)} with a floating base)"
            )
    return Tree.from_segments(zip(segs, parents), root, floating)


def load_urdf(source, *, max_bytes: int = MAX_BYTES) -> Tree:
    """The kinematic tree of a URDF (see :func:`read_urdf`; mimic joints are ordinary joints here)."""
    return read_urdf(source, mimic=False, max_bytes=max_bytes).tree


# the writer lives in its own module (it does not import this one); its names are re-exported here
from .urdf_export import save_urdf, urdf_string  # noqa: E402
