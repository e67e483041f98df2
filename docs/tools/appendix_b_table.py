#!/usr/bin/env python3
"""Regenerate the generated tables of docs/appendix_b.md and docs/frames.md from the model.

Every number in those tables comes from ``icubkin.icub`` and
``icubkin.robots.icub.tables`` through the functions below; nothing is typed
in by hand. The docs hold each table between the markers
``<!-- BEGIN GENERATED: name -->`` and ``<!-- END GENERATED: name -->``.

Usage (from any directory)::

    python docs/tools/appendix_b_table.py           # print every generated block
    python docs/tools/appendix_b_table.py --write   # rewrite the blocks in docs/*.md in place
    python docs/tools/appendix_b_table.py --check   # exit 1 when a doc differs from the model

Conventions: positions in millimetres in the seed frame (x left, y backward,
z up) unless a table says otherwise; ``W`` maps Webots coordinates to seed
coordinates and back (``p_seed = W p_webots``, ``W`` is its own inverse).
"""

from __future__ import annotations

import argparse
import math
import re
import sys
from pathlib import Path

import numpy as np

import icubkin
from icubkin import spatial
from icubkin.robots.icub import FRAME_ROTATIONS, IcubFrame, tables
from icubkin.robots.icub.webots import PARENTS

DOCS = Path(__file__).resolve().parents[1]
W = FRAME_ROTATIONS[IcubFrame.WEBOTS]  # symmetric and W @ W = I: p_seed = W p_webots, p_webots = W p_seed

#: Appendix B's groups in print order, with the label of the section and the DH table that builds them.
GROUPS = (
    ("torso", "B.1 Torso", "A.1/A.2"),
    ("right_arm", "B.2 Right arm", "A.1"),
    ("left_arm", "B.3 Left arm", "A.2"),
    ("right_leg", "B.4 Right leg", "A.3"),
    ("left_leg", "B.5 Left leg", "A.4"),
)

#: The joint each Appendix B translation is measured from (the seed: "the translation with respect to the
#: previous joint"): the Webots model's servo tree, defined once in icubkin.robots.icub.webots.
PREVIOUS = PARENTS

#: Serial chains from the root used for the end-effector error of a model built from Appendix B.
TIP_CHAINS = {
    "r_hand": ("torso", "right_arm"),
    "l_hand": ("torso", "left_arm"),
    "r_foot": ("right_leg",),
    "l_foot": ("left_leg",),
}

PARALLEL_DEG = 0.5  # two axis lines closer than this in angle count as parallel
N_SAMPLES = 4000
SAMPLE_SEED = 2009


# --------------------------------------------------------------------------- data
def seed_robot():
    return icubkin.icub(frame="seed")


def appendix_b_rows(group: str):
    """Appendix B's rows of a group: (joint, matlab coord [m], webots translation [m], webots axis)."""
    return tables.APPENDIX_B[group]


def appendix_b_row(joint: str):
    for rows in tables.APPENDIX_B.values():
        for row in rows:
            if row[0] == joint:
                return row
    raise KeyError(joint)


def joint_line(robot, joint: str, q=None):
    """The axis line of ``joint`` in the robot's base frame: (point [m], unit direction).

    For a DH joint the point is the origin of the DH frame the joint turns about (frame i for row i).
    """
    q = np.zeros(robot.nq) if q is None else q
    seg = robot.segment(joint)
    parent = robot.parent_of(joint)
    T = np.eye(4) if parent == robot.base_name else robot.fk(q, parent)
    point = T[:3, :3] @ np.asarray(seg.joint.origin) + T[:3, 3]
    axis = T[:3, :3] @ np.asarray(seg.joint.axis)
    return point, axis


def distance_to_line(p, point, axis) -> float:
    d = np.asarray(p, float) - point
    return float(np.linalg.norm(d - np.dot(d, axis) * axis))


def line_angle_deg(a, b) -> float:
    """Angle between two lines (0..90 deg), i.e. between the axes up to sign."""
    c = abs(float(np.dot(a, b))) / (np.linalg.norm(a) * np.linalg.norm(b))
    return math.degrees(math.acos(min(1.0, c)))


def webots_axis_in_seed(axis_webots) -> np.ndarray:
    return W @ np.asarray(axis_webots, float)


