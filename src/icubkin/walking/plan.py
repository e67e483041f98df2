"""The walking pattern: CoM, ZMP, DCM and both soles, sampled every ``dt`` from a footstep plan.

World frame: z up; the floor is the plane of the initial sole boxes' bottom faces; poses are the
``l_sole`` / ``r_sole`` frames' (4, 4). Units SI.

The method (default ``"dcm"``, the DCM approach of the iCub's walking-controllers, after
Englsberger et al., IEEE T-RO 2015):

1. **ZMP reference** (the DCM planner's virtual repellent point, on the floor): during each swing it
   stays at the stance foot's ZMP point (:attr:`WalkParams.zmp_offset` from its sole frame); in each
   double support it moves to the next stance foot's point along a minimum-jerk profile (a straight
   segment between two points of the double-support polygon, so it never leaves it and keeps at
   least the smaller of the two points' margins). In the initial double support it goes from under
   the initial CoM to the first stance foot; in the final one, to the resting point
   (:attr:`WalkParams.final_offset`).
2. **Rest at both ends**: a CoM at rest has its DCM on it, and a walk that ends at rest has its DCM
   on the final ZMP; the bounded DCM of the reference only meets the first at the start if the
   reference says so. Two ``sin^2`` bumps, one in the initial and one in the final double support,
   with coefficients (2,) solved from a 2x2 linear system per axis, make the DCM start on the
   initial CoM and the CoM end on the final ZMP: the walk starts and ends exactly at rest. The
   initial bump is the familiar ZMP swing *away* from the first stance foot that sets the CoM moving
   towards it.
3. **DCM and CoM** (:mod:`.lipm`): the DCM integrated backward from the end, the CoM forward along
   it, both exactly for the sampled reference; the CoM's velocity ``omega (xi - x)`` and
   acceleration ``omega^2 (x - p)``, so the CoM's cart-table ZMP is the reference.
4. The reference's margin inside the support polygon (the contact boxes of the feet in contact) is
   checked at every sample; a plan that cannot keep :attr:`WalkParams.zmp_margin` raises.

``method="preview"`` drives the same reference through Kajita's ZMP preview control (ICRA 2003)
instead, as a cross-check: the CoM then starts at rest but its cart-table ZMP lags the reference
by a few millimetres, and the walk ends only nearly at rest. The DCM method is the default because
it is the iCub's, closed-form (no gains, no horizon), exact (the planned CoM's ZMP *is* the
checked reference) and exactly at rest at both ends.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum

import numpy as np
from scipy.spatial import ConvexHull

from ..options import choice, positive
from ..wholebody.support import Sole, halfplanes, soles_from_geometry, stability_margin
from .footsteps import SIDES, Footstep, FootstepPlan
from .lipm import com_of_dcm, dcm_of_zmp, preview_control
from .params import WalkingError, WalkParams
from .swing import minimum_jerk, minimum_jerk_rate, swing_poses

__all__ = ["WalkPlan", "plan_walk", "Method", "ICUB_SOLES", "sole_boxes", "contact_polygon", "PHASES"]

#: the sample phases: before the first lift-off, between steps, single support on the left / right
#: sole (the other foot swings), after the last touch-down
PHASES = ("start", "double", "left", "right", "end")

#: The official iCub's sole contact boxes in the sole frames: the URDF's collision boxes of
#: ``l_foot`` / ``r_foot`` (0.16 x 0.072 x 0.001 m) re-expressed in ``l_sole`` / ``r_sole`` (centre
#: 26.5 mm ahead of the sole frame, 5 mm outward, its bottom face 10.5 mm below it).
#: tests/test_walking_plan.py checks them against ``sole_boxes`` of the URDF.
ICUB_SOLES = (
    Sole.box(
        "l_sole",
        (0.16, 0.072, 0.001),
        np.array([[1, 0, 0, 0.0265], [0, 1, 0, 0.005], [0, 0, 1, -0.01], [0, 0, 0, 1.0]]),
    ),
    Sole.box(
        "r_sole",
        (0.16, 0.072, 0.001),
        np.array([[1, 0, 0, 0.0265], [0, 1, 0, -0.005], [0, 0, 1, -0.01], [0, 0, 0, 1.0]]),
    ),
)


class Method(Enum):
    """How the CoM follows the ZMP reference (see the module docstring)."""

    DCM = "dcm"
    PREVIEW = "preview"


def sole_boxes(tree, geometry, links=("l_foot", "r_foot"), frames=("l_sole", "r_sole")) -> tuple[Sole, Sole]:
    """The soles' contact shapes (left, right) expressed in the sole frames ``frames``.

    ``tree``: a floating-base tree with ``fk(q, frame)`` and ``neutral()``; ``geometry``: its URDF's
    geometry (``UrdfModel.geometry``), whose collision boxes of ``links`` are the soles
    (:func:`icubkin.wholebody.soles_from_geometry`). The foot-to-sole transform is fixed, so any q
    gives it.
    """
    shapes = soles_from_geometry(geometry, links)
    q = tree.neutral()
    out = []
    for link, frame in zip(links, frames):
        X = np.linalg.inv(tree.fk(q, frame)) @ tree.fk(q, link)
        out.append(Sole(frame, shapes[link].world_points(X)))
    return out[0], out[1]


@dataclass
class WalkPlan:
    """A walk sampled every ``dt`` [s] (N samples, ``t[0] = 0``), world frame, SI units.

    - ``t`` (N,) [s]; ``com``, ``com_vel``, ``com_acc`` (N, 3) [m, m/s, m/s^2]: the CoM (z constant
      at ``floor + height`` unless :attr:`WalkParams.com_height` changes it during the initial
      double support);
    - ``zmp`` (N, 2) [m]: the planned ZMP, the cart-table ZMP of the planned CoM (for the DCM
      method exactly the reference; for preview control, what the CoM makes of it); ``dcm`` (N, 2)
      [m]: ``com_xy + com_vel_xy / omega``;
    - ``left``, ``right`` (N, 4, 4): the sole frames' poses; ``contact`` (N, 2) bool (left, right):
      the sole on the floor (at lift-off and touch-down instants too);
    - ``phase`` (N,) str, one of :data:`PHASES`; ``support_index`` (N,) int into ``polygons``, the
      distinct support polygons ((k, 2) each, counter-clockwise): :meth:`support`;
    - ``margin`` (N,) [m]: the ZMP's signed distance inside its support polygon;
    - ``omega`` [1/s], ``height`` [m] the LIPM's CoM height above ``floor`` [m] (the floor's z);
    - ``steps`` the :class:`FootstepPlan`, ``soles`` the contact shapes (left, right) in the sole frames,
      ``method`` "dcm" or "preview", ``params``.
    """

    t: np.ndarray
    com: np.ndarray
    com_vel: np.ndarray
    com_acc: np.ndarray
    zmp: np.ndarray
    dcm: np.ndarray
    left: np.ndarray
    right: np.ndarray
    contact: np.ndarray
    phase: np.ndarray
    support_index: np.ndarray
    polygons: list[np.ndarray]
    margin: np.ndarray
    omega: float
    height: float
    floor: float
    dt: float
    steps: FootstepPlan
    soles: tuple[Sole, Sole]
    method: str
    params: WalkParams

    def __len__(self) -> int:
        return len(self.t)

    @property
    def duration(self) -> float:
        """[s] the last sample's time."""
        return float(self.t[-1])

    def support(self, i: int) -> np.ndarray:
        """The support polygon (k, 2) of sample ``i``: hull of the contact boxes of the feet in contact."""
        return self.polygons[int(self.support_index[i])]

    def index(self, t: float) -> int:
        """The sample nearest time ``t`` [s] (clipped to the plan)."""
        return int(np.clip(round(t / self.dt), 0, len(self.t) - 1))

    def sole(self, side: str) -> np.ndarray:
        """The poses (N, 4, 4) of the ``"l"`` or ``"r"`` sole."""
        return self.left if side == "l" else self.right

    @property
    def min_margin(self) -> float:
        """[m] the planned ZMP's least distance inside its support polygon over the plan."""
        return float(self.margin.min())


