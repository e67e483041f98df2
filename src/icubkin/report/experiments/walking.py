"""Gait stability in motion: the official iCub walking in MuJoCo (``icubkin walk``, :mod:`icubkin.experiments.walk`).

The full report walks the issue's 10 steps of 0.1 m and 0.9 s, then the fastest setting found in
docs/walking.md (0.2 m steps of 0.8 s), both measured here from MuJoCo's state and contact forces
(:mod:`icubkin.experiments.walk_summary`), beside the iCub's published walking speeds; a quick
report walks 2 steps and skips the fast walk. Without MuJoCo or ``icub-models`` the section says so.
World frame of the floating-base tree (z up, floor z = 0, the robot faces -x), metres, seconds.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from ... import sim as mujoco_sim
from ..common import Experiment, Results, Settings
from ..document import Block, Bullets, Figure, Heading, Para, Table
from ..formatting import mm
from ..progress import Progress
from .gait import not_run

__all__ = ["EXPERIMENT", "FASTEST", "PUBLISHED_SPEEDS", "WalkingExperiment"]

#: The fastest step (length [m], duration [s]) that walked 10 steps in docs/walking.md's speed table.
FASTEST = (0.2, 0.8)
#: The iCub's published walking speeds [m/s] with walking-controllers, as the issue cites them.
PUBLISHED_SPEEDS = (0.28, 0.41)


@dataclass(frozen=True)
class WalkingExperiment:
    """``summary``: the nominal walk's summary (:mod:`icubkin.experiments.walk_summary`); ``fast``: the
    fastest setting's (empty in a quick report); ``run`` the nominal :class:`~icubkin.experiments.walk.WalkRun`."""

    available: bool
    reason: str = ""
    setting: str = ""
    summary: dict = field(default_factory=dict)
    fast: dict = field(default_factory=dict)
    run: object = field(default=None, repr=False)


def run(settings: Settings, res: Results, bar: Progress) -> WalkingExperiment:
    with bar.stage("walking in MuJoCo (10 steps, then the fastest found)", 2):
        try:
            mujoco_sim.import_mujoco()  # through the package: what a test stubs to play "MuJoCo missing"
            from ...experiments.walk import WalkExperiment, WalkSettings

            nominal = WalkSettings(steps=2) if settings.quick else WalkSettings()
            exp = WalkExperiment(nominal)
            plant = exp.plant()
        except Exception as exc:  # noqa: BLE001 (MuJoCo or icub-models missing: the section says so)
            return WalkingExperiment(False, str(exc).splitlines()[0] if str(exc) else type(exc).__name__)
        log = exp.run(plant)
        summary = exp.summary(log)
        bar()
        fast: dict = {}
        if not settings.quick:
            fast_exp = WalkExperiment(replace(nominal, step_length=FASTEST[0], step_duration=FASTEST[1]))
            fast = fast_exp.summary(fast_exp.run())
        bar()
        return WalkingExperiment(True, "", "quick (2 steps)" if settings.quick else "full", summary, fast, log)


def fig_walk(res: Results):
    from ...experiments.walk_files import plot_walk

    return plot_walk(res.walking.run, res.walking.summary)


def drawn(res: Results) -> tuple[str, ...]:
    x = getattr(res, "walking", None)
    return ("walk",) if x is not None and x.available else ()


_WORDS = {
    "fell": "fell",
    "steps_completed": "steps completed",
    "mean_speed_m_s": "mean speed, first lift-off to last touch-down",
    "min_zmp_margin_m": "least ZMP margin inside the support polygon (1 ms samples)",
    "max_foot_slip_m": "largest foot slip within a contact",
    "control_step_median_ms": "control step (planner + IK), median",
    "wall_s": "wall time of the run",
}


def _value(key: str, v) -> str:
    if key == "fell":
        return "no" if v is False else "**yes**"
    if key.endswith("_m"):
        return f"{v * 1e3:.1f} mm"
    if key == "mean_speed_m_s":
        return f"{v:.3f} m/s"
    if key.endswith("_ms"):
        return f"{v:.2f} ms"
    if key.endswith("_s"):
        return f"{v:.1f} s"
    return str(v)


def _goal_rows(s: dict) -> list[list[str]]:
    rows = []
    for key, g in s["goals"].items():
        b = g["bound"]
        sign = {"==": "", ">=": "≥ ", "<=": "≤ ", "<": "< "}[g["op"]]
        goal = _value(key, b) if sign else ("no" if b is False else str(b))
        verdict = "met" if g["passed"] else "**missed**"
        rows.append([_WORDS.get(key, key), _value(key, g["value"]), sign + goal, verdict])
    return rows


