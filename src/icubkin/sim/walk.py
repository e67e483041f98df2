"""The official iCub walking in MuJoCo: a :class:`~icubkin.walking.WalkPlan` tracked by the whole-body IK.

Position control, as in :mod:`.balance` (its controller is the template): a kinematic *reference*
iCub (icubkin's floating tree, ``q_ref`` (38,)) is moved at 100 Hz by
:class:`icubkin.wholebody.WholeBody`, and its 32 joint values are the targets of the simulated
position servos (:class:`~.official_sim.OfficialSim`), ramped linearly over the ten 1 ms physics
steps of a tick. Only the sole boxes' contacts hold the robot (friction
:class:`~.official_sim.ContactSettings`: 1.0 sliding, 0.02 m torsional; 5 ms contact time
constant); nothing acts on the base.

Each 10 ms tick ``i`` solves one QP towards the plan's sample ``i + 1``:

- hard equalities: both sole frames at the plan's poses (the stance foot fixed, the swing foot on
  its minimum-jerk path);
- hard inequalities: joint position and velocity limits, iKin's arm rows, self-collision capsules
  (the swinging leg passes the stance leg). No CoM-in-support constraint: the planned CoM may
  legitimately leave the stance sole (the ZMP must stay inside, not the CoM);
- soft tasks: the CoM at the plan's (weight :attr:`WalkSettings.com_cost`, gain
  :attr:`~WalkSettings.com_gain`) with the planned CoM velocity as a velocity feedforward; the
  chest's and the pelvis's orientation upright and facing the feet's mean heading (without the
  pelvis task the reference rolled its pelvis 14 deg to shift the CoM, and the angular momentum
  swung the ZMP to the soles' edges); a posture task towards the standing pose.

The servos get two feedforward torques: the **load feedforward** of the balance run (the torque
that holds each joint's present load, :meth:`OfficialSim.load_torques`, low-passed) and the
**speed feedforward** ``kv qdot_ref`` (the servos' damping then acts on the speed error instead of
the speed: without it a leg lags its target by ``kv / kp``). One named, switchable feedback on
the measured state, the **DCM stabilizer** (:attr:`WalkSettings.dcm_gain`): the CoM task's
target moves by ``k (xi_plan - xi_measured)`` (the horizontal DCM ``xi = c + c' / omega``,
measured from MuJoCo's CoM and CoM velocity, low-passed :attr:`~WalkSettings.dcm_filter`),
clipped to :attr:`~WalkSettings.feedback_clip`. docs/walking.md shows its effect.

World frame: z up, the floor z = 0 (the reference robot is raised :data:`.balance.SOLE_CLEARANCE`
so the sole boxes' bottoms lie on it), the robot faces -x. Units SI.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from .. import walking
from .. import wholebody as wb
from ..robots.icub.official import icub_urdf_model
from ..robots.icub.poses import standing_q
from ..walking import WalkingError
from .balance import SOLE_CLEARANCE, sole_sample
from .official_sim import SOLE_GEOMS, OfficialSim, ServoSettings

__all__ = ["WalkSettings", "WalkRun", "run_walk", "walk_plan", "walk_sim"]


@dataclass(frozen=True)
class WalkSettings:
    """The walk and its controller (SI units; angles in degrees where named ``_deg``).

    The walk: ``steps``, ``step_length`` [m] (between consecutive footprints), ``turn_deg`` (the
    heading change of the whole walk: ``turn_deg / (steps - 1)`` per step, the last step closing
    the feet), ``step_duration`` and ``double_support`` [s], ``apex_time`` (the swing sole's apex
    as a fraction of the swing: 0.5, not walking-controllers' 0.8, lands the foot at a third of the
    descent speed) and ``zmp_offset`` (forward, inward) [m] from the sole frame (the centre of the
    sole's contact box, 36 mm from every edge, instead of walking-controllers' (0.03, 0.005), 26 mm
    from the inner edge); the other pattern parameters are :class:`~icubkin.walking.WalkParams`'
    defaults; ``width`` [m] between the sole frames (:attr:`step_width`). ``settle`` [s]: simulated
    after the plan ends.

    The IK (:class:`~icubkin.wholebody.WholeBody`, one QP per tick at ``rate`` [Hz]): the CoM
    task's weight ``com_cost`` and ``com_gain`` (the fraction of the error corrected per tick, as
    in the balance run), ``velocity_feedforward`` (the planned CoM velocity added, so that a CoM on
    the plan stays on it); the chest's and the pelvis's (``root_link``) orientation, upright and
    facing the feet's mean heading, ``chest_cost``, ``pelvis_cost``; ``posture_cost`` (towards the
    standing pose); ``limit_gain`` and ``collision_gain`` (the joint limits' and the self-collision
    capsules' approach gains).

    The servos: ``feedforward``/``ff_filter`` the load feedforward and its low-pass (per physics
    step); ``velocity_servo`` adds ``kv qdot_ref`` (the reference's joint speed over the tick), so
    that the servos' damping acts on the speed error; ``hermite``: the targets between two ticks
    follow a cubic whose position and speed are continuous at the ticks (to second order; else a
    linear ramp, whose speed steps at every tick: kv times the step shook the stance sole at 100 Hz,
    +-60 N); ``leg_kv`` [N m s/rad] the leg servos' damping (:func:`walk_sim`).
    ``initial_double_support`` [s]: before the first lift-off. ``start_at_width``: the robot starts
    with its sole frames :attr:`step_width` apart (the standing pose's 0.14 m widened by the IK, the
    CoM over their middle), so that the first step starts as every later one does. From the
    standing pose's 0.14 m the first stance foot takes the weight with the CoM 20 mm from its ZMP
    point (47 mm at later lift-offs): its hip roll servo saturated at 37 N m 70 ms after the first
    lift-off and the ZMP reached the sole's inner edge (docs/walking.md, "The lift-off dip").

    The stabilizer (the feedback on the measured state, :meth:`without_feedback` switches it off):
    ``dcm_gain`` ``k`` of the DCM term ``k (xi_plan - xi)`` added to the CoM target, the measured DCM
    low-passed by ``dcm_filter`` per tick; ``zmp_gain`` [1/s] and ``com_fb_gain`` [1/s] of the
    ZMP-CoM controller (off by default: no better here); ``feedback_clip`` [m] bounds the shift.
    ``force_gain`` [m/(N s)], ``force_leak`` [s], ``force_clip`` [m]: the balance run's foot force
    difference control in double support (off by default: at 3e-4 it lifted a foot in the 0.3 s
    double supports and the ZMP margin got worse).
    """

    steps: int = 10
    step_length: float = 0.1
    turn_deg: float = 0.0
    step_duration: float = 0.9
    double_support: float = 0.3
    apex_time: float = 0.5
    zmp_offset: tuple[float, float] = (0.0265, -0.005)
    width: float | None = None
    initial_double_support: float = 0.8
    settle: float = 0.5
    rate: float = 100.0
    model: str = "iCubGazeboV2_5"
    com_cost: float = 100.0
    com_gain: float = 0.3
    velocity_feedforward: bool = True
    chest_cost: float = 1.0
    pelvis_cost: float = 10.0
    posture_cost: float = 0.01
    limit_gain: float = 0.2
    collision_gain: float = 0.85
    feedforward: bool = True
    ff_filter: float = 0.1
    velocity_servo: bool = True
    hermite: bool = True
    leg_kv: float = 100.0
    dcm_gain: float = 1.0
    dcm_filter: float = 0.3
    zmp_gain: float = 0.0
    com_fb_gain: float = 0.0
    feedback_clip: float = 0.03
    force_gain: float = 0.0
    force_leak: float = 1.0
    force_clip: float = 0.005
    start_at_width: bool = True

    def without_feedback(self) -> WalkSettings:
        """These settings with the stabilizer switched off (the load feedforward stays: it is no
        feedback on the CoM but the servos' gravity compensation)."""
        return replace(self, dcm_gain=0.0, zmp_gain=0.0, com_fb_gain=0.0, force_gain=0.0)

    def params(self) -> walking.WalkParams:
        return walking.WalkParams(
            step_length=self.step_length,
            step_duration=self.step_duration,
            double_support=self.double_support,
            apex_time=self.apex_time,
            zmp_offset=self.zmp_offset,
            width=self.step_width,
            initial_double_support=self.initial_double_support,
        )

    @property
    def step_width(self) -> float:
        """[m] :attr:`width`, or by default walking-controllers' 0.16 straight and 0.18 when turning
        (at 0.16 the reference's thighs reach the 5 mm capsule distance as the hips turn, and the
        IK then swings a knee at 4 rad/s to keep both soles on their footprints)."""
        if self.width is not None:
            return self.width
        return 0.18 if self.turn_deg else 0.16


@dataclass
class WalkRun:
    """What a walk logged, one row per 1 ms physics step or per 10 ms IK tick (``tick_*``).

    Physics rows (S,): ``t``, ``q`` (S, 38) measured, ``com`` (S, 3), ``zmp`` (S, 2) from the sole
    contact forces (NaN without support), ``forces`` (S, 2, 3) the floor's total force on the left
    and right sole [N], ``sole_pos`` (S, 2, 3) the sole boxes' centres, ``sole_pose`` (S, 2, 4, 4) their poses,
    ``polygon_margin`` (S,) the ZMP's signed distance to the measured support polygon [m],
    ``joint_speed``, ``torque`` (S, 32). Tick rows (T,): ``tick_t``, ``q_ref`` (T, 38) the reference,
    ``com_plan`` (T, 3) the plan's CoM at the tick's target time, ``com_cmd`` (T, 3) the CoM task's
    target (plan plus feedback), ``com_ref`` (T, 3) the reference robot's CoM, ``dcm_plan``,
    ``dcm_meas`` (T, 2), ``zmp_plan`` (T, 2), ``control_s`` (T,) the controller's time per tick
    [s], ``qp_ok`` (T,). ``plan`` the :class:`~icubkin.walking.WalkPlan`, ``plan_s`` its
    computation time [s]; ``base_height0`` [m]; ``other_contacts`` the bodies other than the soles
    that touched the floor, ``other_contact_t`` [s] the first such touch (None: none); ``qpos``
    MuJoCo's states (to render).
    """

    settings: WalkSettings
    plan: walking.WalkPlan
    plan_s: float
    actuated: tuple[str, ...]
    torque_limits: np.ndarray
    t: np.ndarray
    q: np.ndarray
    com: np.ndarray
    zmp: np.ndarray
    forces: np.ndarray
    sole_pos: np.ndarray
    sole_pose: np.ndarray
    polygon_margin: np.ndarray
    joint_speed: np.ndarray
    torque: np.ndarray
    tick_t: np.ndarray
    q_ref: np.ndarray
    com_plan: np.ndarray
    com_cmd: np.ndarray
    com_ref: np.ndarray
    dcm_plan: np.ndarray
    dcm_meas: np.ndarray
    zmp_plan: np.ndarray
    control_s: np.ndarray
    qp_ok: np.ndarray
    base_height0: float
    other_contacts: list[str] = field(default_factory=list)
    other_contact_t: float | None = None
    qpos: np.ndarray | None = None


def walk_sim(s: WalkSettings) -> OfficialSim:
    """The simulation a walk runs in: :class:`OfficialSim` with the leg servos' damping
    :attr:`WalkSettings.leg_kv` (the other servo values are :class:`ServoSettings`')."""
    base = ServoSettings()
    return OfficialSim(s.model, ServoSettings(kv={**base.kv, "leg": s.leg_kv}))


def walk_plan(tree, q0: np.ndarray, s: WalkSettings) -> walking.WalkPlan:
    """The pattern of ``s`` from the reference robot's pose ``q0`` (38,) (raised: box bottoms at z = 0)."""
    p = s.params()
    T_l, T_r = tree.fk(q0, "l_sole"), tree.fk(q0, "r_sole")
    if s.turn_deg:
        per_step = math.radians(s.turn_deg) / max(1, s.steps - 1)
        steps = walking.turn(s.steps, per_step, left=T_l, right=T_r, step_length=s.step_length, params=p)
    else:
        steps = walking.straight(s.steps, s.step_length, left=T_l, right=T_r, params=p)
    return walking.plan_walk(steps, p, tree.com(q0), dt=1.0 / s.rate)


def _mean_yaw(T_a: np.ndarray, T_b: np.ndarray) -> float:
    """[rad] the mean heading of two flat poses (a circular mean: the official iCub faces -x, where
    the headings wrap from pi to -pi)."""
    a, b = walking.yaw_of(T_a), walking.yaw_of(T_b)
    return math.atan2(math.sin(a) + math.sin(b), math.cos(a) + math.cos(b))


def _yaw_rotation(yaw: float) -> np.ndarray:
    c, sn = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -sn, 0.0], [sn, c, 0.0], [0.0, 0.0, 1.0]])