def _footprints(steps: Sequence[Footstep], left: np.ndarray, right: np.ndarray):
    """Per step: (stance side, stance pose, swing pose before) checked for time order."""
    current = {"l": left, "r": right}
    out = []
    prev_end = 0.0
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


def _zmp_point(pose: np.ndarray, side: str, offset) -> np.ndarray:
    inward = -1.0 if side == "l" else 1.0  # the sole frame's y points left
    return pose[:2, 3] + pose[:2, :2] @ np.array([offset[0], inward * offset[1]])


def contact_polygon(soles: Sequence[Sole], poses: Sequence[np.ndarray]) -> np.ndarray:
    """The support polygon (k, 2), counter-clockwise: the convex hull of the soles' points at ``poses``
    (4, 4), projected on the floor (:func:`icubkin.wholebody.support_polygon`'s definition).

    Computed with Qhull (scipy): ``wholebody.convex_hull``'s monotone chain drops a corner when two
    feet's corners differ in x by one rounding error (two footprints side by side), which the
    planner's footprints do; see docs/walking.md.
    """
    pts = np.concatenate([s.world_points(T)[:, :2] for s, T in zip(soles, poses)])
    return pts[ConvexHull(pts).vertices]


def _polygons_overlap(a: np.ndarray, b: np.ndarray, tol: float = 1e-9) -> bool:
    """Whether two convex polygons (k, 2) overlap by more than ``tol`` (separating axis test)."""
    for P in (a, b):
        N, d = halfplanes(P)
        for n, di in zip(N, d):
            if (np.asarray(a if P is b else b) @ n).min() >= di - tol:
                return False
    return True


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


