"""Step adjustment: where and when the swing foot lands, re-chosen every control cycle by one small QP.

The method is the step timing adaptation of Khadiv et al., "Walking control based on step timing
adaptation" (IEEE T-RO 2020), as machines-in-motion/reactive_planners implements it in
``dcm_vrp_planner.cpp``; this is a re-derivation, not a port.

Model: the linear inverted pendulum of natural frequency ``omega`` [1/s]. During a swing the ZMP stays
at the stance foot's point ``u0``, so the DCM (``xi = c + c' / omega``) runs away from it as
``xi(t) = u0 + (xi_now - u0) exp(omega (t - t_now))``, with ``t`` the time since lift-off. At
touchdown ``T`` the next footstep's point ``u`` and the DCM offset ``b = xi(T) - u`` satisfy, with
``tau = exp(omega T)``, the linear equality

    ``u + b - tau (xi_now - u0) exp(-omega t_now) = u0``.

Writing it in ``tau`` instead of ``T`` makes it linear, so the step's place and time come from a QP
in ``x = [u_x, u_y, tau, b_x, b_y]``: a weighted distance to the plan's nominal values, the bounds
on the step's length, width and duration, and the equality. The offset ``b`` has no bound, so the
QP is always feasible; a large ``|b - b_nom|`` (reported) says the bounds could not absorb the push.
daqp solves it (five bounds, two equality rows; about 0.1 ms a call with the checks, in Python).

Frames: the world frame has z up (only x, y are used here). The stance frame has its origin at
``u0``, x along the stance foot's heading (yaw) and y to the robot's left; the QP lives there, so
the bounds read "forward" and "towards the swing side" whatever the heading. Inputs and outputs are
in the world frame. Units SI: metres, seconds, radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import IcubkinError
from ..options import real_array
from .params import WalkingError

__all__ = [
    "StepBounds",
    "StepWeights",
    "StepAdjustment",
    "StepAdjuster",
    "nominal_offset",
    "double_support_coupling",
]

_BIG = 1e30  # daqp's infinity (DAQP_INF)
_EQUALITY = 5  # daqp's sense of a row that is active and immutable: an equality
_SIDES = {"l": 1.0, "r": -1.0}  # the swing foot's side as the sign of its stance-frame y


def _pair(value, what: str, positive_min: bool = False) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise WalkingError(f"{what} must be a (min, max) pair of numbers, got {value!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise WalkingError(f"{what} must be finite, got {value!r}")
    if lo > hi:
        raise WalkingError(f"{what} must be ordered (min <= max), got {value!r}")
    if positive_min and lo <= 0.0:
        raise WalkingError(f"{what} must have min > 0, got {value!r}")
    return lo, hi


def _scalar(value, what: str, sign: str = "") -> float:
    """``value`` as a finite float; ``sign`` "> 0" or ">= 0" asks for that too."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise WalkingError(f"{what} must be a real number, got {value!r}") from None
    if not math.isfinite(v) or (sign == "> 0" and v <= 0.0) or (sign == ">= 0" and v < 0.0):
        raise WalkingError(f"{what} must be finite{' and ' + sign if sign else ''}, got {value!r}")
    return v


