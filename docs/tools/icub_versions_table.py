#!/usr/bin/env python3
"""Regenerate the tables of docs/icub_versions.md: iKin's iCub versions against the official URDFs.

Every number comes from ``icubkin.robots.icub.ikin.build_ikin`` and the URDFs of
the ``icub-models`` package (read with ``icubkin.io.urdf.load_urdf``), through
the functions below; nothing is typed in by hand. The doc holds each table
between ``<!-- BEGIN GENERATED: name -->`` and ``<!-- END GENERATED: name -->``.

Method: joints are matched by name; ``N`` configurations are drawn uniformly
inside the intersection of both models' limits (seeded); both models are put in
the same configuration and the URDF's ``*_dh_frame`` links are compared with
iKin's frames of the same name (``r_hand_dh_frame`` with ``r_hand``,
``r_foot_dh_frame`` with ``r_foot``, ``imu_frame`` with ``head_imu``), the URDF
poses taken relative to its ``root_link``. Position error: distance [mm];
orientation error: angle of ``R_ikin^T R_urdf`` [deg]; max and median over the
configurations (and over both sides). No icub-models URDF has eyes, so the head
is checked by its three neck joint axes (angle [deg] and distance [mm] between
iKin's axis line and the URDF's, worst over the configurations).

Usage::

    python docs/tools/icub_versions_table.py           # print the generated blocks
    python docs/tools/icub_versions_table.py --write   # rewrite them in docs/icub_versions.md
    python docs/tools/icub_versions_table.py --check   # exit 1 when the doc differs
"""

from __future__ import annotations

import argparse
import re
import sys
from functools import lru_cache
from pathlib import Path

import numpy as np

import icubkin
from icubkin import spatial
from icubkin.io.urdf import load_urdf
from icubkin.robots.icub.ikin import PART_VERSIONS, VERSIONS, build_ikin

DOC = Path(__file__).resolve().parents[1] / "icub_versions.md"
N = 200
SEED = 2024

#: iKin robot version -> the icub-models robot of that hardware (see the doc for the choice).
PAIRS = (
    ("v1", "iCubLisboa01"),
    ("v2", "iCubGenova03"),
    ("v2.5", "iCubGazeboV2_5"),
    ("v2.5", "iCubGazeboV2_6"),
    ("v2.5", "iCubGazeboV2_7"),
)
HANDS = (("r_hand_dh_frame", "r_hand"), ("l_hand_dh_frame", "l_hand"))
FEET = (("r_foot_dh_frame", "r_foot"), ("l_foot_dh_frame", "l_foot"))
FOREARMS = (("r_forearm_dh_frame", "r_wrist_prosup"), ("l_forearm_dh_frame", "l_wrist_prosup"))
UPPER_LEGS = (("r_upper_leg_dh_frame", "r_hip_yaw"), ("l_upper_leg_dh_frame", "l_hip_yaw"))
IMU = (("imu_frame", "head_imu"),)
NECK = ("neck_pitch", "neck_roll", "neck_yaw")


def icub_models_robots() -> list[str]:
    import icub_models

    return sorted(n for n in icub_models.get_robot_names() if n.startswith("iCub"))


@lru_cache(maxsize=None)
def urdf_tree(robot: str):
    import icub_models

    return load_urdf(icub_models.get_model_file(robot))


def rot_err_deg(A, B) -> np.ndarray:
    M = np.swapaxes(A[..., :3, :3], -1, -2) @ B[..., :3, :3]
    c = np.clip((np.trace(M, axis1=-2, axis2=-1) - 1.0) / 2.0, -1.0, 1.0)
    return np.degrees(np.arccos(c))