def plan_walk(
    steps,
    params: WalkParams | None = None,
    com0=None,
    left=None,
    right=None,
    dt: float = 0.01,
    *,
    soles: tuple[Sole, Sole] | None = None,
    method: str | Method = "dcm",
) -> WalkPlan:
    """The walk of the footstep plan ``steps`` (a :class:`FootstepPlan`, or a sequence of
    :class:`Footstep` with ``left``/``right`` given) from the CoM ``com0`` (3,) at rest, world frame.

    ``left``, ``right`` (4, 4): the initial sole poses (default: the plan's); ``dt`` [s] the sample
    period (the tracker's, 0.01 at 100 Hz); ``soles``: the contact shapes (left, right) in the sole
    frames (default :data:`ICUB_SOLES`, the official iCub's boxes); ``method``: "dcm" (default) or
    "preview". The footsteps' own times (lift-off, touch-down) are the walk's timing, the first
    lift-off ending the initial double support; ``params`` gives the rest (final double support, ZMP
    offset and margin, swing height and apex, CoM height). Raises :class:`WalkingError` for
    inconsistent steps or a plan whose ZMP cannot keep :attr:`WalkParams.zmp_margin` inside the
    support polygon.
    """
    p = params if params is not None else WalkParams()
    if not isinstance(p, WalkParams):
        raise WalkingError(f"params must be a WalkParams, got {type(p).__name__}")
    m = choice(Method, method, "walking method")
    dt = positive(dt, "dt")
    if dt > 0.05:
        raise WalkingError(
            f"dt = {dt} s is too coarse for a walk (at most 0.05 s; the iCub's controller runs at 0.01 s)"
        )
    if isinstance(steps, FootstepPlan):
        left = steps.left if left is None else left
        right = steps.right if right is None else right
        plan_steps = steps
    else:
        if left is None or right is None:
            raise WalkingError("plan_walk needs the initial left and right sole poses with a list of footsteps")
        plan_steps = FootstepPlan(np.asarray(left, float), np.asarray(right, float), tuple(steps))
    if len(plan_steps) == 0:
        raise WalkingError("a walk needs one footstep or more")
    for s in plan_steps:
        if not isinstance(s, Footstep):
            raise WalkingError(f"steps must be Footstep objects, got {type(s).__name__}")
    left = np.asarray(left, dtype=float)
    right = np.asarray(right, dtype=float)
    if com0 is None:
        raise WalkingError("plan_walk needs com0, the initial CoM (3,) in the world frame [m]")
    com0 = np.asarray(com0, dtype=float)
    if com0.shape != (3,) or not np.all(np.isfinite(com0)):
        raise WalkingError(f"com0 must be a finite (3,) position, got shape {com0.shape}")
    pair: tuple[Sole, ...] = ICUB_SOLES if soles is None else tuple(soles)
    if len(pair) != 2 or not all(isinstance(s, Sole) for s in pair):
        raise WalkingError("soles must be two Sole shapes (left, right) in the sole frames")
    shape = dict(zip(SIDES, pair))

    seq, final = _footprints(plan_steps, left, right)
    floor = float(min(shape[s].world_points(T)[:, 2].min() for s, T in (("l", left), ("r", right))))
    height = (com0[2] - floor) if p.com_height is None else p.com_height
    if not height > 0.05:
        raise WalkingError(f"the CoM is {com0[2] - floor:.4g} m above the floor: not a standing robot")
    omega = p.omega(height)

    first, last = plan_steps[0], plan_steps[-1]
    if first.t_start < 2 * dt:
        raise WalkingError(f"the first lift-off at {first.t_start:g} s leaves no initial double support (dt = {dt} s)")
    T_end = math.ceil((last.t_end + p.final_double_support) / dt - 1e-9) * dt
    N = int(round(T_end / dt)) + 1
    t = np.arange(N) * dt

    # 1. the ZMP reference: knots at every lift-off and touch-down
    knots, values = [0.0], [com0[:2]]
    for i, (s, (stance, T_st, _)) in enumerate(zip(plan_steps, seq)):
        if i > 0 and s.t_start - knots[-1] < 2 * dt:
            raise WalkingError(
                f"the double support before footstep {i} lasts {s.t_start - knots[-1]:.3g} s: the ZMP needs "
                f"two samples (2 dt = {2 * dt:g} s) or more to move to the next foot"
            )
        point = _zmp_point(T_st, stance, p.zmp_offset)
        knots += [s.t_start, s.t_end]
        values += [point, point]
    other = last.side
    stance_last = "r" if other == "l" else "l"
    a = _zmp_point(final[stance_last], stance_last, p.zmp_offset)
    b = _zmp_point(final[other], other, p.zmp_offset)
    rest = a + p.final_offset * (b - a)
    knots.append(T_end)
    values.append(rest)
    zmp = _piecewise_minjerk(t, np.array(knots), np.array(values))

    # 2. the support polygons and contacts (constant between events)
    contact = np.ones((N, 2), dtype=bool)
    phase = np.full(N, "double", dtype=object)
    eps = 1e-9
    phase[t < first.t_start - eps] = "start"
    phase[t > last.t_end + eps] = "end"
    poses = {"l": np.repeat(left[None], N, axis=0), "r": np.repeat(right[None], N, axis=0)}
    for s in plan_steps:
        swing = (t > s.t_start + eps) & (t < s.t_end - eps)
        contact[swing, SIDES.index(s.side)] = False
        phase[swing] = "left" if s.side == "r" else "right"
        after = t >= s.t_end - eps
        poses[s.side][after] = s.pose
    for s, (_, _, T_before) in zip(plan_steps, seq):
        swing = (t > s.t_start + eps) & (t < s.t_end - eps)
        sw = (t[swing] - s.t_start) / s.duration
        poses[s.side][swing] = swing_poses(T_before, s.pose, sw, p.step_height, p.apex_time)
    polygons, support_index = _supports(t, contact, poses, shape)

    # 3. the CoM along the DCM (or the preview controller)
    if m is Method.DCM:
        zmp = _at_rest(zmp, t, com0[:2], dt, omega, first.t_start, last.t_end, T_end)
        xi = dcm_of_zmp(zmp, dt, omega)
        xy = com_of_dcm(zmp, xi, com0[:2], dt, omega)
        vel_xy = omega * (xi - xy)
        acc_xy = omega**2 * (xy - zmp)
    else:
        res = preview_control(zmp, com0[:2], dt, height, p.gravity)
        xy, vel_xy, acc_xy = res.com, res.com_vel, res.com_acc
        xi = xy + vel_xy / omega
        zmp = res.zmp  # what the CoM does, checked below, not the reference it lags

    margin = _margins(zmp, polygons, support_index)
    worst = int(np.argmin(margin))
    if margin[worst] < p.zmp_margin - 1e-9:
        raise WalkingError(
            f"the planned ZMP comes {margin[worst] * 1e3:.1f} mm inside the support polygon at t = {t[worst]:.2f} s "
            f"({phase[worst]} phase), less than WalkParams.zmp_margin = {p.zmp_margin * 1e3:.1f} mm: "
            "a longer initial/final double support, a smaller zmp_offset or step, or a smaller margin"
        )

    z0, z1 = com0[2], floor + height
    sz = np.clip(t / first.t_start, 0.0, 1.0)
    com = np.column_stack([xy, z0 + (z1 - z0) * minimum_jerk(sz)])
    s_rate = minimum_jerk_rate(sz) / first.t_start
    vz = (z1 - z0) * s_rate
    az = np.gradient(vz, t)
    return WalkPlan(
        t=t,
        com=com,
        com_vel=np.column_stack([vel_xy, vz]),
        com_acc=np.column_stack([acc_xy, az]),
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
    )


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
            if _polygons_overlap(boxes[0], boxes[1]):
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


def _at_rest(zmp, t, x0, dt, omega, t_lift, t_land, T_end) -> np.ndarray:
    """The reference plus the two bumps that start the DCM on ``x0`` and end the CoM on the last ZMP."""
    b1 = _bump(t, 0.0, t_lift)[:, None]
    b2 = _bump(t, t_land, T_end)[:, None]

    def response(r, x_start):
        xi = dcm_of_zmp(r, dt, omega)
        return xi[0], com_of_dcm(r, xi, x_start, dt, omega)[-1]

    xi_b, xN_b = response(zmp, x0)
    xi_1, xN_1 = response(b1, np.zeros(1))
    xi_2, xN_2 = response(b2, np.zeros(1))
    M = np.array([[xi_1[0], xi_2[0]], [xN_1[0], xN_2[0]]])
    rhs = np.vstack([x0 - xi_b, zmp[-1] - xN_b])  # (2, 2): rows = conditions, columns = axes
    c = np.linalg.solve(M, rhs)
    return zmp + b1 * c[0] + b2 * c[1]