def _stance_at_width(solver, tree, q: np.ndarray, width: float) -> np.ndarray:
    """The standing pose ``q`` with its sole frames ``width`` [m] apart (each moved sideways by
    half the difference, flat, on the floor), the CoM back over their middle, the pelvis upright."""
    T_l, T_r = tree.fk(q, "l_sole"), tree.fk(q, "r_sole")
    mid = 0.5 * (T_l[:3, 3] + T_r[:3, 3])
    axis = (T_l[:3, 3] - T_r[:3, 3]) / np.linalg.norm(T_l[:3, 3] - T_r[:3, 3])
    goal_l, goal_r = T_l.copy(), T_r.copy()
    goal_l[:3, 3] = mid + 0.5 * width * axis
    goal_r[:3, 3] = mid - 0.5 * width * axis
    com = tree.com(q)
    com[:2] = mid[:2]
    R = tree.fk(q, "root_link")
    tasks = [
        wb.ComTask(com, cost=100.0),
        wb.FrameTask("root_link", R, weights=[0, 0, 0, 10, 10, 10]),
        wb.PostureTask(q, 0.01),
    ]
    hard = [wb.FrameTask("l_sole", goal_l), wb.FrameTask("r_sole", goal_r)]
    res = solver.solve(q, tasks, hard=hard, goals=hard, max_iter=2000)
    if not res.success:
        raise WalkingError(
            f"cannot stand with the soles {width:g} m apart ({res.reason}; the soles {res.pos_error * 1e3:.1f} mm "
            "from their places): a width nearer the standing pose's, or start_at_width=False"
        )
    return res.q