def common_configurations(a, b, n: int = N, seed: int = SEED):
    """(Qa, Qb): the same values on the joints both trees have, uniform in both limits; others 0."""
    common = [j for j in a.joint_names if j in b.joint_names]
    ia = [a.joint_names.index(j) for j in common]
    ib = [b.joint_names.index(j) for j in common]
    lo = np.maximum(np.asarray(a.lower)[ia], np.asarray(b.lower)[ib])
    up = np.minimum(np.asarray(a.upper)[ia], np.asarray(b.upper)[ib])
    lo, up = np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(up), up, np.pi)
    up = np.maximum(up, lo)
    Qc = lo + (up - lo) * np.random.default_rng(seed).random((n, len(common)))
    Qa, Qb = np.zeros((n, a.nq)), np.zeros((n, b.nq))
    Qa[:, ia], Qb[:, ib] = Qc, Qc
    return Qa, Qb


def _poses(tree, Q):
    T = tree.fk_all(Q)
    return {name: T[:, k] for k, name in enumerate(tree.segment_names)}


def frame_errors(ik, urdf, pairs, Q_ik, Q_u) -> dict | None:
    """Position [mm] and orientation [deg] errors, max and median over configurations and pairs."""
    Pi, Pu = _poses(ik, Q_ik), _poses(urdf, Q_u)
    T0 = spatial.inverse(Pu["root_link"]) if "root_link" in Pu else np.eye(4)
    pos, rot = [], []
    for un, iname in pairs:
        if un not in Pu:
            return None
        U = T0 @ Pu[un]
        I = Pi[iname]
        pos.append(1000.0 * np.linalg.norm(I[:, :3, 3] - U[:, :3, 3], axis=-1))
        rot.append(rot_err_deg(I, U))
    pos, rot = np.concatenate(pos), np.concatenate(rot)
    return {
        "pos_max": float(pos.max()),
        "pos_med": float(np.median(pos)),
        "rot_max": float(rot.max()),
        "rot_med": float(np.median(rot)),
    }


def axis_lines(tree, Q):
    """{joint: (points (n, 3), unit directions (n, 3))} of every moving joint, in the base frame."""
    P = _poses(tree, Q)
    out = {}
    for s in tree.segments:
        j = s.joint
        if not j.is_moving:
            continue
        p = tree.parent_of(s.name)
        Tp = np.broadcast_to(np.eye(4), (Q.shape[0], 4, 4)) if p == tree.base_name else P[p]
        out[j.name] = (Tp[:, :3, :3] @ np.asarray(j.origin) + Tp[:, :3, 3], Tp[:, :3, :3] @ np.asarray(j.axis))
    return out


def line_distance(p1, d1, p2, d2) -> np.ndarray:
    c = np.cross(d1, d2)
    n = np.linalg.norm(c, axis=-1)
    par = np.linalg.norm(np.cross(p2 - p1, d1), axis=-1)
    skew = np.abs(np.einsum("ij,ij->i", p2 - p1, c)) / np.where(n > 1e-9, n, 1.0)
    return np.where(n > 1e-6, skew, par)


def axis_errors(ik, urdf, joints, Q_ik, Q_u) -> dict:
    """Worst angle [deg] and distance [mm] between matching joint axis lines."""
    A, B = axis_lines(ik, Q_ik), axis_lines(urdf, Q_u)
    T0 = None
    if "root_link" in urdf.segment_names and urdf.root != "root_link":
        T0 = spatial.inverse(urdf.fk_all(Q_u)[:, urdf.segment_names.index("root_link")])
    ang, dist = [], []
    for j in joints:
        (p1, d1), (p2, d2) = A[j], B[j]
        if T0 is not None:
            p2 = np.einsum("nij,nj->ni", T0[:, :3, :3], p2) + T0[:, :3, 3]
            d2 = np.einsum("nij,nj->ni", T0[:, :3, :3], d2)
        cos = np.clip(np.abs(np.einsum("ij,ij->i", d1, d2)), -1.0, 1.0)
        ang.append(np.degrees(np.arccos(cos)))
        dist.append(1000.0 * line_distance(p1, d1, p2, d2))
    return {"ang_max": float(np.max(ang)), "dist_max": float(np.max(dist))}


