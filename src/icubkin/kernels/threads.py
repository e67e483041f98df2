"""numba's threading layer, chosen when icubkin first runs a parallel kernel, not at import.

numba's threading layer is one per process and is fixed by the first parallel launch. Importing
icubkin must not choose it for other numba code in the process, so the choice is made here, right
before icubkin's first batch, and only when nobody chose before: neither ``NUMBA_THREADING_LAYER``
in the environment nor ``numba.config.THREADING_LAYER`` set by the caller. Then icubkin asks for
``workqueue``: on a small shared machine OpenMP's spinning workers measured 1.2-2.4x slower and
far noisier (docs/design.md). If other numba code already launched parallel work, its layer stays
and the setting has no effect. ``workqueue`` does not take parallel launches from several Python
threads at once: set ``NUMBA_THREADING_LAYER=omp`` (or ``tbb``) for that (issue 11 revisits this).
"""

from __future__ import annotations

import os

import numba

__all__ = ["prepare_parallel", "DEFAULT_LAYER"]

DEFAULT_LAYER = "workqueue"
_prepared = False


def prepare_parallel() -> None:
    """Pick icubkin's default threading layer if nobody has chosen one (once per process)."""
    global _prepared
    if _prepared:
        return
    _prepared = True
    config = numba.config  # attributes created at run time from the environment: not visible to mypy
    if "NUMBA_THREADING_LAYER" not in os.environ and getattr(config, "THREADING_LAYER", "default") == "default":
        setattr(config, "THREADING_LAYER", DEFAULT_LAYER)  # noqa: B010