def compare_dh_rows(robot=None) -> list[dict]:
    """One dict per torso/arm/leg joint: the DH model at q = 0 against Appendix B's row."""
    robot = seed_robot() if robot is None else robot
    out = []
    for group, section, table in GROUPS:
        for joint, coord, _, axis_w in appendix_b_rows(group):
            point, axis = joint_line(robot, joint)
            printed = np.asarray(coord, float)
            b_axis = webots_axis_in_seed(axis_w)
            angle = line_angle_deg(axis, b_axis)
            out.append(
                dict(
                    group=group,
                    section=section,
                    table=table,
                    joint=joint,
                    dh_point=point * 1000.0,
                    printed=printed * 1000.0,
                    d_origin=float(np.linalg.norm(point - printed)) * 1000.0,
                    d_line=distance_to_line(printed, point, axis) * 1000.0,
                    dh_axis=axis,
                    b_axis=b_axis,
                    axis_webots=np.asarray(axis_w, float),
                    angle=angle,
                    dot=float(np.dot(axis, b_axis)),
                    same_sign=bool(np.dot(axis, b_axis) > 0.0),
                )
            )
    return out


def webots_coord(joint: str) -> np.ndarray:
    """Appendix B's "Webots coord" of a joint as W times its "Matlab coord" [m]."""
    return W @ np.asarray(appendix_b_row(joint)[1], float)


def translation_checks() -> list[dict]:
    """Every Appendix B row: its printed Webots translation against the difference of Webots coords."""
    out = []
    for rows in tables.APPENDIX_B.values():
        for joint, _, trans, _ in rows:
            prev = PREVIOUS[joint]
            diff = webots_coord(joint) - (np.zeros(3) if prev is None else webots_coord(prev))
            printed = np.asarray(trans, float)
            out.append(
                dict(
                    joint=joint,
                    previous=prev,
                    diff=diff * 1000.0,
                    printed=printed * 1000.0,
                    error=float(np.linalg.norm(diff - printed)) * 1000.0,
                )
            )
    return out


def translation_chain_points() -> dict[str, np.ndarray]:
    """Joint positions [m, seed frame] of a model that chains the printed Webots translations (as the
    seed's Webots model is built: "it is this value which will be added to the translation field")."""
    pts: dict[str, np.ndarray] = {}
    for rows in tables.APPENDIX_B.values():
        for joint, _, trans, _ in rows:
            prev = PREVIOUS[joint]
            base = np.zeros(3) if prev is None else pts[prev]
            pts[joint] = base + W @ np.asarray(trans, float)
    return pts


# --------------------------------------------------------- a model built from Appendix B
def poe(lines, Q, T0) -> np.ndarray:
    """Product of exponentials: ``T(q) = prod_k exp(xi_k q_k) T0`` for revolute lines (point, axis)
    given at q = 0 in the base frame. Q (N, n) -> (N, 4, 4)."""
    Q = np.atleast_2d(np.asarray(Q, float))
    T = np.broadcast_to(np.eye(4), (Q.shape[0], 4, 4)).copy()
    for k, (p, a) in enumerate(lines):
        R = spatial.rot_axis(np.broadcast_to(a, (Q.shape[0], 3)), Q[:, k])[:, :3, :3]
        E = np.zeros_like(T)
        E[:, :3, :3] = R
        E[:, :3, 3] = p - np.einsum("nij,j->ni", R, p)
        E[:, 3, 3] = 1.0
        T = T @ E
    return T @ T0


def tip_joints(tip: str) -> list[str]:
    return [row[0] for g in TIP_CHAINS[tip] for row in appendix_b_rows(g)]


def dh_lines(robot, tip: str):
    return [joint_line(robot, j) for j in tip_joints(tip)]


def corrected_webots_axis(joint: str) -> np.ndarray:
    """Appendix B's Webots axis with the two left-arm axes that are not mirror images of the right's made so."""
    fixes = {"l_shoulder_yaw": (0, -1, 0), "l_wrist_prosup": (0, -1, 0)}
    return np.asarray(fixes.get(joint, appendix_b_row(joint)[3]), float)


def corrected_matlab_coord(joint: str) -> np.ndarray:
    """Appendix B's Matlab coord with the forearm/wrist y sign fixed (-0.00968 -> +0.00968)."""
    c = np.array(appendix_b_row(joint)[1], float)
    if joint[2:] in ("wrist_prosup", "wrist_pitch", "wrist_yaw"):
        c[1] = -c[1]
    return c