@lru_cache(maxsize=None)
def _compare(version: str, robot: str, parts: tuple) -> dict:
    ik = build_ikin(version, **dict(parts)).tree
    u = urdf_tree(robot)
    Qi, Qu = common_configurations(ik, u)
    return {
        "hand": frame_errors(ik, u, HANDS, Qi, Qu),
        "foot": frame_errors(ik, u, FEET, Qi, Qu),
        "forearm": frame_errors(ik, u, FOREARMS, Qi, Qu),
        "upper_leg": frame_errors(ik, u, UPPER_LEGS, Qi, Qu),
        "imu": frame_errors(ik, u, IMU, Qi, Qu),
        "neck": axis_errors(ik, u, NECK, Qi, Qu),
    }


def compare(version: str, robot: str, **parts) -> dict:
    """Errors of iKin ``version`` (parts overridden by ``arms=``, ``legs=``, ``head=``) against ``robot``."""
    return _compare(version, robot, tuple(sorted(parts.items())))


def best_parts(robot: str) -> dict:
    """Per part, every iKin part version's error on this URDF (hands, feet, neck axes)."""
    out = {}
    for arms in PART_VERSIONS["arms"]:
        out.setdefault("arms", {})[arms] = compare("v1", robot, arms=arms)["hand"]
    for legs in PART_VERSIONS["legs"]:
        out.setdefault("legs", {})[legs] = compare("v1", robot, legs=legs)["foot"]
    for head in ("v1", "v2"):
        out.setdefault("head", {})[head] = compare("v1", robot, head=head)["neck"]
    return out


def flipped_joints(a, b) -> list[str]:
    """Joints of both trees whose axes point opposite ways at q = 0 (same line, other sense)."""
    A = axis_lines(a, np.zeros((1, a.nq)))
    B = axis_lines(b, np.zeros((1, b.nq)))
    return [j for j in a.joint_names if j in B and float(np.dot(A[j][1][0], B[j][1][0])) < -0.5]


def seed_vs_ikin(version: str, align_signs: bool = False) -> dict:
    """The seed's 2008 model against iKin's: hands, feet (pose), head and eyes (position, eyes at 0).

    With ``align_signs``, iKin's q is the seed's with the flipped joints negated.
    """
    seed = icubkin.icub()
    ik = build_ikin(version).tree
    Qs, Qi = common_configurations(seed, ik)
    if align_signs:
        for j in flipped_joints(seed, ik):
            Qi[:, ik.joint_names.index(j)] *= -1.0
    Ps, Pi = _poses(seed, Qs), _poses(ik, Qi)
    out = {}
    for what, names in (
        ("hand", ("r_hand", "l_hand")),
        ("foot", ("r_foot", "l_foot")),
        ("head", ("head",)),
        ("eye", ("r_eye", "l_eye")),
    ):
        pos = np.concatenate([1000 * np.linalg.norm(Ps[n][:, :3, 3] - Pi[n][:, :3, 3], axis=-1) for n in names])
        rot = np.concatenate([rot_err_deg(Ps[n], Pi[n]) for n in names])
        out[what] = {
            "pos_max": float(pos.max()),
            "pos_med": float(np.median(pos)),
            "rot_max": float(rot.max()),
            "rot_med": float(np.median(rot)),
        }
    return out


# ---------------------------------------------------------------------------------------------
def num(x, nd: int = 2) -> str:
    return "—" if x is None else f"{x:.{nd}f}"


def pr(e, nd=2) -> tuple[str, str]:
    if e is None:
        return "—", "—"
    return f"{num(e['pos_max'], nd)} / {num(e['pos_med'], nd)}", f"{num(e['rot_max'], 3)} / {num(e['rot_med'], 3)}"