def _point(value, what: str) -> np.ndarray:
    try:
        a = real_array(value, what)
    except IcubkinError as exc:  # None, strings, ragged nestings: one exception type for every bad input
        raise WalkingError(str(exc)) from None
    if a.shape != (2,):
        raise WalkingError(f"{what} must be a (2,) world-frame (x, y) [m], got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise WalkingError(f"{what} must be finite, got {a}")
    return a


def _side(value) -> float:
    if not isinstance(value, str) or value not in _SIDES:
        raise WalkingError(f"swing_side must be 'l' or 'r', got {value!r}")
    return _SIDES[value]


@dataclass(frozen=True)
class StepBounds:
    """Where and when the next step may land, in the stance frame (see the module docstring).

    - ``length`` [m]: (min, max) of the next ZMP point's x, forward of the stance's (min may be < 0);
    - ``width`` [m]: (min, max) of its lateral distance from the stance's, towards the swing side
      (min > 0: the feet never cross);
    - ``duration`` [s]: (min, max) of the swing, lift-off to touchdown (min > 0).
    """

    length: tuple[float, float]
    width: tuple[float, float]
    duration: tuple[float, float]

    def __post_init__(self):
        object.__setattr__(self, "length", _pair(self.length, "StepBounds.length"))
        object.__setattr__(self, "width", _pair(self.width, "StepBounds.width", positive_min=True))
        object.__setattr__(self, "duration", _pair(self.duration, "StepBounds.duration", positive_min=True))


@dataclass(frozen=True)
class StepWeights:
    """The QP's weights (each > 0) on the distance to the nominal: the step's point (per metre^2), its
    timing ``tau = exp(omega T)`` (dimensionless) and the DCM offset (per metre^2). The defaults are
    reactive_planners': the offset is the cheapest to keep, the point the cheapest to move."""

    position: float = 1.0
    timing: float = 5.0
    offset: float = 100.0

    def __post_init__(self):
        for name in ("position", "timing", "offset"):
            object.__setattr__(self, name, _scalar(getattr(self, name), f"StepWeights.{name}", "> 0"))


@dataclass(frozen=True)
class StepAdjustment:
    """One cycle's answer, world frame, SI units.

    - ``point`` (2,) [m]: the next footstep's ZMP point; ``duration`` [s]: the swing's new total
      duration from lift-off; ``offset`` (2,) [m]: the DCM offset at touchdown, ``xi(T) - point``;
    - ``shift`` (2,) [m]: ``point - nominal_point``; ``retime`` [s]: ``duration - nominal_duration``;
    - ``offset_error`` [m]: ``|offset - nominal_offset|``, large when the bounds stopped the step short;
    - ``at_bound``: the bounds the answer touches, of "length", "width", "duration";
    - ``success``; ``reason``: "" on success, else why; a failed answer is the nominal step (point,
      duration and offset as given, shift and retime zero).
    """

    point: np.ndarray
    duration: float
    offset: np.ndarray
    shift: np.ndarray
    retime: float
    offset_error: float
    at_bound: tuple[str, ...]
    success: bool
    reason: str

    def moved(self, distance: float = 1e-6, time: float = 1e-6) -> bool:
        """Whether the point moved more than ``distance`` [m] or the duration more than ``time`` [s]."""
        return bool(np.linalg.norm(self.shift) > distance or abs(self.retime) > time)


def nominal_offset(omega: float, length: float, width: float, duration: float, swing_side: str) -> np.ndarray:
    """The DCM offset (2,) [m] at touchdown of a periodic gait, in the stance frame.

    Steps of ``length`` [m] forward and ``width`` [m] sideways (alternating sides), each swing
    ``duration`` [s] with no double support, ``swing_side`` 'l' or 'r' the swing foot of this step.
    Periodicity asks the DCM at this touchdown, relative to the new foot, to be the previous
    touchdown's offset mirrored in y: ``(l + b_x, s w + b_y) = tau (b_x, -b_y)`` with
    ``tau = exp(omega T)`` and ``s`` +1 for a left swing, -1 for a right one, so
    ``b = (l / (tau - 1), -s w / (tau + 1))``: the lateral offset points back towards the stance side.
    Rotate it by the stance yaw for the world frame.
    """
    s = _side(swing_side)
    wT = _scalar(omega, "omega", "> 0") * _scalar(duration, "duration", "> 0")
    if wT > 700.0:
        raise WalkingError(f"omega * duration = {wT:.4g}: exp(omega T) overflows (duration in seconds?)")
    tau = math.exp(wT)
    length, width = _scalar(length, "length"), _scalar(width, "width")
    return np.array([length / (tau - 1.0), -s * width / (tau + 1.0)])


def _daqp(H: np.ndarray, f: np.ndarray, lb: np.ndarray, ub: np.ndarray, E: np.ndarray, e: np.ndarray):
    """``(x, ok, message)`` of min ``1/2 x^T H x + f^T x``, ``lb <= x <= ub``, ``E x = e`` (daqp directly)."""
    import daqp

    up = np.concatenate([np.minimum(ub, _BIG), e])
    low = np.concatenate([np.maximum(lb, -_BIG), e])
    sense = np.concatenate([np.zeros(len(f), dtype=np.int32), np.full(len(E), _EQUALITY, dtype=np.int32)])
    x, _, flag, _ = daqp.solve(H, f, np.ascontiguousarray(E), up, low, sense)
    return np.asarray(x, dtype=float), flag in (1, 2), f"daqp exit flag {flag}"


class StepAdjuster:
    """The step adjustment QP (module docstring) for a pendulum of ``omega`` [1/s].

    Args:
        omega: the LIPM's natural frequency ``sqrt(g / h)`` [1/s].
        bounds: the step's :class:`StepBounds` (the robot's).
        weights: the QP's :class:`StepWeights`.
        margin: the least time [s] left before touchdown (e.g. one control period): the touchdown is
            never asked for earlier than ``elapsed + margin``.
        coupling: ``f`` >= 0, how the nominal offset follows the landing: a walk whose ZMP, after
            touchdown, travels from the stance point to the landing's over a double support has
            ``b_nom(u) = b_nom - f (u - u_nom)`` (:func:`double_support_coupling`); 0: a point foot's
            instant switch (Khadiv's model).

    Holds no state that :meth:`solve` changes: one instance may serve many threads.
    """

    def __init__(
        self,
        omega: float,
        bounds: StepBounds,
        weights: StepWeights | None = None,
        margin: float = 0.01,
        coupling: float = 0.0,
    ):
        if not isinstance(bounds, StepBounds):
            raise WalkingError(f"bounds must be a StepBounds, got {bounds!r}")
        weights = StepWeights() if weights is None else weights
        if not isinstance(weights, StepWeights):
            raise WalkingError(f"weights must be a StepWeights, got {weights!r}")
        self.omega = _scalar(omega, "omega", "> 0")
        self.bounds = bounds
        self.weights = weights
        self.margin = _scalar(margin, "margin", ">= 0")
        self.coupling = _scalar(coupling, "coupling", ">= 0")
        if self.omega * bounds.duration[1] > 700.0:
            raise WalkingError(
                f"omega * the longest swing = {self.omega * bounds.duration[1]:.4g}: exp(omega T) overflows"
            )

    def solve(
        self,
        *,
        elapsed: float,
        dcm,
        stance_point,
        stance_yaw: float,
        swing_side: str,
        nominal_point,
        nominal_duration: float,
        nominal_offset,
    ) -> StepAdjustment:
        """The next footstep's point, the swing's duration and the DCM offset at touchdown.

        Args:
            elapsed: time since lift-off [s], in [0, the duration bound's max].
            dcm: (2,) world [m], the measured DCM.
            stance_point: (2,) world [m], the stance foot's ZMP point ``u0``.
            stance_yaw: [rad] the stance foot's heading (the stance frame's x).
            swing_side: 'l' or 'r', the swing foot.
            nominal_point: (2,) world [m], the plan's next ZMP point.
            nominal_duration: [s] the plan's swing duration from lift-off (> 0; its timing target is
                clipped into the duration bound: outside, it would only pull the timing to the bound).
            nominal_offset: (2,) world [m], the plan's DCM offset at touchdown (``xi_plan(T) - nominal_point``).

        A failed solve returns the nominal step with ``success=False`` and the reason.
        """
        w, (t_min, t_max) = self.omega, self.bounds.duration
        t_now = _scalar(elapsed, "elapsed (the time since lift-off)", ">= 0")
        if t_now > t_max:
            raise WalkingError(f"elapsed = {t_now} s is beyond the longest swing ({t_max} s, StepBounds.duration)")
        xi, u0 = _point(dcm, "dcm"), _point(stance_point, "stance_point")
        u_nom, b_nom = _point(nominal_point, "nominal_point"), _point(nominal_offset, "nominal_offset")
        yaw, s = _scalar(stance_yaw, "stance_yaw"), _side(swing_side)
        T_nom = _scalar(nominal_duration, "nominal_duration", "> 0")
        c, sn = math.cos(yaw), math.sin(yaw)
        R = np.array([[c, -sn], [sn, c]])  # stance frame -> world
        d = R.T @ (xi - u0) * math.exp(-w * t_now)  # the DCM's stance-frame divergence, back at lift-off
        tau_hi = math.exp(w * t_max)
        tau_lo = min(math.exp(w * max(t_min, t_now + self.margin)), tau_hi)
        lo_w, hi_w = self.bounds.width
        lb = np.array([self.bounds.length[0], lo_w if s > 0 else -hi_w, tau_lo, -_BIG, -_BIG])
        ub = np.array([self.bounds.length[1], hi_w if s > 0 else -lo_w, tau_hi, _BIG, _BIG])
        # a timing target outside the bounds only pulls tau to its bound: clipped, it cannot overflow
        tau_nom = math.exp(w * min(max(T_nom, t_min), t_max))
        nom = np.concatenate([R.T @ (u_nom - u0), [tau_nom], R.T @ b_nom])
        wv = np.array([getattr(self.weights, n) for n in ("position", "position", "timing", "offset", "offset")])
        # the offset's target moves with the landing: the cost on b - b_nom + f (u - u_nom)
        f = self.coupling
        C = np.eye(5)
        C[3, 0] = C[4, 1] = f
        target = nom.copy()
        target[3:] += f * nom[:2]
        H = C.T @ np.diag(wv) @ C
        E = np.array([[1.0, 0.0, -d[0], 1.0, 0.0], [0.0, 1.0, -d[1], 0.0, 1.0]])
        x, ok, msg = _daqp(H, -(C.T @ (wv * target)), lb, ub, E, np.zeros(2))
        if not ok or not np.all(np.isfinite(x)):
            return StepAdjustment(
                point=_frozen(u_nom),
                duration=T_nom,
                offset=_frozen(b_nom),
                shift=_frozen(np.zeros(2)),
                retime=0.0,
                offset_error=0.0,
                at_bound=(),
                success=False,
                reason=f"the step adjustment QP failed ({msg}); the nominal step is kept",
            )
        u = np.clip(x[:2], lb[:2], ub[:2])
        tau = float(np.clip(x[2], tau_lo, tau_hi))
        b = tau * d - u  # the equality, exact on the clipped point and timing
        T = math.log(tau) / w
        at_bound = tuple(
            name
            for i, (name, v) in enumerate(zip(("length", "width", "duration"), (u[0], u[1], tau)))
            if min(v - lb[i], ub[i] - v) <= 1e-9 * max(1.0, abs(ub[i]))
        )
        point, offset = u0 + R @ u, R @ b
        wanted = b_nom - f * (point - u_nom)  # the offset the walk after this landing needs
        return StepAdjustment(
            point=_frozen(point),
            duration=T,
            offset=_frozen(offset),
            shift=_frozen(point - u_nom),
            retime=T - T_nom,
            offset_error=float(np.linalg.norm(offset - wanted)),
            at_bound=at_bound,
            success=True,
            reason="",
        )


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def double_support_coupling(omega: float, duration: float) -> float:
    """``f`` of :class:`StepAdjuster` for a double support of ``duration`` [s] whose ZMP moves from the
    stance point to the landing's along a minimum-jerk profile (the walking pattern's): the DCM
    offset at touchdown, relative to the landing, is ``f (u0 - u)`` more, with
    ``f = int_0^1 w e^(-w x) (1 - s(x)) dx``, ``w = omega duration``, ``s`` the minimum-jerk phase."""
    w = _scalar(omega, "omega", "> 0") * _scalar(duration, "duration", ">= 0")
    x = np.linspace(0.0, 1.0, 2001)
    mj = x**3 * (10.0 - 15.0 * x + 6.0 * x * x)
    y = w * np.exp(-w * x) * (1.0 - mj)
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(x)))
