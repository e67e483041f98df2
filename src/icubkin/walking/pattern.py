"""The walking pattern: CoM, ZMP, DCM and both soles, sampled every ``dt`` from a footstep plan.

World frame: z up; the floor is the plane of the initial contact boxes' bottom faces; poses are the
sole frames' (4, 4). Units SI.

The method (default ``"dcm"``, the DCM approach of the iCub's walking-controllers, after
Englsberger et al., IEEE T-RO 2015):

1. **ZMP reference** (the DCM planner's virtual repellent point, on the floor): during each swing it
   stays at the stance foot's ZMP point (:attr:`WalkParams.zmp_offset` from its sole frame); in each
   double support it moves to the next stance foot's point along a minimum-jerk profile (a straight
   segment between two points of the double-support polygon, so it never leaves it and keeps at
   least the smaller of the two points' margins). It starts where the walk's start says (under the
   CoM at rest; where the previous plan had it when replanning) and ends at the resting point
   (:attr:`WalkParams.final_offset` of the way between the last two footprints' points).
2. **The start and the end**: the bounded DCM of a reference meets the robot's DCM at the start only
   if the reference says so. Two ``sin^2`` bumps, one from the start to the end of the next double
   support (from rest: the initial double support) and one in the final double support, with
   coefficients (2,) solved from a 2x2 linear system per axis, make the plan's DCM start on the
   robot's (``c + c' / omega``: on the CoM when at rest) and the CoM end on the final ZMP, at rest.
   From rest, the first bump is the familiar ZMP swing *away* from the first stance foot that sets
   the CoM moving towards it; from a moving robot, it is what catches the motion it already has.
3. **DCM and CoM** (:mod:`.lipm`): the DCM integrated backward from the end, the CoM forward along
   it, both exactly for the sampled reference; the CoM's velocity ``omega (xi - x)`` and acceleration
   ``omega^2 (x - p)``, so the CoM's cart-table ZMP is the reference.
4. The reference's margin inside the support polygon (the contact boxes of the feet in contact) is
   checked at every sample; a plan that cannot keep :attr:`WalkParams.zmp_margin` raises
   :class:`~.params.WalkingError` (the robot's motion cannot be caught by these footsteps).

``method="preview"`` drives the same reference through Kajita's ZMP preview control (ICRA 2003)
instead, as a cross-check, from rest only: the CoM then starts at rest but its cart-table ZMP lags
the reference by a few millimetres, and the walk ends only nearly at rest. The DCM method is the
default because it is the iCub's, closed-form (no gains, no horizon), exact (the planned CoM's ZMP
*is* the checked reference) and exactly at rest at both ends.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..options import choice, positive
from ..wholebody.support import Sole, halfplanes, stability_margin
from .footsteps import SIDES, Footstep, FootstepPlan
from .lipm import com_of_dcm, dcm_of_zmp, preview_control
from .params import WalkingError, WalkParams
from .plan import Method, WalkPlan, contact_polygon, polygons_overlap
from .swing import minimum_jerk, minimum_jerk_rate, resumed_swing_poses, swing_poses

__all__ = ["StartState", "plan_walk", "plan_from_state", "zmp_point"]

_EPS = 1e-9  # [s] event times within this of a sample count as on it


@dataclass(frozen=True)
class StartState:
    """Where a plan starts: at ``t`` [s], the CoM ``com`` (3,) [m] moving at ``com_vel`` (3,) [m/s];
    the ZMP reference's segment in progress starts at ``(knot_t [s], zmp (2,) [m])`` (``knot_t <= t``;
    None: at ``t``); ``at_rest``: a plan from standing still (its first samples are the ``"start"``
    phase)."""

    t: float
    com: np.ndarray
    com_vel: np.ndarray
    zmp: np.ndarray
    at_rest: bool = False
    knot_t: float | None = None


def _footprints(steps: Sequence[Footstep], left: np.ndarray, right: np.ndarray):
    """Per step: (stance side, stance pose, swing pose before) checked for time order."""
    current = {"l": left, "r": right}
    out = []
    prev_end = -math.inf
    for i, s in enumerate(steps):
        if s.t_start < prev_end:
            raise WalkingError(
                f"footstep {i} lifts off at {s.t_start:g} s, before the previous one lands at {prev_end:g} s: "
                "one foot swings at a time"
            )
        if abs(s.pose[2, 2] - 1.0) > 1e-3:
            raise WalkingError(f"footstep {i} does not land flat: its z axis is {s.pose[:3, 2].round(4)}")
        other = "r" if s.side == "l" else "l"
        out.append((other, current[other], current[s.side]))
        current = dict(current, **{s.side: s.pose})
        prev_end = s.t_end
    return out, current


def zmp_point(pose: np.ndarray, side: str, offset) -> np.ndarray:
    """(2,) [m] the ZMP point of the ``side`` ("l"/"r") sole at ``pose`` (4, 4), world frame: ``offset``
    (:attr:`WalkParams.zmp_offset`, forward and inward) from its sole frame."""
    inward = -1.0 if side == "l" else 1.0  # the sole frame's y points left
    return pose[:2, 3] + pose[:2, :2] @ np.array([offset[0], inward * offset[1]])


def _piecewise_minjerk(t: np.ndarray, knots: np.ndarray, values: np.ndarray) -> np.ndarray:
    """values (K, d) at knot times (K,), joined by minimum-jerk segments; constant outside."""
    j = np.clip(np.searchsorted(knots, t, side="right") - 1, 0, len(knots) - 2)
    span = knots[j + 1] - knots[j]
    s = np.where(span > 0.0, (t - knots[j]) / np.where(span > 0.0, span, 1.0), 1.0)
    a = minimum_jerk(s)[:, None]
    return values[j] + a * (values[j + 1] - values[j])


def _bump(t: np.ndarray, t0: float, t1: float) -> np.ndarray:
    s = np.clip((t - t0) / (t1 - t0), 0.0, 1.0)
    return np.sin(np.pi * s) ** 2


def _inputs(steps, params, left, right, dt, soles, method):
    """The checked inputs: (params, method, dt, the footstep plan, left, right, shapes by side)."""
    p = params
    if not isinstance(p, WalkParams):
        raise WalkingError(f"params must be a WalkParams (the robot's walking parameters), got {p!r}")
    m = choice(Method, method, "walking method")
    dt = positive(dt, "dt")
    if dt > 0.05:
        raise WalkingError(f"dt = {dt} s is too coarse for a walk (at most 0.05 s; walking controllers run at 0.01 s)")
    if isinstance(steps, FootstepPlan):
        left = steps.left if left is None else left
        right = steps.right if right is None else right
        plan_steps = steps
    else:
        if left is None or right is None:
            raise WalkingError("a walk needs the initial left and right sole poses with a list of footsteps")
        plan_steps = FootstepPlan(np.asarray(left, float), np.asarray(right, float), tuple(steps))
    if len(plan_steps) == 0:
        raise WalkingError("a walk needs one footstep or more")
    for s in plan_steps:
        if not isinstance(s, Footstep):
            raise WalkingError(f"steps must be Footstep objects, got {type(s).__name__}")
    pair = tuple(soles) if soles is not None else ()
    if len(pair) != 2 or not all(isinstance(s, Sole) for s in pair):
        raise WalkingError("soles must be two Sole shapes (left, right) in the sole frames (the robot's contact boxes)")
    return p, m, dt, plan_steps, np.asarray(left, float), np.asarray(right, float), dict(zip(SIDES, pair))


def _zmp_reference(t, plan_steps, seq, final, p: WalkParams, start: StartState, T_end, dt):
    """The ZMP reference (N, 2) through knots at every lift-off and touch-down after the start, and
    the knots ``(times (K,), values (K, 2))``."""
    knots, values = [start.t if start.knot_t is None else start.knot_t], [start.zmp]
    for i, (s, (stance, T_st, _)) in enumerate(zip(plan_steps, seq)):
        point = zmp_point(T_st, stance, p.zmp_offset)
        if s.t_start <= start.t + _EPS:  # a swing in progress: the ZMP stays on its stance foot
            knots.append(s.t_end)
            values.append(point)
            continue
        if len(knots) > 1 and s.t_start - knots[-1] < 2 * dt:
            raise WalkingError(
                f"the double support before footstep {i} lasts {s.t_start - knots[-1]:.3g} s: the ZMP needs "
                f"two samples (2 dt = {2 * dt:g} s) or more to move to the next foot"
            )
        knots += [s.t_start, s.t_end]
        values += [point, point]
    last = plan_steps[-1]
    other = last.side
    stance_last = "r" if other == "l" else "l"
    a = zmp_point(final[stance_last], stance_last, p.zmp_offset)
    b = zmp_point(final[other], other, p.zmp_offset)
    knots.append(T_end)
    values.append(a + p.final_offset * (b - a))
    K, V = np.array(knots), np.array(values)
    return _piecewise_minjerk(t, K, V), (K, V)


def _contacts_and_poses(t, plan_steps, seq, left, right, p: WalkParams, start: StartState):
    """``(contact (N, 2), phase (N,), poses {side: (N, 4, 4)})`` of the soles."""
    N = len(t)
    contact = np.ones((N, 2), dtype=bool)
    phase = np.full(N, "double", dtype=object)
    first, last = plan_steps[0], plan_steps[-1]
    if start.at_rest:
        phase[t < first.t_start - _EPS] = "start"
    phase[t > last.t_end + _EPS] = "end"
    poses = {"l": np.repeat(left[None], N, axis=0), "r": np.repeat(right[None], N, axis=0)}
    for s in plan_steps:
        swing = (t > s.t_start + _EPS) & (t < s.t_end - _EPS)
        contact[swing, SIDES.index(s.side)] = False
        phase[swing] = "left" if s.side == "r" else "right"
        after = t >= s.t_end - _EPS
        poses[s.side][after] = s.pose
    for s, (_, _, T_before) in zip(plan_steps, seq):
        swing = (t > s.t_start + _EPS) & (t < s.t_end - _EPS)
        if s.resume is not None:  # re-targeted in flight: from where the foot was then
            poses[s.side][swing] = resumed_swing_poses(s.resume, s.pose, t[swing], s.t_end, p.step_height, p.apex_time)
            continue
        sw = (t[swing] - s.t_start) / s.duration
        poses[s.side][swing] = swing_poses(T_before, s.pose, sw, p.step_height, p.apex_time)
    return contact, phase, poses


def _supports(t, contact, poses, shape):
    """The distinct support polygons and each sample's index into them; raises if two feet overlap."""
    key = np.zeros(len(t), dtype=int)
    polygons: list[np.ndarray] = []
    # a new polygon wherever the contact set changes or a foot in contact has moved (it just landed)
    change = np.r_[True, np.any(contact[1:] != contact[:-1], axis=1)]
    for i, side in enumerate(SIDES):
        moved = np.abs(np.diff(poses[side], axis=0)).max(axis=(1, 2)) > 1e-12
        change[1:] |= moved & contact[1:, i]
    starts = np.flatnonzero(change)
    for j, i0 in enumerate(starts):
        i1 = starts[j + 1] if j + 1 < len(starts) else len(t)
        feet = [(shape[s], poses[s][i0]) for s, c in zip(SIDES, contact[i0]) if c]
        if len(feet) == 2:
            boxes = [contact_polygon([sh], [T]) for sh, T in feet]
            if polygons_overlap(boxes[0], boxes[1]):
                raise WalkingError(f"the feet's contact boxes overlap at t = {t[i0]:.2f} s: the footsteps collide")
        polygons.append(contact_polygon([f[0] for f in feet], [f[1] for f in feet]))
        key[i0:i1] = len(polygons) - 1
    return polygons, key