def b_model_lines(tip: str, variant: str, robot=None):
    """Axis lines (seed frame, q = 0) of one way to build the chain to ``tip`` from Appendix B."""
    robot = seed_robot() if robot is None else robot
    chain_pts = translation_chain_points()
    lines = []
    for j in tip_joints(tip):
        p_dh, a_dh = joint_line(robot, j)
        row = appendix_b_row(j)
        a_b = webots_axis_in_seed(row[3])
        if variant == "coords":
            lines.append((np.asarray(row[1], float), a_b))
        elif variant == "translations":
            lines.append((chain_pts[j], a_b))
        elif variant == "dh_points_b_axes":
            lines.append((p_dh, a_b))
        elif variant == "coords_dh_axes":
            lines.append((np.asarray(row[1], float), a_dh))
        elif variant == "typos_fixed":
            lines.append((corrected_matlab_coord(j), webots_axis_in_seed(corrected_webots_axis(j))))
        else:
            raise ValueError(variant)
    return lines


VARIANTS = (
    ("coords", "Matlab coords + printed axes (Appendix B as printed)"),
    ("translations", "Webots translations chained + printed axes"),
    ("typos_fixed", "Matlab coords and axes with the arm typos fixed"),
    ("dh_points_b_axes", "DH points + printed axes (axes alone)"),
    ("coords_dh_axes", "Matlab coords + DH axes (points alone)"),
)


def tip_errors(tip: str, variant: str, Q=None, robot=None) -> dict:
    """Position [mm] and orientation [deg] error of ``tip`` in a model built from Appendix B, against the
    DH model, at q = 0 and over random configurations within the limits. The B model's tip is hung on its
    last joint like the DH model's tip is on its own (Appendix B gives no hand or foot)."""
    robot = seed_robot() if robot is None else robot
    joints = tip_joints(tip)
    cols = [robot.joint_names.index(j) for j in joints]
    if Q is None:
        Q = robot.sample_q(N_SAMPLES, seed=SAMPLE_SEED)
    Q = np.vstack([np.zeros(robot.nq), Q])
    T_dh = robot.fk(Q, tip)
    T0 = T_dh[0]
    lines = b_model_lines(tip, variant, robot)
    last_dh = joint_line(robot, joints[-1])[0]
    T0_b = spatial.translation(*(lines[-1][0] - last_dh)) @ T0
    T_b = poe(lines, Q[:, cols], T0_b)
    dp = np.linalg.norm(T_b[:, :3, 3] - T_dh[:, :3, 3], axis=-1) * 1000.0
    dR = np.linalg.norm(spatial.to_axis_angle(np.swapaxes(T_dh[:, :3, :3], -1, -2) @ T_b[:, :3, :3]), axis=-1)
    return dict(
        q0=float(dp[0]),
        median=float(np.median(dp[1:])),
        p95=float(np.percentile(dp[1:], 95)),
        max=float(dp[1:].max()),
        rot_max=math.degrees(float(dR[1:].max())),
        rot_q0=math.degrees(float(dR[0])),
    )


def head_rows(robot=None) -> list[dict]:
    robot = seed_robot() if robot is None else robot
    chain = translation_chain_points()
    out = []
    for joint, coord, _, axis_w in appendix_b_rows("head"):
        point, axis = joint_line(robot, joint)
        used_w = np.asarray(tables.HEAD_AXIS_CORRECTIONS.get(joint, axis_w), float)
        out.append(
            dict(
                joint=joint,
                printed=np.asarray(coord, float) * 1000.0,
                model=point * 1000.0,
                axis_webots=np.asarray(axis_w, float),
                used_webots=used_w,
                axis=axis,
                corrected=joint in tables.HEAD_AXIS_CORRECTIONS,
                chain=chain[joint] * 1000.0,
                chain_error=float(np.linalg.norm(chain[joint] - np.asarray(coord, float))) * 1000.0,
            )
        )
    return out


# ------------------------------------------------------------------------- frames.md
END_EFFECTORS = ("r_hand", "l_hand", "r_foot", "l_foot", "head", "r_eye", "l_eye")


