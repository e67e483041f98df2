"""The iCub standing, shifting its weight, standing on one foot, reaching and squatting in MuJoCo.

The controller is position control, as on the real robot: a kinematic *reference* iCub (icubkin's
floating tree, the state ``q_ref`` (38,)) is moved at 100 Hz by the whole-body IK
(:class:`icubkin.wholebody.WholeBody`), and its 32 joint values are the targets of the simulated
servos (:class:`~icubkin.sim.official_sim.OfficialSim`). Nothing acts on the base: the simulated
robot stands on its soles alone, and the reference never reads the simulation back (open loop), so
what the run measures is how well a kinematically balanced plan survives the real dynamics.

Each 10 ms tick solves one QP with

- hard equalities: the left sole fixed at its start pose, the right sole on its scripted path;
- hard inequalities: joint position and velocity limits, iKin's arm constraints (both arms),
  self-collision capsules (5 mm), and the CoM's ground projection :attr:`BalanceSettings.com_margin`
  inside the *planned* support polygon (both soles, or the left one alone from lift-off to touch-down);
- soft tasks: the CoM on its scripted path, the hands on theirs when a phase moves them, and a
  posture task that keeps the other joints near the standing pose.

The script (:func:`script`): stand; shift the CoM over the left sole; lift the right foot
:attr:`~BalanceSettings.lift` and hold it; put it down; shift back; reach forward with both hands
towards a point :attr:`~BalanceSettings.reach` ahead, as far as the CoM constraint lets them; bring
them back; squat :attr:`~BalanceSettings.squat`; stand up. Every scripted value moves along a
minimum-jerk profile between its phase's start and end. World frame: z up, the floor z = 0, the
robot faces -x (the iCub's root frame has x backwards).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .. import wholebody as wb
from ..robots.icub.official import icub_urdf_model
from ..robots.icub.poses import standing_q
from .official_sim import SOLE_GEOMS, OfficialSim

__all__ = [
    "BalanceSettings",
    "BalanceRun",
    "Phase",
    "run_balance",
    "script",
    "minimum_jerk",
    "sole_sample",
    "short_settings",
]

FORWARD = np.array([-1.0, 0.0, 0.0])  # the robot's facing direction in the world frame
CONTACT_N = 10.0  # [N] a sole carrying less is not in contact (3 % of the robot's weight)
SOLE_CLEARANCE = 0.0105  # [m] the URDF's collision box bottom lies 10.5 mm below the *_sole frame


def minimum_jerk(s) -> np.ndarray:
    """The minimum-jerk profile ``10 s^3 - 15 s^4 + 6 s^5`` of the phase ``s`` in [0, 1] (clipped)."""
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10.0 - 15.0 * s + 6.0 * s**2)


@dataclass(frozen=True)
class BalanceSettings:
    """The run's script and controller settings (SI units).

    ``hold``: the time on one foot with the right foot up [s]; ``lift``: the right foot's height [m];
    ``reach``: how far ahead of the standing shoulders the reach target is [m] (out of the arms'
    reach: they stop where balance forbids);
    ``squat``: how far the base (the pelvis) goes down [m]; ``com_margin``: the CoM's planned distance inside the
    support polygon [m] (the measured ZMP must keep 10 mm); ``time_scale`` stretches every phase but
    the hold; ``rate``: the IK's rate [Hz].
    """

    hold: float = 2.5
    lift: float = 0.03
    reach: float = 0.6
    squat: float = 0.10
    com_margin: float = 0.03
    time_scale: float = 1.0
    rate: float = 100.0
    settle: float = 1.0
    model: str = "iCubGazeboV2_5"
    com_cost: float = 10.0
    hand_cost: float = 1.0
    posture_cost: float = 0.01
    reach_com_cost: float = 0.01
    base_cost: float = 1000.0
    chest_cost: float = 0.01
    squat_posture_cost: float = 1.0
    com_gain: float = 0.02
    task_gain: float = 0.3
    limit_gain: float = 0.2
    feedforward: bool = True
    ff_filter: float = 0.1
    force_gain: float = 3e-4
    force_leak: float = 1.0
    force_clip: float = 0.005


@dataclass(frozen=True)
class Phase:
    """One scripted phase: ``duration`` [s]; the support (``"both"`` or ``"left"``) it plans with;
    end values of the CoM (``com``: an offset (3,) from the standing CoM, ``"left"`` = over the
    left sole's centre, ``"here"`` = where the reference's CoM is when the phase starts), of the
    right sole's height ``lift`` [m], and of the hands (``hands``: ``"reach"`` =
    :attr:`BalanceSettings.reach` ahead of the standing shoulders at shoulder height, out of the
    arms' reach unless the robot leans; ``"stop"`` = where the reference's hands are when the phase
    starts; ``"home"`` = their standing positions; ``None`` = no hand task).

    A phase starts from the previous phase's *scripted* end values, so that no task error jumps at a
    phase change (a jump would jerk the reference); a ``"stop"`` phase thus blends the hand targets
    from the unreachable reach point back onto the hands, and their pull fades out smoothly.
    ``com_weight``: the CoM task's horizontal weight at the phase's end (blended from the previous
    phase's; ``None`` = :attr:`BalanceSettings.com_cost`): the reach lowers it so that the hands may
    pull the CoM forward until the hard support constraint, not the CoM task, stops them; the hold
    keeps the CoM target where the CoM is (``com="here"``) and the return raises the weight again.
    ``base_drop``: the squat's depth [m]. The phase's end posture is solved first: the base
    (``root_link``, the pelvis) this far below its standing height, the chest as upright as it can
    be, the CoM over the feet, the feet fixed, nearest the standing pose. The ankle limits (+-35 deg
    in the URDF) make a 10 cm squat with an upright trunk impossible: the chest leans about 20 deg.
    ``posture_weight``: the posture task's weight at the phase's end (blended from the previous
    phase's; ``None`` = :attr:`BalanceSettings.posture_cost`). The squat and the stand-up raise it
    so that the joints follow the minimum-jerk path between the two solved postures; the CoM height
    is then no task (``com_height=False``). Tracking the pelvis height instead drove the ankles into
    their limits and out again, and each change of the QP's active set jerked the hips (15 rad/s^2
    for a tick, the ZMP at the heels' edge for 2 ms)."""

    name: str
    duration: float
    support: str = "both"
    com: object = (0.0, 0.0, 0.0)
    lift: float = 0.0
    hands: str | None = None
    base_drop: float | None = None
    posture_weight: float | None = None
    com_height: bool = True
    com_weight: float | None = None


def script(s: BalanceSettings) -> list[Phase]:
    """The sequence of phases of the run (see the module docstring)."""
    k = s.time_scale
    return [
        Phase("stand", 1.0 * k),
        Phase("shift left", 2.0 * k, com="left"),
        Phase("weight on the left foot", 0.5 * k, com="left"),
        Phase("lift right foot", 1.0 * k, "left", com="left", lift=s.lift),
        Phase("hold on one foot", s.hold, "left", com="left", lift=s.lift),
        Phase("put it down", 1.0 * k, "left", com="left"),
        Phase("shift back", 2.0 * k),
        Phase("reach forward", 3.0 * k, hands="reach", com_weight=s.reach_com_cost),
        Phase("hold the reach", 1.0 * k, com="here", hands="stop", com_weight=s.reach_com_cost),
        Phase("hands back", 3.0 * k, hands="home"),
        Phase("squat", 2.5 * k, base_drop=s.squat, posture_weight=s.squat_posture_cost, com_height=False),
        Phase("stand up", 2.5 * k, posture_weight=s.squat_posture_cost, com_height=False),
        Phase("settle", s.settle),
    ]


@dataclass
class BalanceRun:
    """What a run logged, one row per physics step (``t`` (S,)) or per IK tick (``tick_*``).

    Physics rows: ``q`` (S, 38) measured, ``com`` (S, 3) measured, ``zmp`` (S, 2) from the sole
    contact forces (NaN without support), ``forces`` (S, 2, 3) the total force of the floor on the
    left and right sole [N], ``sole_pos`` (S, 2, 3) the sole boxes' centres, ``polygon_margin`` (S,)
    the ZMP's signed distance to the measured support polygon [m], ``joint_speed`` (S, 32) [rad/s],
    ``torque`` (S, 32) [N m], ``other_contacts`` the bodies other than the soles that touched the
    floor, ``phase`` (S,) the phase index. Tick rows: ``tick_t``, ``q_ref`` (T, 38), ``com_ref``
    (T, 3) the scripted CoM, ``com_plan`` (T, 3) the reference robot's CoM, ``violation`` (T,) the
    largest hard-constraint violation at the reference [rad or m], ``qp_ok`` (T,) bool. ``hand_reach``
    [m]: how far ahead of the standing shoulders the hands got; ``squat``: the simulated robot at the
    squat's bottom (``base_drop_m``, ``com_drop_m``, ``chest_tilt_deg``).
    """

    settings: BalanceSettings
    phases: list[Phase]
    actuated: tuple[str, ...]
    torque_limits: np.ndarray
    t: np.ndarray
    q: np.ndarray
    com: np.ndarray
    zmp: np.ndarray
    forces: np.ndarray
    sole_pos: np.ndarray
    polygon_margin: np.ndarray
    joint_speed: np.ndarray
    torque: np.ndarray
    phase: np.ndarray
    tick_t: np.ndarray
    q_ref: np.ndarray
    com_ref: np.ndarray
    com_plan: np.ndarray
    violation: np.ndarray
    qp_ok: np.ndarray
    hand_reach: float
    base_height0: float
    squat: dict = field(default_factory=dict)
    other_contacts: list[str] = field(default_factory=list)
    qpos: np.ndarray | None = None


class _Controller:
    """The reference robot and the IK of one run (see the module docstring)."""

    def __init__(self, sim: OfficialSim, settings: BalanceSettings):
        tree = sim.tree
        geometry = icub_urdf_model(settings.model, floating_base=True).geometry or {}
        soles = wb.soles_from_geometry(geometry)
        capsules = wb.fit_capsules(geometry)
        avoid = wb.CollisionAvoidance(capsules)
        self.settings = settings
        self.solvers = {
            support: wb.WholeBody(
                tree,
                [avoid, wb.ComInSupport(feet, settings.com_margin, gain=settings.com_gain)],
                limit_gain=settings.limit_gain,
            )
            for support, feet in (("both", [soles["l_foot"], soles["r_foot"]]), ("left", [soles["l_foot"]]))
        }
        q = standing_q(tree)
        q[2] += SOLE_CLEARANCE
        self.q0 = q
        self.q = q.copy()
        self.T_l = tree.fk(q, "l_sole")
        self.T_r = tree.fk(q, "r_sole")
        self.T_base = tree.fk(q, "root_link")
        self.T_chest = tree.fk(q, "chest")
        self.com0 = tree.com(q)
        box_centre = soles["l_foot"].world_points(tree.fk(q, "l_foot")).mean(axis=0)
        self.com_left = np.array([box_centre[0], box_centre[1], self.com0[2]])
        self.hands0 = {h: tree.fk(q, h)[:3, 3] for h in ("l_hand", "r_hand")}
        self.shoulders0 = {f"{s}_hand": tree.fk(q, f"{s}_shoulder_1")[:3, 3] for s in "lr"}
        self.tree = tree
        self.dz = 0.0  # [m] the right foot target's force-feedback offset

    def com_target(self, spec) -> np.ndarray:
        if isinstance(spec, str):
            return self.com_left.copy() if spec == "left" else self.tree.com(self.q)
        return self.com0 + np.asarray(spec, dtype=float)

    def tick(self, start: dict, end: dict, s: float, support: str, dt: float):
        """One IK step along the phase (``s`` in [0, 1]); returns ``(com_ref, violation, ok)``."""
        a = minimum_jerk(s)
        com_ref = start["com"] + a * (end["com"] - start["com"])
        lift = start["lift"] + a * (end["lift"] - start["lift"])
        T_r = self.T_r.copy()
        T_r[2, 3] += lift + self.dz
        posture = start["posture"] + a * (end["posture"] - start["posture"])
        w = start["com_w"] + a * (end["com_w"] - start["com_w"])
        wz = self.settings.com_cost if end["com_height"] else 0.0
        com_task = wb.ComTask(com_ref, cost=[w, w, wz], gain=self.settings.task_gain)
        wp = start["posture_w"] + a * (end["posture_w"] - start["posture_w"])
        tasks: list = [com_task, wb.PostureTask(posture, wp)]
        if end["hands"] is not None:
            w = np.r_[np.full(3, self.settings.hand_cost), np.zeros(3)]
            for h in ("l_hand", "r_hand"):
                T = np.eye(4)
                T[:3, 3] = start["hands"][h] + a * (end["hands"][h] - start["hands"][h])
                tasks.append(wb.FrameTask(h, T, weights=w, gain=self.settings.task_gain))
        hard = [wb.FrameTask("l_sole", self.T_l), wb.FrameTask("r_sole", T_r)]
        solver = self.solvers[support]
        info = solver.step_info(self.q, tasks, dt, hard=hard)
        self.q = solver.integrate(self.q, info.v, dt)
        return com_ref, solver.violation(self.q), info.ok

    def _squat_tasks(self, drop: float) -> list:
        """The base ``drop`` [m] below its standing height, the chest upright (soft)."""
        s = self.settings
        T = self.T_base.copy()
        T[2, 3] -= drop
        base = wb.FrameTask("root_link", T, weights=[0, 0, s.base_cost, 0, 0, 0], gain=s.task_gain)
        c = s.chest_cost
        return [base, wb.FrameTask("chest", self.T_chest, weights=[0, 0, 0, c, c, c], gain=s.task_gain)]

    def force_feedback(self, forces: np.ndarray, support: str, dt: float) -> None:
        """Foot force difference control (Kajita et al., IROS 2010): raise the right foot's target
        when it carries more than the planned CoM's share of the weight, lower it when less.

        ``forces`` (2, 3): the measured floor forces on the left and right soles [N]. Position-
        controlled legs standing on two feet lock in whatever vertical force split their small
        length errors make; without this, the right foot still carries ~10 % of the weight with the
        planned CoM over the left foot, and lifting it throws that load onto the left foot at once.
        In single support the correction decays (time constant :attr:`BalanceSettings.force_leak`).
        """
        s = self.settings
        if support == "both" and s.force_gain > 0.0:
            c = self.tree.com(self.q)[:2]
            a, b = self.tree.fk(self.q, "l_sole")[:2, 3], self.tree.fk(self.q, "r_sole")[:2, 3]
            share = float(np.clip((c - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0))
            error = forces[1, 2] - share * (forces[0, 2] + forces[1, 2])
            self.dz += dt * (s.force_gain * error - self.dz / s.force_leak)
        else:
            self.dz -= dt * self.dz / s.force_leak
        self.dz = float(np.clip(self.dz, -s.force_clip, s.force_clip))

    def values(self) -> dict:
        """The scripted quantities as the reference robot has them now (a phase's start values)."""
        return {
            "com": self.tree.com(self.q),
            "lift": self.tree.fk(self.q, "r_sole")[2, 3] - self.T_r[2, 3],
            "hands": {h: self.tree.fk(self.q, h)[:3, 3] for h in ("l_hand", "r_hand")},
            "posture": self.q0,
            "com_w": self.settings.com_cost,
            "posture_w": self.settings.posture_cost,
            "com_height": True,
        }

    def end_values(self, phase: Phase, start: dict) -> dict:
        """The phase's scripted end values; ``start`` (the previous end) gains hand starts if it had none."""
        hands = None
        if phase.hands == "stop":
            hands = self.values()["hands"]
        elif phase.hands == "home":
            hands = dict(self.hands0)
        elif phase.hands == "reach":
            hands = {h: p + self.settings.reach * FORWARD for h, p in self.shoulders0.items()}
        if hands is not None and start["hands"] is None:
            start["hands"] = self.values()["hands"]
        com = self.com_target(phase.com)
        com_w = self.settings.com_cost if phase.com_weight is None else phase.com_weight
        posture = self.q0
        if phase.base_drop is not None:
            tasks = [wb.ComTask(com, cost=[com_w, com_w, 0.0]), wb.PostureTask(self.q0, self.settings.posture_cost)]
            feet = [wb.FrameTask("l_sole", self.T_l), wb.FrameTask("r_sole", self.T_r)]
            tasks += self._squat_tasks(phase.base_drop)
            posture = self.solvers["both"].solve(self.q, tasks, hard=feet, max_iter=3000).q
        posture_w = self.settings.posture_cost if phase.posture_weight is None else phase.posture_weight
        return {
            "com": com,
            "lift": phase.lift,
            "hands": hands,
            "posture": posture,
            "com_w": com_w,
            "posture_w": posture_w,
            "com_height": phase.com_height,
        }


def sole_sample(sim: OfficialSim, soles: dict):
    """ZMP (2,), per-foot total forces (2, 3), sole centres (2, 3), margin, other contacts at this instant."""
    contacts, others = sim.contacts()
    forces = np.zeros((2, 3))
    pts, fs, touching, poses = [], [], [], []
    centres = np.zeros((2, 3))
    for i, side in enumerate(SOLE_GEOMS):
        T = sim.sole_pose(side)
        centres[i] = T[:3, 3]
        p, f = contacts[side]
        if len(f):
            forces[i] = f.sum(axis=0)
            pts.append(p)
            fs.append(f)
        if forces[i, 2] > CONTACT_N:
            touching.append(soles[side])
            poses.append(T)
    if not touching:
        return np.full(2, np.nan), forces, centres, -np.inf, others
    zmp = wb.center_of_pressure(np.concatenate(pts), np.concatenate(fs))
    margin = wb.stability_margin(zmp, wb.support_polygon(touching, poses))
    return zmp, forces, centres, margin, others


def run_balance(settings: BalanceSettings | None = None, *, keep_qpos: bool = False, sim=None) -> BalanceRun:
    """Run the script in MuJoCo and return its log (``keep_qpos`` keeps MuJoCo's states to render)."""
    settings = settings or BalanceSettings()
    sim = sim or OfficialSim(settings.model)
    ctrl = _Controller(sim, settings)
    sim.set_q(ctrl.q0)
    phases = script(settings)
    dt = 1.0 / settings.rate
    substeps = max(1, round(dt / sim.model.opt.timestep))
    size = np.array([0.16, 0.072, 0.001])
    soles = {s: wb.Sole.box(g, size) for s, g in SOLE_GEOMS.items()}
    rows: dict[str, list] = {k: [] for k in ("t", "q", "com", "zmp", "forces", "sole", "margin", "speed", "tau", "ph")}
    ticks: dict[str, list] = {k: [] for k in ("t", "q", "ref", "plan", "viol", "ok")}
    qpos, others = [], set()
    reach = 0.0
    squat: dict = {}
    chest0 = sim.data.body("chest").xmat.reshape(3, 3).copy()
    ff = sim.load_torques() * 0.0
    forces = np.zeros((2, 3))
    end = {**ctrl.values(), "hands": None}
    for k, phase in enumerate(phases):
        start = dict(end)
        end = ctrl.end_values(phase, start)
        n = max(1, round(phase.duration * settings.rate))
        for i in range(n):
            previous = ctrl.q.copy()
            ctrl.force_feedback(forces, phase.support, dt)
            com_ref, viol, ok = ctrl.tick(start, end, (i + 1) / n, phase.support, dt)
            ticks["t"].append(sim.time)
            ticks["q"].append(ctrl.q.copy())
            ticks["ref"].append(com_ref)
            ticks["plan"].append(sim.tree.com(ctrl.q))
            ticks["viol"].append(viol)
            ticks["ok"].append(ok)
            for j in range(substeps):
                if settings.feedforward:
                    ff = (1.0 - settings.ff_filter) * ff + settings.ff_filter * sim.load_torques()
                # the servo targets ramp linearly from one IK tick to the next: held steps at 100 Hz
                # would hammer the stiff legs (the whole robot bounced at 100 Hz, +-40 N per sole)
                target = previous + (j + 1) / substeps * (ctrl.q - previous)
                sim.command_q(target, ff if settings.feedforward else None)
                sim.step()
                zmp, forces, centres, margin, oth = sole_sample(sim, soles)
                others.update(oth)
                rows["t"].append(sim.time)
                rows["q"].append(sim.q())
                rows["com"].append(sim.com())
                rows["zmp"].append(zmp)
                rows["forces"].append(forces)
                rows["sole"].append(centres)
                rows["margin"].append(margin)
                rows["speed"].append(sim.joint_speeds())
                rows["tau"].append(sim.data.actuator_force.copy())
                rows["ph"].append(k)
                if keep_qpos:
                    qpos.append(sim.data.qpos.copy())
        if phase.base_drop and phase.base_drop > 0:  # the bottom of the squat, as simulated
            R = sim.data.body("chest").xmat.reshape(3, 3)
            squat = {
                "base_drop_m": float(ctrl.q0[2] - sim.base_height()),
                "com_drop_m": float(ctrl.com0[2] - sim.com()[2]),
                "chest_tilt_deg": float(np.degrees(np.arccos(np.clip((R.T @ chest0)[2, 2], -1.0, 1.0)))),
            }
        if phase.name == "hold the reach":
            now = ctrl.values()["hands"]
            reach = float(min((now[h] - ctrl.shoulders0[h]) @ FORWARD for h in now))
    return BalanceRun(
        settings=settings,
        phases=phases,
        actuated=sim.actuated,
        torque_limits=sim.torque_limits,
        t=np.array(rows["t"]),
        q=np.array(rows["q"]),
        com=np.array(rows["com"]),
        zmp=np.array(rows["zmp"]),
        forces=np.array(rows["forces"]),
        sole_pos=np.array(rows["sole"]),
        polygon_margin=np.array(rows["margin"]),
        joint_speed=np.array(rows["speed"]),
        torque=np.array(rows["tau"]),
        phase=np.array(rows["ph"]),
        tick_t=np.array(ticks["t"]),
        q_ref=np.array(ticks["q"]),
        com_ref=np.array(ticks["ref"]),
        com_plan=np.array(ticks["plan"]),
        violation=np.array(ticks["viol"]),
        qp_ok=np.array(ticks["ok"]),
        hand_reach=reach,
        squat=squat,
        base_height0=float(ctrl.q0[2]),
        other_contacts=sorted(others),
        qpos=np.array(qpos) if keep_qpos else None,
    )


def short_settings() -> BalanceSettings:
    """The CI setting: every phase 25 % faster, 2.1 s on one foot (18.9 s simulated, against 24.5).

    Halving the phases instead quadruples the accelerations, and the run then misses its goals (ZMP
    margin 0.1 mm, slip 2.8 mm): docs/balance.md has the sensitivity table.
    """
    return replace(BalanceSettings(), time_scale=0.75, hold=2.1)
