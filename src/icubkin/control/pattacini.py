"""Pattacini's protocol (IROS 2010): point-to-point and the lemniscate, run by a Cartesian controller.

Source: github.com/pattacini/iros2010 (``conf/``, GPL-2.0 code; only its numbers are used here):

- ``conf/P2P.txt`` with ``conf/txP2P.ini`` (``execTime 180``, origin 0, gain 1): 21 rows
  ``t/180, x, y, z, axis (3), angle`` alternating A = (-0.232, 0.258, 0.021) m and
  B = (-0.264, 0.032, 0.034) m every 0.05 x 180 = 9 s, starting and ending at A (20 moves);
- ``conf/lemniscate.txt`` with ``conf/txLemniscate.ini`` (``execTime 300``, origin (-0.25, 0.15,
  0.09) m, ``gain 0.13``): 1000 rows, ten loops of the 100 points of ``conf/genLemniscate.m``
  (Bernoulli's lemniscate ``(sqrt(cos 2t) cos t, sqrt(cos 2t) sin t)`` sampled at equal arc
  length), one every 300 / 999 s, in the y-z plane (``txTarget``: ``x = ox + gain * col1`` ...);
  orientation axis (0, -0.7071, 0.7071), angle pi for every point.

Frame: the iCub root frame (x backward, y right, z up), the frame of iKin's arm chains, of
``kdlCtrl``'s chain in the same repository (its H0 ``(0 -1 0; 0 0 -1; 1 0 0)`` and iKin's v1 arm DH
rows) and of ``icubkin.icub(version="v2")``; the right arm, torso blocked (the repository's
controllers drive seven joints). tests/test_control_protocol.py checks kdlCtrl's chain against
icubkin's v1 arm.

Two things the files do not say and this module chooses: the robot starts at rest at the first
target (its IK solution), so the first move starts at t = 0; and the controllers run at iKin's
10 ms period. ``mode="position"`` is the default: with the torso blocked the files' full poses are
out of the arm's reach at B (1.7 cm, 0.08 rad) and at 39 of the lemniscate's 100 points.

The plant: ``None`` (kinematic: the controller's q is the robot's) or an object driven like
:class:`icubkin.sim.Simulation` (``tree``, ``timestep``, ``reset``, ``command``, ``step``, ``q``,
``body_pose``): the controller's q goes to the position servos every period (iKin's
position-direct mode, ServerCartesianController's default ``CARTCTRL_DEFAULT_POSCTRL "on"``) and
the hand is read from the simulation.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .. import options, spatial
from ..errors import ModelError
from .cartesian import (
    GAMMA,
    PERIOD,
    STRAIGHT_GAMMA,
    TRAJ_TIME,
    ControlMode,
    MinJerkCartesian,
    TaskRows,
    constraint_rows,
    violation,
)
from .resolved_rate import ControllerParams, reach

__all__ = [
    "CONTROLLERS",
    "LEMNISCATE",
    "P2P",
    "ProtocolRun",
    "ResolvedRateStepper",
    "Targets",
    "axis_angle_matrix",
    "lemniscate_points",
    "lemniscate_targets",
    "p2p_targets",
    "run_protocol",
]

#: "minjerk": iKin's controller as it ships (gamma 0.05, six rows); "minjerk-straight": the same law
#: at :data:`~icubkin.control.cartesian.STRAIGHT_GAMMA` over the controlled rows (a straight hand
#: path); "resolved-rate": the seed's.
CONTROLLERS = ("minjerk", "minjerk-straight", "resolved-rate")

#: conf/P2P.txt and conf/txP2P.ini: the two poses (position [m], axis, angle [rad]) and the timing.
P2P: dict[str, Any] = {
    "A": ((-0.232, 0.258, 0.021), (-0.1477, -0.7912, 0.5933), 3.0637),
    "B": ((-0.264, 0.032, 0.034), (-0.112, 0.9935, 0.01514), 3.1355),
    "exec_time_s": 180.0,
    "moves": 20,
}
#: conf/txLemniscate.ini, conf/lemniscate.txt, conf/genLemniscate.m.
LEMNISCATE: dict[str, Any] = {
    "centre": (-0.25, 0.15, 0.09),
    "scale": 0.13,
    "points": 100,
    "loops": 10,
    "exec_time_s": 300.0,
    "rows": 1000,
    "axis": (0.0, -0.707106781186548, 0.707106781186548),
    "angle": 3.14159265358979,
}


def axis_angle_matrix(axis, angle: float) -> np.ndarray:
    """Rotation (3, 3) of ``angle`` [rad] about ``axis`` (normalised), as YARP's ``axis2dcm``."""
    a = np.asarray(axis, dtype=np.float64)
    a = a / np.linalg.norm(a)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * (K @ K)


