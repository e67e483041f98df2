"""``icubkin reproduce``: rerun the seed's chapter 6 and write the report (one HTML page + Markdown).

:func:`run_all` runs every experiment of
:data:`icubkin.report.experiments.REGISTRY`, in order (with a progress bar on
stderr); :func:`reproduce` renders them with :mod:`icubkin.report.render` into
``DIR/index.html`` (self-contained: the figures are embedded as base64 PNG),
``DIR/report.md`` and ``DIR/figures/*.png``, and returns the path of the page.
The circle in simulation (:mod:`icubkin.report.experiments.sim_circle`) needs
MuJoCo (``icubkin[sim]``); without it that section says so and the rest of the
report is unchanged.
"""

from __future__ import annotations

import platform
import time
from pathlib import Path

import numpy as np

from ..errors import IcubkinError
from .common import Results, Settings
from .experiments import REGISTRY
from .progress import Progress

__all__ = ["Results", "Settings", "run_all", "reproduce"]


def _meta() -> dict[str, str]:
    import matplotlib
    import numba

    from .. import __version__

    return {
        "icubkin": __version__,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": numba.__version__,
        "matplotlib": matplotlib.__version__,
        "machine": f"{platform.system()} {platform.machine()}",
        "started": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
    }


def run_all(settings: Settings | None = None, progress: Progress | None = None) -> Results:
    """Run every experiment of the registry at ``settings`` (default: the full reproduction)."""
    s = Settings() if settings is None else settings
    bar = Progress(enabled=False) if progress is None else progress
    meta = _meta()
    started = meta.pop("started")  # stays last, after what the experiments add
    res = Results(s, meta=meta)
    for e in REGISTRY:
        if e.run is not None:
            res.experiments[e.name] = e.run(s, res, bar)
    for e in REGISTRY:
        meta.update(e.environment(res))
    meta["started"] = started
    res.timings.update(bar.timings)
    return res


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
    results = run_all(Settings.quick_settings() if quick else Settings(), bar)
    results.timings["experiments, total"] = time.perf_counter() - t0
    return write_report(results, out, progress=bar)