def _margins(zmp, polygons, key) -> np.ndarray:
    out = np.empty(len(zmp))
    for j, P in enumerate(polygons):
        rows = np.flatnonzero(key == j)
        N, d = halfplanes(P)
        slack = (d[None, :] - zmp[rows] @ N.T).min(axis=1)
        out[rows] = slack
        for r in rows[slack < 0.0]:  # outside: the distance to the polygon, not to an edge's line
            out[r] = stability_margin(zmp[r], P)
    return out


def _matched(zmp, t, xi0, x0, dt, omega, window, t_land, T_end) -> np.ndarray:
    """The reference plus the two bumps that start the DCM on ``xi0`` and end the CoM on the last ZMP."""
    b1 = _bump(t, window[0], window[1])[:, None]
    b2 = _bump(t, t_land, T_end)[:, None]

    def response(r, x_start):
        xi = dcm_of_zmp(r, dt, omega)
        return xi[0], com_of_dcm(r, xi, x_start, dt, omega)[-1]

    xi_b, xN_b = response(zmp, x0)
    xi_1, xN_1 = response(b1, np.zeros(1))
    xi_2, xN_2 = response(b2, np.zeros(1))
    M = np.array([[xi_1[0], xi_2[0]], [xN_1[0], xN_2[0]]])
    rhs = np.vstack([xi0 - xi_b, zmp[-1] - xN_b])  # (2, 2): rows = conditions, columns = axes
    c = np.linalg.solve(M, rhs)
    return zmp + b1 * c[0] + b2 * c[1]


