#!/usr/bin/env python3
"""Regenerate the tables of docs/inertia.md: the DH models with masses from the official URDFs.

Every number comes from :func:`icubkin.robots.icub.masses.transfer_masses` and the ``icub-models``
URDFs; nothing is typed in by hand. The doc holds each table between ``<!-- BEGIN GENERATED: name -->``
and ``<!-- END GENERATED: name -->``.

Method: each DH model (the seed's ``icubkin.icub()``, iKin's ``ikin_tree(version)``) takes the bodies
of its matching URDF (``MATCHING``); its CoM, in the iCub root frame, is compared with the URDF's
(taken relative to its ``root_link``) at ``q = 0`` and over ``N`` seeded configurations drawn inside
the URDF's limits (clipped to +-3 rad), joints matched by name, the DH model's eyes at 0. For the
seed, the joints its 2008 tables turn the other way (axes opposite at ``q = 0``) are negated.

Usage::

    python docs/tools/inertia_table.py           # print the generated blocks
    python docs/tools/inertia_table.py --write   # rewrite them in docs/inertia.md
    python docs/tools/inertia_table.py --check   # exit 1 when the doc differs
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import numpy as np

import icubkin
from icubkin.robots.icub.ikin import ikin_tree
from icubkin.robots.icub.masses import MATCHING, transfer_masses

DOC = Path(__file__).resolve().parents[1] / "inertia.md"
N = 200
SEED = 20261215


def _axes0(tree) -> dict:
    """Each joint's axis in the base frame at q = 0."""
    T = tree.fk_all(np.zeros(tree.nq))
    idx = {n: i for i, n in enumerate(tree.segment_names)}
    out = {}
    for s in tree.segments:
        if s.joint.is_moving:
            p = tree.parent_of(s.name)
            P = np.eye(4) if p == tree.base_name else T[idx[p]]
            out[s.joint.name] = P[:3, :3] @ np.asarray(s.joint.axis)
    return out


def _to_root(u, qu) -> np.ndarray:
    if "root_link" not in u.segment_names:
        return np.eye(4)
    return np.linalg.inv(u.fk_all(qu)[u.segment_names.index("root_link")])


def compare(version: str) -> dict:
    dh = icubkin.icub() if version == "seed" else ikin_tree(version)
    u = icubkin.icub_urdf(MATCHING[version])
    t = transfer_masses(dh, u)
    tree = t.tree
    flips: list[str] = []
    if version == "seed":
        A, B = _axes0(dh), _axes0(u)
        R0 = _to_root(u, np.zeros(u.nq))[:3, :3]
        flips = [j for j in dh.joint_names if j in B and float(np.dot(A[j], R0 @ B[j])) < -0.5]
    q0 = np.zeros(u.nq)
    c0 = (_to_root(u, q0) @ np.r_[u.com(q0), 1.0])[:3]
    err0 = float(np.linalg.norm(tree.com(np.zeros(tree.nq)) - c0))
    rng = np.random.default_rng(SEED)
    lo, up = np.maximum(u.lower, -3.0), np.minimum(u.upper, 3.0)
    cols = [tree.joint_names.index(n) for n in u.joint_names]
    sign = np.array([-1.0 if n in flips else 1.0 for n in u.joint_names])
    errs = []
    for _ in range(N):
        qu = rng.uniform(lo, up)
        qd = np.zeros(tree.nq)
        qd[cols] = sign * qu
        cu = (_to_root(u, qu) @ np.r_[u.com(qu), 1.0])[:3]
        errs.append(float(np.linalg.norm(tree.com(qd) - cu)))
    return {
        "urdf": MATCHING[version],
        "mass": tree.mass,
        "urdf_mass": u.mass,
        "root_mass": t.root_mass,
        "mapped": len(t.mapped),
        "massless": t.massless,
        "unmapped": t.unmapped,
        "err0_m": err0,
        "max_mm": 1000 * max(errs),
        "med_mm": 1000 * float(np.median(errs)),
        "flips": flips,
    }


def render_transfer() -> str:
    rows = [
        "| DH model | official URDF | mass [kg] (URDF's) | on the root [kg] | joints given a body | "
        "CoM at q = 0 vs URDF [m] | CoM vs URDF over 200 q [mm] max / median | no body (no URDF joint) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for version in MATCHING:
        r = compare(version)
        label = "seed 2008 (`icubkin.icub()`)" if version == "seed" else f"iKin {version}"
        if r["flips"]:
            label += ", flipped joints negated"
        rows.append(
            f"| {label} | {r['urdf']} | {r['mass']:.4f} ({r['urdf_mass']:.4f}) | {r['root_mass']:.4f} | "
            f"{r['mapped']} | {r['err0_m']:.1e} | {r['max_mm']:.2f} / {r['med_mm']:.2f} | "
            f"{', '.join(f'`{j}`' for j in r['massless'])} |"
        )
    return "\n".join(rows)


BLOCKS = {"transfer": render_transfer}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--write", action="store_true")
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args(argv)
    blocks = {name: fn() for name, fn in BLOCKS.items()}
    if not (args.write or args.check):
        for name, text in blocks.items():
            print(f"<!-- BEGIN GENERATED: {name} -->\n{text}\n<!-- END GENERATED: {name} -->")
        return 0
    old = DOC.read_text(encoding="utf-8")
    new = old
    for name, text in blocks.items():
        pattern = re.compile(rf"(<!-- BEGIN GENERATED: {name} -->\n).*?(\n<!-- END GENERATED: {name} -->)", re.S)
        new = pattern.sub(lambda m, t=text: m.group(1) + t + m.group(2), new)
    if args.check:
        if new != old:
            print(f"{DOC}: generated blocks are stale; run {Path(__file__).name} --write", file=sys.stderr)
            return 1
        return 0
    DOC.write_text(new, encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