class _Controller:
    """The reference robot, the plan and the IK of one walk."""

    def __init__(self, sim: OfficialSim, s: WalkSettings):
        tree = sim.tree
        geometry = icub_urdf_model(s.model, floating_base=True).geometry or {}
        avoid = wb.CollisionAvoidance(wb.fit_capsules(geometry), gain=s.collision_gain)
        self.solver = wb.WholeBody(tree, [avoid], limit_gain=s.limit_gain)
        q = standing_q(tree)
        q[2] += SOLE_CLEARANCE
        if s.start_at_width:
            q = _stance_at_width(self.solver, tree, q, s.step_width)
        self.q0, self.q, self.tree, self.s = q, q.copy(), tree, s
        t0 = time.perf_counter()
        self.plan = walk_plan(tree, q, s)
        self.plan_s = time.perf_counter() - t0
        self.R_chest0 = tree.fk(q, "chest")[:3, :3]
        self.R_pelvis0 = tree.fk(q, "root_link")[:3, :3]
        self.yaw0 = _mean_yaw(self.plan.left[0], self.plan.right[0])
        self.dcm_error = np.zeros(2)
        self.offset = np.zeros(2)  # [m] the stabilizer's shift of the CoM target
        self.dz = 0.0  # [m] the force difference control's sole height difference, right minus left

    def stabilize(self, i: int, dcm_meas, zmp_meas, com_meas, forces, dt: float) -> None:
        """The stabilizer's CoM shift after tick ``i``: the ZMP-CoM controller of walking-controllers
        (``c' = c'_plan - k_zmp (p_plan - p) + k_com (c_plan - c)``, integrated into the target's
        offset; the DCM term ``k_dcm (xi_plan - xi)`` is added in :meth:`tick`), and the foot force
        difference control's sole height difference ``dz``."""
        s, plan = self.s, self.plan
        k = int(np.clip(i, 0, len(plan) - 1))
        if s.zmp_gain or s.com_fb_gain:
            rate = np.zeros(2)
            if s.zmp_gain and zmp_meas is not None and np.all(np.isfinite(zmp_meas)):
                rate -= s.zmp_gain * (plan.zmp[k] - zmp_meas)
            if s.com_fb_gain:
                rate += s.com_fb_gain * (plan.com[k, :2] - com_meas[:2])
            self.offset = np.clip(self.offset + dt * rate, -s.feedback_clip, s.feedback_clip)
        if s.force_gain > 0.0 and plan.contact[k].all():
            # the right sole's planned share of the weight: where the planned ZMP lies between the soles
            a, b = plan.left[k][:2, 3], plan.right[k][:2, 3]
            share = float(np.clip((plan.zmp[k] - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0))
            error = forces[1, 2] - share * (forces[0, 2] + forces[1, 2])
            self.dz += dt * (s.force_gain * error - self.dz / s.force_leak)
        else:
            self.dz -= dt * self.dz / s.force_leak
        self.dz = float(np.clip(self.dz, -s.force_clip, s.force_clip))

    def targets(self, i: int) -> int:
        return min(i + 1, len(self.plan) - 1)

    def tick(self, i: int, dcm_meas: np.ndarray | None, dt: float):
        """One IK step towards the plan's sample ``i + 1``; returns ``(com_cmd, ok)``."""
        s, plan = self.s, self.plan
        j = self.targets(i)
        com_cmd = plan.com[j].copy()
        com_cmd[:2] += self.offset
        if s.dcm_gain > 0.0 and dcm_meas is not None:
            error = plan.dcm[min(i, len(plan) - 1)] - dcm_meas
            self.dcm_error += s.dcm_filter * (error - self.dcm_error)
            com_cmd[:2] += np.clip(s.dcm_gain * self.dcm_error, -s.feedback_clip, s.feedback_clip)
        target = com_cmd.copy()
        if s.velocity_feedforward:
            # the CoM task moves the CoM by gain * error per tick; this offset adds the plan's own motion
            # so that a CoM on the plan stays on it: c + g (target - c) = c + g e + v dt
            target += plan.com_vel[j] * dt * (1.0 - s.com_gain) / s.com_gain
        yaw = _mean_yaw(plan.left[j], plan.right[j]) - self.yaw0
        T_chest, T_pelvis = np.eye(4), np.eye(4)
        T_chest[:3, :3] = _yaw_rotation(yaw) @ self.R_chest0
        T_pelvis[:3, :3] = _yaw_rotation(yaw) @ self.R_pelvis0
        c, b = s.chest_cost, s.pelvis_cost
        tasks = [
            wb.ComTask(target, cost=s.com_cost, gain=s.com_gain),
            wb.FrameTask("chest", T_chest, weights=[0, 0, 0, c, c, c], gain=s.com_gain),
            wb.FrameTask("root_link", T_pelvis, weights=[0, 0, 0, b, b, b], gain=s.com_gain),
            wb.PostureTask(self.q0, s.posture_cost),
        ]
        T_l, T_r = plan.left[j].copy(), plan.right[j].copy()
        T_l[2, 3] -= 0.5 * self.dz
        T_r[2, 3] += 0.5 * self.dz
        hard = [wb.FrameTask("l_sole", T_l), wb.FrameTask("r_sole", T_r)]
        info = self.solver.step_info(self.q, tasks, dt, hard=hard)
        self.q = self.solver.integrate(self.q, info.v, dt)
        return com_cmd, info.ok


def _measured_dcm(sim: OfficialSim, omega: float) -> np.ndarray:
    """The horizontal DCM (2,) of the simulated robot: its CoM plus the CoM velocity over omega."""
    mj = sim.mujoco
    mj.mj_subtreeVel(sim.model, sim.data)
    root = sim.model.body("root_link").id
    return sim.com()[:2] + sim.data.subtree_linvel[root, :2] / omega


def run_walk(settings: WalkSettings | None = None, *, keep_qpos: bool = False, sim=None) -> WalkRun:
    """Walk the plan of ``settings`` in MuJoCo and return the log (``keep_qpos`` keeps MuJoCo's states).

    ``sim``: the simulation to walk in, used as it is (default :func:`walk_sim`)."""
    s = settings or WalkSettings()
    sim = sim or walk_sim(s)
    ctrl = _Controller(sim, s)
    plan = ctrl.plan
    sim.set_q(ctrl.q0)
    dt = 1.0 / s.rate
    substeps = max(1, round(dt / sim.model.opt.timestep))
    soles = {side: wb.Sole.box(g, np.array([0.16, 0.072, 0.001])) for side, g in SOLE_GEOMS.items()}
    n_ticks = len(plan) + round(s.settle * s.rate)
    keys = ("t", "q", "com", "zmp", "forces", "sole", "pose", "margin", "speed", "tau")
    rows: dict[str, list] = {k: [] for k in keys}
    tk: dict[str, list] = {k: [] for k in ("t", "q", "plan", "cmd", "ref", "dplan", "dmeas", "zplan", "ms", "ok")}
    qpos: list[np.ndarray] = []
    others: set[str] = set()
    other_t: float | None = None
    ff = np.zeros(len(sim.actuated))
    cols = sim.tree.columns(list(sim.actuated))
    kv = np.array([sim.servos.kv[sim.servos.group(n)] for n in sim.actuated])
    v_last = np.zeros(sim.tree.nq)  # [rad/s] the previous tick's reference speed
    zmp_tick, forces = np.full(2, np.nan), np.zeros((2, 3))
    for i in range(n_ticks):
        previous = ctrl.q.copy()
        dcm_meas = _measured_dcm(sim, plan.omega)
        t0 = time.perf_counter()
        ctrl.stabilize(i - 1, dcm_meas, zmp_tick, sim.com(), forces, dt)
        com_cmd, ok = ctrl.tick(i, dcm_meas, dt)
        tk["ms"].append(time.perf_counter() - t0)
        j = ctrl.targets(i)
        tk["t"].append(sim.time)
        tk["q"].append(ctrl.q.copy())
        tk["plan"].append(plan.com[j])
        tk["cmd"].append(com_cmd)
        tk["ref"].append(sim.tree.com(ctrl.q))
        tk["dplan"].append(plan.dcm[min(i, len(plan) - 1)])
        tk["dmeas"].append(dcm_meas)
        tk["zplan"].append(plan.zmp[min(i, len(plan) - 1)])
        tk["ok"].append(ok)
        zmp_sum, n_zmp = np.zeros(2), 0
        # the servos' damping acts on the joint speed, not on its error: without the reference's speed
        # (kv qdot_ref as a torque) a leg lags its target by kv / kp = 67 ms (the swing foot lands late)
        v_tick = (ctrl.q - previous) / dt
        if s.hermite:
            # a cubic from (previous, mean of the last two ticks' speeds) to (q, this tick's speed
            # extrapolated): position and speed continuous at the ticks to second order
            m0, m1 = 0.5 * (v_last + v_tick) * dt, (1.5 * v_tick - 0.5 * v_last) * dt
        for k in range(substeps):
            if s.feedforward:
                ff = (1.0 - s.ff_filter) * ff + s.ff_filter * sim.load_torques()
            a = (k + 1) / substeps
            if s.hermite:
                target = (
                    (2 * a**3 - 3 * a**2 + 1) * previous
                    + (a**3 - 2 * a**2 + a) * m0
                    + (3 * a**2 - 2 * a**3) * ctrl.q
                    + (a**3 - a**2) * m1
                )
                speed = (
                    (6 * a**2 - 6 * a) * (previous - ctrl.q) + (3 * a**2 - 4 * a + 1) * m0 + (3 * a**2 - 2 * a) * m1
                ) / dt
            else:
                target, speed = previous + a * (ctrl.q - previous), v_tick
            tau_v = kv * speed[cols] if s.velocity_servo else 0.0
            sim.command_q(target, (ff if s.feedforward else 0.0) + tau_v)
            sim.step()
            zmp, forces, centres, margin, oth = sole_sample(sim, soles)
            if oth and not others:
                other_t = sim.time
            others.update(oth)
            if np.all(np.isfinite(zmp)):
                zmp_sum += zmp
                n_zmp += 1
            rows["t"].append(sim.time)
            rows["q"].append(sim.q())
            rows["com"].append(sim.com())
            rows["zmp"].append(zmp)
            rows["forces"].append(forces)
            rows["sole"].append(centres)
            rows["pose"].append([sim.sole_pose(side) for side in SOLE_GEOMS])
            rows["margin"].append(margin)
            rows["speed"].append(sim.joint_speeds())
            rows["tau"].append(sim.data.actuator_force.copy())
            if keep_qpos:
                qpos.append(sim.data.qpos.copy())
        zmp_tick = zmp_sum / n_zmp if n_zmp else np.full(2, np.nan)
        v_last = v_tick
    return WalkRun(
        settings=s,
        plan=plan,
        plan_s=ctrl.plan_s,
        actuated=sim.actuated,
        torque_limits=sim.torque_limits,
        t=np.array(rows["t"]),
        q=np.array(rows["q"]),
        com=np.array(rows["com"]),
        zmp=np.array(rows["zmp"]),
        forces=np.array(rows["forces"]),
        sole_pos=np.array(rows["sole"]),
        sole_pose=np.array(rows["pose"]),
        polygon_margin=np.array(rows["margin"]),
        joint_speed=np.array(rows["speed"]),
        torque=np.array(rows["tau"]),
        tick_t=np.array(tk["t"]),
        q_ref=np.array(tk["q"]),
        com_plan=np.array(tk["plan"]),
        com_cmd=np.array(tk["cmd"]),
        com_ref=np.array(tk["ref"]),
        dcm_plan=np.array(tk["dplan"]),
        dcm_meas=np.array(tk["dmeas"]),
        zmp_plan=np.array(tk["zplan"]),
        control_s=np.array(tk["ms"]),
        qp_ok=np.array(tk["ok"]),
        base_height0=float(ctrl.q0[2]),
        other_contacts=sorted(others),
        other_contact_t=other_t,
        qpos=np.array(qpos) if keep_qpos else None,
    )