def _first_window(plan_steps, start: StartState) -> tuple[float, float]:
    """Where the start's bump acts: from rest the initial double support; from a moving robot, up to
    the end of the next double support (the next lift-off after the next touch-down)."""
    first = plan_steps[0]
    if start.at_rest:
        return start.t, first.t_start
    upcoming = [s.t_start for s in plan_steps if s.t_start > start.t + _EPS]
    landing = min((s.t_end for s in plan_steps if s.t_end > start.t + _EPS), default=None)
    after = [x for x in upcoming if landing is None or x > landing - _EPS] or upcoming
    end = after[0] if after else plan_steps[-1].t_end
    return start.t, end


def _com_xy(zmp, t, start: StartState, plan_steps, dt, omega, T_end, method: Method, height, g):
    """``(zmp, xy, vel_xy, acc_xy, xi)`` of the CoM along the (matched) reference."""
    if method is Method.DCM:
        xi0 = start.com[:2] + start.com_vel[:2] / omega
        window = _first_window(plan_steps, start)
        zmp = _matched(zmp, t, xi0, start.com[:2], dt, omega, window, plan_steps[-1].t_end, T_end)
        xi = dcm_of_zmp(zmp, dt, omega)
        xy = com_of_dcm(zmp, xi, start.com[:2], dt, omega)
        return zmp, xy, omega * (xi - xy), omega**2 * (xy - zmp), xi
    if not start.at_rest:
        raise WalkingError("method='preview' plans from rest only; replan with the DCM method")
    res = preview_control(zmp, start.com[:2], dt, height, g)
    xi = res.com + res.com_vel / omega
    return res.zmp, res.com, res.com_vel, res.com_acc, xi  # what the CoM does, checked, not the reference