def _fast_line(f: dict) -> str:
    if not f:
        return "The quick report skips the fast walk (icubkin walk --step-length 0.2 --step-duration 0.8)."
    speed = f["mean_speed_m_s"]
    return (
        f"The fastest setting found (docs/walking.md), {FASTEST[0]:g} m steps of {FASTEST[1]:g} s: "
        f"{f['steps_completed']} of {f['steps_planned']} steps, " + ("**fell**" if f["fell"] else "no fall") + ", "
        f"{speed:.3f} m/s, {PUBLISHED_SPEEDS[0] - speed:.2f}-{PUBLISHED_SPEEDS[1] - speed:.2f} m/s short of the "
        f"published speeds; least ZMP margin {f['min_zmp_margin_m'] * 1e3:.1f} mm (its soles rock on their edges)."
    )


def section(res: Results) -> list[Block]:
    head: list[Block] = [Heading(2, "Walking: the iCub in MuJoCo", "walking")]
    x = getattr(res, "walking", None)
    if x is None or not x.available:
        return head + not_run(x)
    s = x.summary
    w = s["walk"]
    blocks: list[Block] = [
        Para(
            "The same official iCub walks on its two sole boxes alone. icubkin.walking plans the footsteps, the CoM by "
            "the divergent component of motion of the linear inverted pendulum (the iCub's walking-controllers, after "
            "Englsberger et al. 2015) and minimum-jerk swing feet; at 100 Hz the whole-body IK tracks the plan (both "
            "soles as hard constraints, the CoM, the pelvis and the chest upright, a posture) and its joints feed the "
            "position servos. The controller knows the robot only through its sensors (leg odometry: the head "
            "IMU, the encoders and the feet's F/T sensors); a DCM stabilizer moves the CoM target, the ankles "
            "yield to the measured centres of pressure (damping control) and a push the ankles cannot take "
            "moves the swing foot's landing (step adjustment). "
            f"This run ({x.setting}): {w['steps']} steps of {w['step_length_m']:g} m and {w['step_duration_s']:g} s, "
            f"{w['width_m']:g} m wide, {s['simulated_s']:.1f} s simulated."
        ),
        Table(
            ["measured in MuJoCo", "value", "goal", ""],
            _goal_rows(s),
            "The ZMP is the centre of pressure of the sole contact forces, every 1 ms; the distance is the base's "
            "travel along the walking direction.",
        ),
        Bullets(
            [
                f"Travelled {s['distance_m']:.3f} m; the CoM stayed {mm(s['com_tracking_rms_m'])} RMS from the plan's; "
                f"joint speeds below {s['max_joint_speed_rad_s']:.2f} rad/s; torques at most "
                f"{100 * s['max_torque_fraction']:.0f} % of their limits; the planned ZMP kept "
                f"{mm(s['planned_min_zmp_margin_m'])} inside the planned polygon.",
                "Published iCub walking speeds (walking-controllers on the real robot, as the issue cites them): "
                f"{PUBLISHED_SPEEDS[0]:g}-{PUBLISHED_SPEEDS[1]:g} m/s.",
            ]
            + [_fast_line(x.fast)]
        ),
        Para(
            "What it depends on (docs/walking.md has the tables): without the stabilizer the walk falls; the robot "
            "first widens its stance to the plan's 0.16 m (from the standing pose's 0.14 m the first stance hip's "
            "roll servo saturated and the ZMP came within 1.7 mm of the sole's edge); the least margin is then set by "
            "the lift-off transients, when the stance leg takes the swing leg's weight and the DCM stabilizer answers "
            "the structure's 10 Hz vibration: one change at a time around these settings (the initial double "
            "support, the servo damping, the step length), 9 of 18 variants dip below 10 mm for 1-2 ms at a lift-off.",
            "finding",
        ),
        Figure("walk", "The walk from above with the planned and measured ZMP, the CoM against the plan, the forces."),
    ]
    return head + blocks


def environment(res: Results) -> dict[str, str]:
    x = getattr(res, "walking", None)
    return {} if x is None or x.available else {"walking": f"not run ({x.reason})"}


EXPERIMENT = Experiment(
    "walking",
    section,
    run,
    anchor="walking",
    figures={"walk": fig_walk},
    drawn=drawn,
    environment=environment,
)