def _arc(u: float | np.ndarray) -> np.ndarray:
    """Arc length of the unit lemniscate from its centre, ``theta = u - pi/4``, u in [0, pi/4].

    ``s(u) = int_0^u dv / sqrt(sin 2v)``; with ``v = phi^2`` the integrand ``2 phi / sqrt(sin 2 phi^2)``
    is smooth (sqrt 2 at 0), so 48-point Gauss-Legendre is exact to about 1e-15.
    """
    x, w = np.polynomial.legendre.leggauss(48)
    r = np.sqrt(np.atleast_1d(u))[:, None]
    phi = 0.5 * r * (x + 1.0)
    g = np.where(phi > 0, 2.0 * phi / np.sqrt(np.sin(2.0 * phi * phi) + 1e-300), np.sqrt(2.0))
    return 0.5 * r[:, 0] * (g @ w)


def lemniscate_points(n: int = 100) -> np.ndarray:
    """genLemniscate.m's ``n`` points (n, 2) of the unit lemniscate, in its order (n divisible by 4).

    First quarter: ``theta`` from -pi/4 at arc lengths 0, ds, ..., (n/4 - 1) ds, ``ds = 4 L / n``;
    then mirrored as the file does (``y -> -y`` reversed, then the half through the origin reversed).
    """
    n = options.count(n, "n")
    if n % 4:
        raise ModelError(f"the lemniscate's point count must be a multiple of 4, got {n}")
    L = float(_arc(np.pi / 4)[0])
    s = np.arange(n // 4) * (4.0 * L / n)
    u = np.zeros(n // 4)
    for i in range(1, n // 4):  # bisection on the monotone s(u): 60 halvings of [0, pi/4]
        lo, hi = 0.0, np.pi / 4
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if _arc(mid)[0] < s[i] else (lo, mid)
        u[i] = 0.5 * (lo + hi)
    theta = u - np.pi / 4
    r = np.sqrt(np.maximum(np.cos(2 * theta), 0.0))
    x1, y1 = r * np.cos(theta), r * np.sin(theta)
    x1, y1 = np.r_[x1, x1[::-1]], np.r_[y1, -y1[::-1]]
    x, y = np.r_[x1, -x1], np.r_[y1, (-y1)[::-1]]
    return np.stack([x, y], axis=1)


@dataclass
class Targets:
    """A protocol's targets: ``times`` (K,) [s] at which ``poses`` (K, 4, 4) are sent, root frame [m].

    ``curve`` (M, 3): the path the hand should follow (p2p: A and B; lemniscate: its 100 points, a
    closed polyline). ``duration``: the run's length [s]. ``start``: the pose the robot starts at.
    """

    kind: str
    times: np.ndarray
    poses: np.ndarray
    curve: np.ndarray
    duration: float
    start: np.ndarray
    closed: bool = False


def _pose(p, axis, angle) -> np.ndarray:
    return spatial.frame(axis_angle_matrix(axis, angle), p)


def p2p_targets(moves: int = P2P["moves"]) -> Targets:
    """A -> B -> A ... ``moves`` moves, one every 9 s (conf/P2P.txt); the robot starts at A."""
    moves = options.count(moves, "moves")
    a, b = _pose(*P2P["A"]), _pose(*P2P["B"])
    dt = 0.05 * P2P["exec_time_s"]
    poses = np.array([b if k % 2 == 0 else a for k in range(moves)])
    return Targets("p2p", np.arange(moves) * dt, poses, np.array([a[:3, 3], b[:3, 3]]), moves * dt, a)


def lemniscate_targets(loops: float = LEMNISCATE["loops"], settle: float = 3.0 * TRAJ_TIME) -> Targets:
    """The lemniscate's points every 300/999 s (conf/lemniscate.txt), ``loops`` loops, then ``settle`` s.

    The robot starts at the first point (the centre); a fractional ``loops`` stops part way (tests).
    """
    n = LEMNISCATE["points"]
    rows = int(round(options.positive(loops, "loops") * n))
    unit = lemniscate_points(n)
    c, g = np.asarray(LEMNISCATE["centre"]), LEMNISCATE["scale"]
    pts = np.stack([np.full(n, c[0]), c[1] + g * unit[:, 0], c[2] + g * unit[:, 1]], axis=1)
    R = axis_angle_matrix(LEMNISCATE["axis"], LEMNISCATE["angle"])
    seq = pts[np.arange(1, rows + 1) % n]
    dt = LEMNISCATE["exec_time_s"] / (LEMNISCATE["rows"] - 1)
    times = np.arange(len(seq)) * dt
    poses = spatial.frame(np.broadcast_to(R, (len(seq), 3, 3)), seq)
    return Targets(
        "lemniscate",
        times,
        poses,
        pts,
        float(times[-1] + options.non_negative(settle, "settle")),
        spatial.frame(R, pts[0]),
        closed=True,
    )


class ResolvedRateStepper:
    """The seed's resolved-rate controller (:func:`~icubkin.control.resolved_rate.reach`), one period a step.

    Each :meth:`step` is one iteration of ``reach``: ``qdot = DLS(J, gain * diff(x, goal) / dt)``,
    ``q <- clip(q + time_step * qdot)``, with the seed's ``lam = 0.1``, ``gain = 1``, ``dt = 1 s``
    and ``time_step`` = the period (the seed's law in time, at iKin's 10 ms; the seed iterated at
    0.1 s). It holds once every component of the error is below ``tolerance`` (0.1 mm here, so it
    keeps converging; the seed's 0.1 would stop 10 cm away).
    """

    def __init__(
        self,
        chain,
        q0,
        *,
        mode=ControlMode.FULL,
        period: float = PERIOD,
        frozen: Collection[str] = (),
        tolerance: float = 1e-4,
        params: ControllerParams | None = None,
    ):
        self.chain = chain
        self.mode = options.choice(ControlMode, mode, "control mode")
        self.period = options.positive(period, "period")
        jw = tuple(0.0 if n in set(frozen) else 1.0 for n in chain.joint_names)
        tw = (1.0, 1.0, 1.0, 0.0, 0.0, 0.0) if self.mode is ControlMode.POSITION else None
        base = ControllerParams() if params is None else params
        self.params = replace(
            base, time_step=self.period, tolerance=tolerance, joint_weights=jw, task_weights=tw, max_steps=1
        )
        self.q = np.asarray(q0, dtype=np.float64).copy()
        self.goal = chain.fk(self.q)
        self.qdot = np.zeros_like(self.q)

    def set_goal(self, goal) -> None:
        self.goal = np.asarray(goal, dtype=np.float64)

    def step(self, dt: float | None = None) -> np.ndarray:
        log = reach(self.chain, self.goal, self.q, self.params)
        q = log.q[-1]
        self.qdot = (q - self.q) / self.period
        self.q = q
        return q


@dataclass
class ProtocolRun:
    """One protocol run, one row per period (row 0 = the start, at rest).

    Attributes:
        t: (S+1,) [s]. q_cmd: (S+1, n) the controller's joints [rad]. q: (S+1, n) the robot's (=
        q_cmd kinematically, the simulation's joints in MuJoCo). hand: (S+1, 4, 4) the hand's pose,
        root frame [m] (measured in MuJoCo). target: (S+1,) index of the target in force (-1: the start).
        violation: (S+1,) the excess of iKin's arm constraints at q_cmd (0: all rows hold; the same rows
        for both controllers). projected: (S+1,) the minimum-jerk controller's excess before its
        projection (0 for the resolved-rate controller, which has none).
    """

    controller: str
    plant: str
    mode: str
    targets: Targets
    t: np.ndarray
    q_cmd: np.ndarray
    q: np.ndarray
    hand: np.ndarray
    target: np.ndarray
    joint_names: tuple[str, ...]
    period: float
    T: float
    gamma: float
    frozen: tuple[str, ...]
    violation: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    projected: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    rows: tuple | None = field(repr=False, default=None)
    wall_s: float = 0.0
    task_rows: str = ""


def _start_q(chain, targets: Targets, mode: ControlMode, frozen, constraints) -> np.ndarray:
    opts: dict = {"frozen": tuple(frozen)}
    if constraints is not None:
        opts["constraints"] = constraints
    if mode is ControlMode.POSITION:
        opts["task_weights"] = "position"
    return chain.ik(targets.start, chain.clip(chain.neutral()), **opts).q


def run_protocol(
    chain,
    targets: Targets,
    controller: str = "minjerk",
    *,
    mode: str = ControlMode.POSITION,
    frozen: Collection[str] = (),
    period: float = PERIOD,
    T: float = TRAJ_TIME,
    gamma: float | None = None,
    constraints="ikin",
    plant=None,
) -> ProtocolRun:
    """Run ``targets`` with ``controller`` (one of :data:`CONTROLLERS`) on ``chain``, kinematically
    or on ``plant`` (see the module docstring). ``gamma``: the minimum-jerk controllers' (default
    theirs: 0.05, or 1e3 for "minjerk-straight"). Returns the :class:`ProtocolRun`."""
    import time

    if controller not in CONTROLLERS:
        from ..errors import UnknownNameError

        raise UnknownNameError(controller, CONTROLLERS, "controller")
    m = options.choice(ControlMode, mode, "control mode")
    period = options.positive(period, "period")
    q0 = _start_q(chain, targets, m, frozen, constraints)
    names = tuple(chain.joint_names)
    ctrl: MinJerkCartesian | ResolvedRateStepper
    minjerk = controller.startswith("minjerk")
    if minjerk:
        straight = controller == "minjerk-straight"
        g = (STRAIGHT_GAMMA if straight else GAMMA) if gamma is None else gamma
        rows = TaskRows.CONTROLLED if straight else TaskRows.ALL
        ctrl = MinJerkCartesian(
            chain, q0, mode=m, T=T, period=period, frozen=frozen, constraints=constraints, gamma=g, task_rows=rows
        )
    else:
        ctrl = ResolvedRateStepper(chain, q0, mode=m, period=period, frozen=frozen)
    sub = 1
    if plant is not None:
        sub = int(round(period / plant.timestep))
        if sub < 1 or abs(sub * plant.timestep - period) > 1e-9:
            raise ModelError(
                f"the period {period} s must be a multiple of the simulation's timestep {plant.timestep} s"
            )
        tree = plant.tree
        plant.reset(tree.embed(q0, names, q=tree.clip(tree.neutral())))
    tip = chain.tip_name
    steps = int(round(targets.duration / period))
    t = np.arange(steps + 1) * period
    q_cmd = np.zeros((steps + 1, len(names)))
    q_meas = np.zeros_like(q_cmd)
    hand = np.zeros((steps + 1, 4, 4))
    idx = np.full(steps + 1, -1)
    # the constraints checked along the run: the controller's, else iKin's (the resolved-rate has none)
    rows = constraint_rows(chain, "ikin" if constraints is None else constraints, frozen)
    viol = np.zeros(steps + 1)
    q_cmd[0] = q_meas[0] = q0
    hand[0] = chain.fk(q0) if plant is None else plant.body_pose(tip)
    k_target = -1
    w0 = time.perf_counter()
    for k in range(1, steps + 1):
        while k_target + 1 < len(targets.times) and targets.times[k_target + 1] <= t[k - 1] + 1e-9:
            k_target += 1
            pose = targets.poses[k_target]
            ctrl.set_goal(pose[:3, 3] if m is ControlMode.POSITION and minjerk else pose)
        q = ctrl.step(period)
        q_cmd[k] = q
        idx[k] = k_target
        viol[k] = getattr(ctrl, "violation", 0.0)
        if plant is None:
            q_meas[k] = q
            hand[k] = chain.fk(q)
        else:
            plant.command(dict(zip(names, q)))
            plant.step(sub)
            q_meas[k] = plant.tree.take(plant.q, names)
            hand[k] = plant.body_pose(tip)
    return ProtocolRun(
        controller=controller,
        plant="kinematic" if plant is None else "mujoco",
        mode=m.value,
        targets=targets,
        t=t,
        q_cmd=q_cmd,
        q=q_meas,
        hand=hand,
        target=idx,
        joint_names=names,
        period=period,
        T=getattr(ctrl, "T", float("nan")),
        gamma=getattr(ctrl, "gamma", float("nan")),
        task_rows=ctrl.task_rows.value if isinstance(ctrl, MinJerkCartesian) else "",
        frozen=tuple(frozen),
        violation=violation(q_cmd, *rows),
        projected=viol,
        rows=rows,
        wall_s=time.perf_counter() - w0,
    )