def segment_description(name: str) -> str:
    arm = ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_prosup", "wrist_pitch", "wrist_yaw")
    leg = ("hip_pitch", "hip_roll", "hip_yaw", "knee", "ankle_pitch", "ankle_roll")
    if name == "torso_pitch":
        return "DH frame 1 of A.1/A.2"
    if name == "torso_roll":
        return "DH frame 2 of A.1/A.2"
    if name == "torso_yaw":
        return "DH frame 2 turned by torso_yaw (= frame 2 at q = 0)"
    side, rest = name[:1], name[2:]
    table = {"r": ("A.1", "A.3"), "l": ("A.2", "A.4")}.get(side)
    if table and rest in arm:
        return f"DH frame {arm.index(rest) + 4} of {table[0]}"
    if table and rest in leg:
        return f"DH frame {leg.index(rest) + 1} of {table[1]}"
    if rest == "hand":
        return f"end-effector = frame 10 of {table[0]} (identity on {side}_wrist_yaw)"
    if rest == "foot":
        return f"end-effector = frame 6 of {table[1]} (identity on {side}_ankle_roll)"
    if name == "head":
        return "end-effector: at the eyes-tilt point, root-aligned at q = 0"
    if rest == "eye":
        return f"end-effector: at the {side} eye centre, root-aligned at q = 0"
    return "at its joint (Appendix B point), root-aligned at q = 0"


# ----------------------------------------------------------------------------- format
def num(x: float, nd: int = 2) -> str:
    s = f"{x:.{nd}f}"
    if re.fullmatch(r"-0\.?0*", s):
        s = s[1:]
    return s


def vec(v, nd: int = 2) -> str:
    return "(" + ", ".join(num(float(x), nd) for x in v) + ")"


def ivec(v) -> str:
    """A unit-ish vector with integer entries where it has them."""
    parts = []
    for x in v:
        x = float(x)
        if abs(x - round(x)) < 1e-9:
            parts.append(str(int(round(x))) if round(x) != 0 else "0")
        else:
            parts.append(num(x, 4))
    return "(" + ", ".join(parts) + ")"


def render_dh_comparison() -> str:
    lines = [
        "| joint | DH point (seed, mm) | Matlab coord (mm) | DH origin to point (mm) | point to axis line (mm) "
        "| DH axis (seed) | W · Webots rotation (seed) | angle (deg) | sign |",
        "|---|---|---|---:|---:|---|---|---:|---|",
    ]
    for r in compare_dh_rows():
        if abs(r["dot"]) < 1e-9:
            sign = "— (perpendicular)"
        else:
            sign = "same" if r["same_sign"] else "**opposite**"
        angle = num(r["angle"], 1)
        if r["angle"] > PARALLEL_DEG:
            angle = f"**{angle}**"
        d_origin = num(r["d_origin"])
        d_line = num(r["d_line"])
        if r["d_origin"] > 1.0:
            d_origin = f"**{d_origin}**"
        if r["d_line"] > 1.0:
            d_line = f"**{d_line}**"
        lines.append(
            f"| {r['joint']} | {vec(r['dh_point'])} | {vec(r['printed'])} | {d_origin} | {d_line} "
            f"| {ivec(r['dh_axis'])} | {ivec(r['b_axis'])} | {angle} | {sign} |"
        )
    return "\n".join(lines)


def render_translations() -> str:
    lines = [
        "| joint | from | W·(coord − coord of previous) (mm) | printed Webots translation (mm) | difference (mm) |",
        "|---|---|---|---|---:|",
    ]
    for r in translation_checks():
        err = num(r["error"])
        if r["error"] > 0.01:
            err = f"**{err}**"
        lines.append(f"| {r['joint']} | {r['previous'] or 'origin'} | {vec(r['diff'])} | {vec(r['printed'])} | {err} |")
    return "\n".join(lines)


def render_translation_chain() -> str:
    robot = seed_robot()
    chain = translation_chain_points()
    lines = [
        "| joint | chained Webots translations (seed, mm) | to the DH point (mm) | to the Matlab coord (mm) |",
        "|---|---|---:|---:|",
    ]
    for group, _, _ in GROUPS:
        for joint, coord, _, _ in appendix_b_rows(group):
            p = chain[joint]
            d_dh = np.linalg.norm(p - joint_line(robot, joint)[0]) * 1000.0
            d_b = np.linalg.norm(p - np.asarray(coord, float)) * 1000.0
            lines.append(f"| {joint} | {vec(p * 1000.0)} | {num(d_dh)} | {num(d_b)} |")
    return "\n".join(lines)


def render_tip_errors() -> str:
    robot = seed_robot()
    Q = robot.sample_q(N_SAMPLES, seed=SAMPLE_SEED)
    lines = [
        "| tip | model built from | at q = 0 (mm) | median (mm) | 95 % (mm) | max (mm) | max orientation (deg) |",
        "|---|---|---:|---:|---:|---:|---:|",
    ]
    for tip in TIP_CHAINS:
        for variant, label in VARIANTS:
            if tip.endswith("foot") and variant == "typos_fixed":
                continue  # the legs have no typo to fix: the same as "coords"
            e = tip_errors(tip, variant, Q, robot)
            lines.append(
                f"| {tip} | {label} | {num(e['q0'], 1)} | {num(e['median'], 1)} | {num(e['p95'], 1)} "
                f"| {num(e['max'], 1)} | {num(e['rot_max'], 1)} |"
            )
    return "\n".join(lines)


