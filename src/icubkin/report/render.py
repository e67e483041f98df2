"""Turn the results of :mod:`icubkin.report.reproduce` into figures, one HTML page and a Markdown file.

The page is every experiment's section of
:data:`icubkin.report.experiments.REGISTRY`, in order (:func:`build_document`);
the figures are theirs too (:func:`make_figures`): :data:`FIGURES` on every
run, and the optional ones (:data:`OPTIONAL_FIGURES`, the MuJoCo section's)
where their experiment could run. :mod:`.document` holds the blocks and the
HTML and Markdown writers, :mod:`.formatting` how numbers are written; this
module re-exports their public names (``render.mm``, ``render.Heading``, ...).
"""

from __future__ import annotations

import time
from pathlib import Path

from .common import Results
from .document import Block, Bullets, Figure, Heading, Para, Pre, Table, to_html, to_markdown
from .experiments import REGISTRY
from .formatting import CHECK, CROSS, FRAME, mm, pct, rad
from .plotting import COLORS, STYLE

__all__ = [
    "COLORS",
    "Heading",
    "Para",
    "Table",
    "Figure",
    "Pre",
    "Bullets",
    "build_document",
    "make_figures",
    "figure_names",
    "to_html",
    "to_markdown",
    "write_report",
    "SECTIONS",
    "FIGURES",
    "OPTIONAL_FIGURES",
    "FRAME",
    "CHECK",
    "CROSS",
    "mm",
    "rad",
    "pct",
]

#: The page's level-2 anchors, in order (the tests check each is on the page).
SECTIONS = tuple(e.anchor for e in REGISTRY if e.anchor)
#: The figures every run draws (files figures/<name>.png), in order.
FIGURES = tuple(n for e in REGISTRY if e.drawn is None for n in e.figures)
#: The figures drawn only where their experiment could run (the MuJoCo section's; ``sim_frame`` where OpenGL rendered).
OPTIONAL_FIGURES = tuple(n for e in REGISTRY if e.drawn is not None for n in e.figures)

TITLE = "A kinematic model for the iCub (2009): chapter 6 reproduced"


def figure_names(res: Results) -> tuple[str, ...]:
    """The figures of this run: :data:`FIGURES`, then the optional ones it drew."""
    drawn = {n for e in REGISTRY if e.drawn is not None for n in e.drawn(res)}
    return FIGURES + tuple(n for n in OPTIONAL_FIGURES if n in drawn)


def build_document(res: Results, figure_seconds: float | None = None) -> list[Block]:
    """Every block of the report, in order (figures without their PNG bytes); ``figure_seconds``: a timing row."""
    if figure_seconds is not None:
        res = res.with_timing("figures", figure_seconds)
    blocks: list[Block] = [Heading(1, TITLE)]
    for e in REGISTRY:
        blocks += e.section(res)
    return blocks


def make_figures(res: Results, figdir: Path, progress=None, dpi: int = 110) -> dict[str, bytes]:
    """Draw every figure of the run into ``figdir/<name>.png``; returns {name: png bytes}."""
    import matplotlib

    from ..viz import save_figure

    makers = {n: f for e in REGISTRY for n, f in e.figures.items()}
    figdir = Path(figdir)
    figdir.mkdir(parents=True, exist_ok=True)
    out = {}
    with matplotlib.rc_context(STYLE):
        for name in figure_names(res):
            fig = makers[name](res)
            path = save_figure(fig, figdir / f"{name}.png", dpi=dpi)
            out[name] = path.read_bytes()
            fig.clear()
            if progress is not None:
                progress.advance()
    return out


def write_report(res: Results, out, progress=None) -> Path:
    """Draw the figures and write ``out/index.html``, ``out/report.md``; returns the page's path."""
    out = Path(out)
    if progress is not None:
        progress.start("figures and the page", len(figure_names(res)) + 1)
    t0 = time.perf_counter()
    pngs = make_figures(res, out / "figures", progress)
    fig_s = time.perf_counter() - t0
    blocks = build_document(res, fig_s)
    missing = [b.name for b in blocks if isinstance(b, Figure) and b.name not in pngs]
    if missing:  # pragma: no cover - a programming error
        raise RuntimeError(f"figures referenced but not drawn: {missing}")
    page = out / "index.html"
    page.write_text(to_html(blocks, pngs), encoding="utf-8")
    (out / "report.md").write_text(to_markdown(blocks), encoding="utf-8")
    if progress is not None:
        progress.advance()
        progress.done()
    return page.resolve()
