"""Masses for the DH models (the seed's 2008 tables and iKin's versions), from the matching official URDF.

The DH models carry no mass data. :func:`transfer_masses` gives them the bodies of an official
``icub-models`` URDF: for every joint both models have (matched by name), the URDF body that joint
moves (its child link with every fixed link below it folded in, :func:`fold_fixed_tree`) is
expressed in the DH segment of that joint through the two models' poses at ``q = 0``, both taken in
the iCub root frame (the URDF's ``root_link``). The bodies fixed to the URDF's root (``root_link``,
and ``base_link`` where there is one) become the DH tree's ``root_inertia``. So at ``q = 0`` every
body sits where the URDF has it, and the total mass is the URDF's; at other ``q`` each body follows
its DH segment, so the CoM differs from the URDF's by what the kinematics differ (docs/inertia.md
gives the numbers). What does not map: joints of the DH model the URDF lacks (the eyes: the URDF
head carries their mass) get no body; URDF bodies on joints the DH model lacks are listed in the
:class:`Transfer` (none for the matching pairs of :data:`MATCHING`).

Frames: the DH tree's own; inertias of its segments in their tip frames, SI units.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ... import spatial
from ...errors import ModelError
from ...model.compiled import compile
from ...model.coupling import CoupledTree
from ...model.inertia import Inertia
from ...model.massmodel import fold_fixed_tree
from ...model.tree import FLOATING_BASE_JOINTS, Tree
from .official import icub_urdf

__all__ = ["MATCHING", "Transfer", "transfer_masses", "with_official_masses"]

#: the official URDF whose masses each DH model takes (docs/icub_versions.md: the closest hardware)
MATCHING = {"seed": "iCubLisboa01", "v1": "iCubLisboa01", "v2": "iCubGenova03", "v2.5": "iCubGazeboV2_5"}
_ROOT_LINK = "root_link"


@dataclass(frozen=True)
class Transfer:
    """What :func:`transfer_masses` did.

    Attributes:
        tree: the DH tree with the URDF's bodies.
        mapped: ``{joint: URDF link}`` whose body went on that joint's DH segment.
        massless: DH joints with no URDF body (e.g. the eyes).
        unmapped: ``{URDF link: mass [kg]}`` on joints the DH tree lacks (their mass is lost).
        root_mass: the mass fixed to the root [kg].
    """

    tree: Tree
    mapped: dict[str, str]
    massless: tuple[str, ...]
    unmapped: dict[str, float]
    root_mass: float


def transfer_masses(dh: Tree, urdf: Tree) -> Transfer:
    """The URDF's bodies on the DH tree's segments (see the module docstring).

    Args:
        dh: a DH model in the iCub root frame (``icubkin.icub()``, ``ikin_tree(...)``), fixed or floating.
        urdf: an official model (``icubkin.icub_urdf(name)``) with a fixed base.
    """
    if urdf.floating_base:
        raise ModelError("transfer_masses reads the URDF with a fixed base (icub_urdf(name, floating_base=False))")
    model = compile(urdf)
    segs, _, base = fold_fixed_tree(model)
    zero_u = {n: T for n, T in zip(urdf.segment_names, urdf.fk_all(np.zeros(urdf.nq)))}
    # the iCub root frame is the URDF's root_link (the root itself, or a fixed link under base_link)
    to_root = spatial.inverse(zero_u[_ROOT_LINK]) if _ROOT_LINK in zero_u else np.eye(4)
    zero_d = {n: T for n, T in zip(dh.segment_names, dh.fk_all(np.zeros(dh.nq)))}
    if dh.floating_base:  # at q = 0 the floating base puts the root at the world's origin
        zero_d = {n: T for n, T in zero_d.items() if n not in FLOATING_BASE_JOINTS}
    by_joint = {s.joint.name: s.name for s in dh.segments if s.joint.is_moving}
    bodies: dict[str, Inertia] = {}
    mapped: dict[str, str] = {}
    unmapped: dict[str, float] = {}
    for seg in segs:
        if seg.inertia is None:
            continue
        target = by_joint.get(seg.joint.name)
        if target is None:
            unmapped[seg.name] = seg.inertia.mass
            continue
        # the folded segment keeps its link's tip frame: re-express its body in the DH segment's
        X = spatial.inverse(zero_d[target]) @ to_root @ zero_u[seg.name]
        bodies[target] = seg.inertia.transformed(X)
        mapped[seg.joint.name] = seg.name
    root_body = None if base is None else base.transformed(to_root)
    pairs = []
    skip = len(FLOATING_BASE_JOINTS) if dh.floating_base else 0
    for seg in dh.segments[skip:]:
        pairs.append((seg.with_inertia(bodies.get(seg.name, seg.inertia)), dh.parent_of(seg.name)))
    if dh.floating_base:  # the root body is a segment of a floating tree
        pairs = [(s, dh.root if p == dh.base_name else p) for s, p in pairs]
    tree = Tree.from_segments(pairs, dh.root, dh.floating_base, root_inertia=root_body)
    massless = tuple(j for j in dh.joint_names if j not in mapped and j not in FLOATING_BASE_JOINTS)
    return Transfer(tree, mapped, massless, unmapped, 0.0 if root_body is None else root_body.mass)


def with_official_masses(robot, version: str = "seed", urdf: str | None = None):
    """``robot`` (a DH :class:`Tree`, or a :class:`CoupledTree` from ``build_ikin``) with the masses of
    the official URDF matching ``version`` (:data:`MATCHING`; ``urdf`` names another)."""
    name = urdf or MATCHING.get(version)
    if name is None:
        raise ModelError(f"no official URDF matches version {version!r}; known: {', '.join(MATCHING)}")
    source = icub_urdf(name)
    if isinstance(robot, CoupledTree):
        return CoupledTree(transfer_masses(robot.tree, source).tree, robot.coupling)
    return transfer_masses(robot, source).tree