def render_head() -> str:
    lines = [
        "| joint | Matlab coord (mm) | model joint point (seed, mm) | Webots rotation printed | used (Webots) "
        "| model axis (seed) | chained translations (seed, mm) | chain to coord (mm) |",
        "|---|---|---|---|---|---|---|---:|",
    ]
    for r in head_rows():
        used = ivec(r["used_webots"]) + (" (corrected)" if r["corrected"] else "")
        err = num(r["chain_error"], 1)
        if r["chain_error"] > 1.0:
            err = f"**{err}**"
        lines.append(
            f"| {r['joint']} | {vec(r['printed'])} | {vec(r['model'])} | {ivec(r['axis_webots'])} | {used} "
            f"| {ivec(r['axis'])} | {vec(r['chain'])} | {err} |"
        )
    return "\n".join(lines)


def render_end_effectors() -> str:
    robot = icubkin.icub(frame="root")
    q = np.zeros(robot.nq)
    lines = [
        "| end-effector | parent | origin (root, mm) | x axis | y axis | z axis |",
        "|---|---|---|---|---|---|",
    ]
    for name in END_EFFECTORS:
        T = robot.fk(q, name)
        lines.append(
            f"| {name} | {robot.parent_of(name)} | {vec(T[:3, 3] * 1000.0)} | {ivec(T[:3, 0])} "
            f"| {ivec(T[:3, 1])} | {ivec(T[:3, 2])} |"
        )
    return "\n".join(lines)


def render_segment_frames() -> str:
    robot = icubkin.icub(frame="root")
    q = np.zeros(robot.nq)
    lines = [
        "| segment | parent | what it is | origin (root, mm) | x axis | y axis | z axis |",
        "|---|---|---|---|---|---|---|",
    ]
    for name in robot.segment_names:
        T = robot.fk(q, name)
        lines.append(
            f"| {name} | {robot.parent_of(name)} | {segment_description(name)} | {vec(T[:3, 3] * 1000.0)} "
            f"| {ivec(T[:3, 0])} | {ivec(T[:3, 1])} | {ivec(T[:3, 2])} |"
        )
    return "\n".join(lines)


BLOCKS = {
    "appendix_b.md": {
        "dh-vs-appendix-b": render_dh_comparison,
        "translations": render_translations,
        "translation-chain": render_translation_chain,
        "tip-errors": render_tip_errors,
        "head": render_head,
    },
    "frames.md": {
        "end-effectors": render_end_effectors,
        "segment-frames": render_segment_frames,
    },
}


def render_all() -> dict[str, dict[str, str]]:
    return {doc: {name: fn() for name, fn in blocks.items()} for doc, blocks in BLOCKS.items()}


def _pattern(name: str) -> re.Pattern:
    n = re.escape(name)
    return re.compile(rf"(<!-- BEGIN GENERATED: {n} -->\n)(.*?)(<!-- END GENERATED: {n} -->)", re.S)


def extract_block(text: str, name: str) -> str | None:
    m = _pattern(name).search(text)
    return None if m is None else m.group(2).rstrip("\n")


def replace_block(text: str, name: str, body: str) -> str:
    pat = _pattern(name)
    if not pat.search(text):
        raise KeyError(f"no block {name!r}")
    return pat.sub(lambda m: m.group(1) + body + "\n" + m.group(3), text, count=1)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="rewrite the generated blocks of docs/*.md in place")
    ap.add_argument("--check", action="store_true", help="exit 1 when a doc's generated block is stale")
    args = ap.parse_args(argv)
    rendered = render_all()
    status = 0
    for doc, blocks in rendered.items():
        path = DOCS / doc
        if args.write or args.check:
            text = path.read_text()
            new = text
            for name, body in blocks.items():
                if args.check and extract_block(text, name) != body:
                    print(f"{doc}: block {name!r} is stale", file=sys.stderr)
                    status = 1
                new = replace_block(new, name, body)
            if args.write and new != text:
                path.write_text(new)
                print(f"wrote {path}")
        else:
            for name, body in blocks.items():
                print(f"<!-- {doc}: {name} -->\n{body}\n")
    return status


if __name__ == "__main__":
    sys.exit(main())