def render_versions() -> str:
    lines = [
        "| iKin version | official URDF | hand pos [mm] max / med | hand rot [deg] max / med | foot pos [mm] max / med "
        "| foot rot [deg] max / med | neck axes: angle [deg] / distance [mm] | IMU pos [mm] max / med | eyes |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for version, robot in PAIRS:
        c = compare(version, robot)
        hp, hr = pr(c["hand"])
        fp, fr = pr(c["foot"])
        ip, _ = pr(c["imu"])
        neck = f"{num(c['neck']['ang_max'], 3)} / {num(c['neck']['dist_max'])}"
        lines.append(f"| {version} | {robot} | {hp} | {hr} | {fp} | {fr} | {neck} | {ip} | no URDF eyes |")
    return "\n".join(lines)


def render_parts() -> str:
    lines = [
        "| URDF | arms: hand pos max [mm] per iKin arm version | legs: foot pos max [mm] per iKin leg version "
        "| head: neck axis distance max [mm] per iKin head version |",
        "|---|---|---|---|",
    ]
    for robot in icub_models_robots():
        b = best_parts(robot)

        def cell(part, key):
            items = sorted(b[part].items(), key=lambda kv: kv[1][key] if kv[1] else 1e9)
            return ", ".join(
                f"{'**' if k == 0 else ''}{v}: {num(e[key] if e else None)}{'**' if k == 0 else ''}"
                for k, (v, e) in enumerate(items)
            )

        lines.append(
            f"| {robot} | {cell('arms', 'pos_max')} | {cell('legs', 'pos_max')} | {cell('head', 'dist_max')} |"
        )
    return "\n".join(lines)


def render_details() -> str:
    lines = [
        "| iKin version | official URDF | forearm pos [mm] max / med | upper leg pos [mm] max / med "
        "| IMU rot [deg] max / med |",
        "|---|---|---|---|---|",
    ]
    for version, robot in PAIRS:
        c = compare(version, robot)
        fa, _ = pr(c["forearm"])
        ul, _ = pr(c["upper_leg"])
        _, ir = pr(c["imu"])
        lines.append(f"| {version} | {robot} | {fa} | {ul} | {ir} |")
    return "\n".join(lines)


def render_seed() -> str:
    lines = [
        "| today's model | hand pos [mm] max / med | hand rot [deg] max / med | foot pos [mm] max / med "
        "| foot rot [deg] max / med | head pos [mm] max / med | eye pos [mm] max / med |",
        "|---|---|---|---|---|---|---|",
    ]
    for version in VERSIONS:
        for align in (False, True):
            s = seed_vs_ikin(version, align)
            hp, hr = pr(s["hand"])
            fp, fr = pr(s["foot"])
            label = f"iKin {version}" + (", flipped joints negated" if align else ", same q")
            lines.append(f"| {label} | {hp} | {hr} | {fp} | {fr} | {pr(s['head'])[0]} | {pr(s['eye'])[0]} |")
    return "\n".join(lines)


def render_flips() -> str:
    seed = icubkin.icub()
    return ", ".join(f"`{j}`" for j in flipped_joints(seed, build_ikin("v1").tree))


BLOCKS = {
    "versions": render_versions,
    "details": render_details,
    "parts": render_parts,
    "seed": render_seed,
    "flips": render_flips,
}
_BLOCK = re.compile(r"(<!-- BEGIN GENERATED: (\w+) -->\n)(.*?)(<!-- END GENERATED: \2 -->)", re.S)


def rendered(text: str) -> str:
    return _BLOCK.sub(lambda m: m.group(1) + BLOCKS[m.group(2)]() + "\n" + m.group(4), text)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true")
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args(argv)
    if args.write or args.check:
        text = DOC.read_text(encoding="utf-8")
        new = rendered(text)
        if args.check:
            if new != text:
                print(f"{DOC}: generated blocks are stale; run {Path(__file__).name} --write", file=sys.stderr)
                return 1
            return 0
        DOC.write_text(new, encoding="utf-8")
        return 0
    for name, fn in BLOCKS.items():
        print(f"<!-- {name} -->\n{fn()}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
