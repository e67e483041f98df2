"""Parallel launches that are safe from any number of Python threads, and numba's threading layer.

Every batch kernel (``parallel=True``) is started through :func:`launch`. Two facts shape it:

- numba's threading layer is one per process, fixed by the first parallel launch. Importing
  icubkin must not choose it for other numba code, so the choice is made in :func:`prepare_parallel`,
  right before icubkin's first batch, and only when nobody chose before (neither
  ``NUMBA_THREADING_LAYER`` in the environment nor ``numba.config.THREADING_LAYER`` set in code).
- numba's ``workqueue`` layer aborts the whole process (``Concurrent access has been detected``)
  when two Python threads launch parallel work at once. ``tbb`` and ``omp`` take concurrent
  launches (numba's "threadsafe" layers); ``tbb`` is also fork-safe.

So icubkin asks for ``tbb`` (numba's own first choice when it can find the library: the pip
``tbb`` wheel installs ``libtbb.so.12`` under ``sys.prefix/lib``, off the loader's path, so it is
loaded here by its full path first). Where TBB cannot be loaded it asks for ``workqueue`` (OpenMP's
spinning workers measured 1.2-2.4x slower and far noisier on a small shared machine;
docs/design.md). Whatever layer ends up running (the caller's choice, or another library's first
launch), launches on a layer that is not thread-safe are serialised by one process-wide lock, so no
caller can abort the process; on a thread-safe layer the lock is skipped after the first launch.
Results do not depend on the mechanism: every kernel computes each configuration independently.
"""

from __future__ import annotations

import ctypes
import importlib.metadata
import os
import threading
from collections.abc import Callable
from typing import Any

import numba

__all__ = ["prepare_parallel", "launch", "layer_is_thread_safe", "DEFAULT_LAYER", "FALLBACK_LAYER"]

DEFAULT_LAYER = "tbb"
FALLBACK_LAYER = "workqueue"
_THREAD_SAFE = frozenset({"tbb", "omp"})
# a library name per platform, as numba's tbbpool module links it
_TBB_NAMES = ("libtbb.so.12", "libtbb.12.dylib", "tbb12.dll")

_prepared = False
_lock = threading.Lock()  # serialises launches until (or unless) the running layer is known thread-safe
_safe = False


def _load_tbb() -> bool:
    """Load the pip ``tbb`` wheel's library by full path (process-wide), so numba's tbbpool finds it."""
    try:
        files = importlib.metadata.files("tbb") or []
    except importlib.metadata.PackageNotFoundError:
        return False
    for f in files:
        if f.name in _TBB_NAMES:
            try:
                lib = ctypes.CDLL(str(f.locate()), mode=ctypes.RTLD_GLOBAL)
                return int(lib.TBB_runtime_interface_version()) >= 12060  # numba's minimum
            except (OSError, AttributeError):
                return False
    return False


def prepare_parallel() -> None:
    """Pick icubkin's threading layer if nobody has chosen one (once per process; see the module)."""
    global _prepared
    if _prepared:
        return
    with _lock:
        if _prepared:
            return
        config = numba.config  # attributes made at run time from the environment: not visible to mypy
        chosen = os.environ.get("NUMBA_THREADING_LAYER") or getattr(config, "THREADING_LAYER", "default")
        if chosen in ("default", "tbb", "safe", "threadsafe", "forksafe"):
            tbb = _load_tbb()  # also for a caller who asked for tbb: the wheel's library is off the path
            if "NUMBA_THREADING_LAYER" not in os.environ and chosen == "default":
                setattr(config, "THREADING_LAYER", DEFAULT_LAYER if tbb else FALLBACK_LAYER)  # noqa: B010
        _prepared = True


def layer_is_thread_safe() -> bool:
    """Whether launches now skip the lock: the running layer is known and takes concurrent launches."""
    return _safe


def launch(kernel: Callable[..., Any], *args: Any) -> Any:
    """Call the parallel ``kernel(*args)`` so that no number of concurrent callers can abort the process."""
    global _safe
    if _safe:
        return kernel(*args)
    prepare_parallel()
    with _lock:
        result = kernel(*args)
        try:
            _safe = numba.threading_layer() in _THREAD_SAFE
        except ValueError:  # no layer launched yet (the kernel ran no parallel region): keep locking
            pass
    return result
