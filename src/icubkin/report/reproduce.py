"""``icubkin reproduce``: rerun the seed's chapter 6 and write the report (one HTML page + Markdown).

:func:`run_all` runs every experiment of :mod:`icubkin.report.experiments`
(with a progress bar on stderr); :func:`reproduce` renders them with
:mod:`icubkin.report.render` into ``DIR/index.html`` (self-contained: the
figures are embedded as base64 PNG), ``DIR/report.md`` and
``DIR/figures/*.png``, and returns the path of the page. The circle in
simulation (:mod:`icubkin.report.sim_circle`) needs MuJoCo (``icubkin[sim]``);
without it that section says so and the rest of the report is unchanged.
"""

from __future__ import annotations

import platform
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import IcubkinError
from . import experiments as E
from .progress import Progress
from .sim_circle import MODELS, SimCircleExperiment, sim_circle

__all__ = ["Results", "run_all", "reproduce"]

#: The joint trajectory sent to the simulated robots: section 6.3.2's default IK, torso frozen, within the limits.
SIM_TRAJECTORY = "default, limits, torso frozen"


@dataclass
class Results:
    """Everything one run produced, plus how it was run (settings, timings, versions)."""

    settings: E.Settings
    fk: E.FkExperiment
    grid: E.ReachGrid
    circle_controller: E.CircleControllerExperiment
    circle_ik: E.CircleIKExperiment
    out_of_reach: E.OutOfReachExperiment
    orientation: E.OrientationExperiment
    torso: E.TorsoExperiment
    tree: E.TreeExperiment
    drawing: E.DrawingExperiment
    timings: dict = field(default_factory=dict)
    meta: dict = field(default_factory=dict)
    simulation: SimCircleExperiment | None = None   # the circle in MuJoCo (None: not run)


def _meta() -> dict:
    import matplotlib
    import numba

    from .. import __version__

    return {"icubkin": __version__, "python": platform.python_version(), "numpy": np.__version__,
            "numba": numba.__version__, "matplotlib": matplotlib.__version__,
            "machine": f"{platform.system()} {platform.machine()}",
            "started": time.strftime("%Y-%m-%d %H:%M:%S %Z")}


def run_all(settings: E.Settings | None = None, progress: Progress | None = None) -> Results:
    """Run every experiment at ``settings`` (default: the full reproduction)."""
    s = E.Settings() if settings is None else settings
    bar = Progress(enabled=False) if progress is None else progress
    meta = _meta()
    n_grid = 2 * 2 * len(E.LAMBDAS) * len(E.ELBOWS) + 2 * len(E.ELBOWS)
    circle = E.seed_circle(n=s.circle_points)
    specs = E.default_controller_specs(s.circle_budgets)

    bar.start("forward kinematics (6.1, 6.2)", 1)
    fk = E.fk_experiment()
    bar.advance()
    bar.done()
    bar.start("reaching a point: the seed's grid (6.3)", n_grid)
    grid = E.reach_grid(max_steps=s.max_steps, tick=bar)
    bar.done()
    bar.start("circle, velocity controller (6.3.1)", len(specs))
    cc = E.circle_controller(circle, specs, tick=bar)
    bar.done()
    bar.start("circle, inverse kinematics (6.3.2)", 6)
    ci = E.circle_ik(circle, tick=bar)
    bar.done()
    bar.start("the circle in MuJoCo (servos, gravity)", len(MODELS) + 1)
    trajectory = ci.by_label(SIM_TRAJECTORY)
    simulation = sim_circle(circle, trajectory.q, trajectory=trajectory.label, move_time=s.sim_move_time,
                            hold_time=s.sim_hold_time, tick=bar)
    bar.done()
    started = meta.pop("started")
    meta["mujoco"] = (f"{simulation.mujoco_version} (OpenGL: {simulation.backend or 'none'})" if simulation.available
                      else "not available")
    meta["started"] = started
    bar.start("a point out of reach (Fig. 6.9)", 5)
    oor = E.out_of_reach(max_steps=s.max_steps, tick=bar)
    bar.done()
    bar.start("future work: another orientation", 5)
    orient = E.orientation_study(circle, tick=bar)
    bar.done()
    bar.start("future work: freeing the torso", len(s.torso_radii))
    torso = E.torso_study(s.torso_radii, n=s.circle_points, tick=bar)
    bar.done()
    bar.start("future work: tree IK, both hands", 4)
    tree = E.tree_study(s.tree_pairs, seed=s.seed, tick=bar)
    bar.done()
    drawing = E.drawing()
    return Results(s, fk, grid, cc, ci, oor, orient, torso, tree, drawing, dict(bar.timings), meta, simulation)


def _prepare(out) -> Path:
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise IcubkinError(f"--out {str(out)!r} exists and is not a directory")
    try:
        (out / "figures").mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise IcubkinError(f"cannot create the output directory {str(out)!r}: {exc.strerror or exc}") from None
    return out


def reproduce(out="report", quick: bool = False, progress: bool | Progress = True) -> Path:
    """Run everything and write ``out/index.html``, ``out/report.md``, ``out/figures/*.png``.

    Args:
        out: the output directory (created).
        quick: small runs (~10x less work; for tests and a first look).
        progress: draw a progress bar on stderr (or a :class:`Progress` to use).

    Returns:
        The path of ``index.html``.
    """
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise IcubkinError("icubkin reproduce needs matplotlib: pip install 'icubkin[report]'") from None
    from .render import write_report

    out = _prepare(out)
    bar = progress if isinstance(progress, Progress) else Progress(enabled=bool(progress))
    t0 = time.perf_counter()
    results = run_all(E.Settings.quick_settings() if quick else E.Settings(), bar)
    results.timings["experiments, total"] = time.perf_counter() - t0
    return write_report(results, out, progress=bar)