def plan_from_state(
    steps, params: WalkParams, start: StartState, left=None, right=None, dt: float = 0.01, *, soles, method="dcm"
) -> WalkPlan:
    """The walk of the footstep plan ``steps`` (a :class:`FootstepPlan`, or a sequence of
    :class:`Footstep` with ``left``/``right`` given) from ``start`` (a :class:`StartState`).

    ``left``, ``right`` (4, 4): the sole poses at the start (a foot swinging then: its pose at its
    lift-off); ``dt`` [s] the sample period; ``soles``: the contact shapes (left, right) in the sole
    frames; ``method``: "dcm" or "preview" (from rest only). Footsteps' times are absolute; a step
    with ``t_start`` before ``start.t`` is the swing in progress. Raises :class:`WalkingError` for
    inconsistent steps or a plan whose ZMP cannot keep :attr:`WalkParams.zmp_margin` inside the
    support polygon.
    """
    p, m, dt, plan_steps, left, right, shape = _inputs(steps, params, left, right, dt, soles, method)
    com0 = np.asarray(start.com, dtype=float)
    if com0.shape != (3,) or not np.all(np.isfinite(com0)) or not np.all(np.isfinite(start.com_vel)):
        raise WalkingError(f"the start's CoM must be a finite (3,) position and velocity, got shape {com0.shape}")
    seq, final = _footprints(plan_steps, left, right)
    floor = float(min(shape[s].world_points(T)[:, 2].min() for s, T in (("l", left), ("r", right))))
    height = (com0[2] - floor) if p.com_height is None else p.com_height
    if not height > 0.05:
        raise WalkingError(f"the CoM is {com0[2] - floor:.4g} m above the floor: not a standing robot")
    omega = p.omega(height)
    first, last = plan_steps[0], plan_steps[-1]
    if last.t_end <= start.t + _EPS:
        raise WalkingError(f"every footstep has landed by t = {start.t:g} s: nothing left to plan")
    if start.at_rest and first.t_start < start.t + 2 * dt:
        raise WalkingError(
            f"the first lift-off at {first.t_start:g} s leaves no initial double support (a walk from rest "
            f"starting at {start.t:g} s needs two samples of dt = {dt} s before it)"
        )
    first_event = first.t_start if first.t_start > start.t + _EPS else first.t_end
    if first_event - start.t < 2 * dt:
        raise WalkingError(
            f"the first event at {first_event:g} s leaves less than two samples after the start at {start.t:g} s "
            f"(dt = {dt} s)"
        )
    T_end = start.t + math.ceil((last.t_end + p.final_double_support - start.t) / dt - 1e-9) * dt
    N = int(round((T_end - start.t) / dt)) + 1
    t = start.t + np.arange(N) * dt
    zmp, knots = _zmp_reference(t, plan_steps, seq, final, p, start, T_end, dt)
    contact, phase, poses = _contacts_and_poses(t, plan_steps, seq, left, right, p, start)
    polygons, support_index = _supports(t, contact, poses, shape)
    zmp, xy, vel_xy, acc_xy, xi = _com_xy(zmp, t, start, plan_steps, dt, omega, T_end, m, height, p.gravity)
    margin = _margins(zmp, polygons, support_index)
    worst = int(np.argmin(margin))
    if margin[worst] < p.zmp_margin - 1e-9:
        raise WalkingError(
            f"the planned ZMP comes {margin[worst] * 1e3:.1f} mm inside the support polygon at t = {t[worst]:.2f} s "
            f"({phase[worst]} phase), less than WalkParams.zmp_margin = {p.zmp_margin * 1e3:.1f} mm: "
            "a longer initial/final double support, a smaller zmp_offset or step, or a smaller margin"
        )
    z0, z1 = com0[2], floor + height
    sz = np.clip((t - start.t) / (first_event - start.t), 0.0, 1.0)
    vz = (z1 - z0) * (minimum_jerk_rate(sz) / (first_event - start.t))
    return WalkPlan(
        t=t,
        com=np.column_stack([xy, z0 + (z1 - z0) * minimum_jerk(sz)]),
        com_vel=np.column_stack([vel_xy, vz]),
        com_acc=np.column_stack([acc_xy, np.gradient(vz, t)]),
        zmp=zmp,
        dcm=xi,
        left=poses["l"],
        right=poses["r"],
        contact=contact,
        phase=phase.astype(str),
        support_index=support_index,
        polygons=polygons,
        margin=margin,
        omega=omega,
        height=float(height),
        floor=floor,
        dt=dt,
        steps=plan_steps,
        soles=(shape["l"], shape["r"]),
        method=m.value,
        params=p,
        knots=knots,
    )


def plan_walk(
    steps, params: WalkParams, com0=None, left=None, right=None, dt: float = 0.01, *, soles, method="dcm", t0=0.0
) -> WalkPlan:
    """The walk of ``steps`` from the CoM ``com0`` (3,) at rest at time ``t0`` [s] (default 0), world
    frame: :func:`plan_from_state` from rest (the ZMP starts under the CoM)."""
    if com0 is None:
        raise WalkingError("plan_walk needs com0, the initial CoM (3,) in the world frame [m]")
    c = np.asarray(com0, dtype=float)
    if c.shape != (3,) or not np.all(np.isfinite(c)):
        raise WalkingError(f"com0 must be a finite (3,) position, got shape {c.shape}")
    start = StartState(float(t0), c, np.zeros(3), c[:2].copy(), at_rest=True)
    return plan_from_state(steps, params, start, left, right, dt, soles=soles, method=method)
