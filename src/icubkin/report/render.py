"""Turn the results of :mod:`icubkin.report.reproduce` into figures, one HTML page and a Markdown file.

The work is split by concept: :mod:`.document` (the blocks and the HTML and
Markdown writers), :mod:`.formatting` (how numbers are written),
:mod:`.figures` (the plots) and :mod:`.sections` (the text and tables). This
module ties them together (:func:`write_report`) and re-exports their public
names, so ``render.build_document``, ``render.make_figures``, ``render.mm``
and the rest work as before. The figures of a run are :func:`figure_names`:
:data:`FIGURES`, and the MuJoCo section's (:data:`SIM_FIGURES`) where it ran.
"""

from __future__ import annotations

from pathlib import Path

from .document import Bullets, Figure, Heading, Para, Pre, Table, to_html, to_markdown
from .figures import COLORS, FIGURES, SIM_FIGURES, figure_names, make_figures
from .formatting import CHECK, CROSS, FRAME, mm, pct, rad
from .sections import SECTIONS, build_document

__all__ = ["COLORS", "Heading", "Para", "Table", "Figure", "Pre", "Bullets", "build_document", "make_figures",
           "figure_names", "to_html", "to_markdown", "write_report", "SECTIONS", "FIGURES", "SIM_FIGURES", "FRAME",
           "CHECK", "CROSS", "mm", "rad", "pct"]


def write_report(res, out, progress=None) -> Path:
    """Draw the figures and write ``out/index.html``, ``out/report.md``; returns the page's path."""
    import time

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
