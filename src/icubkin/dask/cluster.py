"""A ``distributed`` client for icubkin's jobs, the numba threads each worker should use, and progress.

- :func:`client`: a ``LocalCluster`` on this machine (as many single-threaded worker processes
  as cores, by default) or an existing cluster by its scheduler's address (``tcp://host:8786``).
- :func:`host_threads`: ``{worker address: numba threads}`` so that the worker processes of one
  host share its cores instead of each starting a thread per core.
- :func:`progress`: futures as they complete, with a tqdm bar on standard error when it is a terminal.
"""

from __future__ import annotations

import logging
import os
import sys
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from typing import Any

from .. import options
from ..errors import ModelError

__all__ = ["client", "cores", "host_threads", "progress", "set_worker_threads"]


def cores() -> int:
    """The CPU cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


@contextmanager
def client(scheduler: str | None = None, workers: int | None = None, *, processes: bool = True) -> Iterator[Any]:
    """A ``distributed.Client``, closed (with its LocalCluster) on exit.

    Args:
        scheduler: an existing scheduler's address (``tcp://host:8786``); None starts a LocalCluster.
        workers: the LocalCluster's number of workers (default: :func:`cores`), one thread each.
        processes: LocalCluster workers as processes (default) or threads of this process.
    """
    from distributed import Client, LocalCluster

    if scheduler is not None:
        if workers is not None:
            raise ModelError("workers sizes a LocalCluster; a running cluster (scheduler address) has its own workers")
        with Client(scheduler, timeout="30s") as c:
            yield c
        return
    n = cores() if workers is None else options.count(workers, "workers")
    if n < 1:
        raise ModelError("workers must be at least 1")
    with (
        LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=processes,
            dashboard_address=":0",
            silence_logs=logging.ERROR,
        ) as cluster,
        Client(cluster) as c,
    ):
        yield c


def _identity() -> tuple[str, int, int]:
    import socket

    return socket.gethostname(), os.getpid(), cores()


def host_threads(c) -> dict[str, int]:
    """``{worker address: numba threads}``: a host's cores divided among its worker processes.

    Workers that are threads of one process count once (their batches take turns, each using the
    process's share); a worker that joins later is not listed (its tasks use 1 thread).
    """
    ident = c.run(_identity)
    procs: dict[str, set[int]] = {}
    for host, pid, _n in ident.values():
        procs.setdefault(host, set()).add(pid)
    return {addr: max(1, n // len(procs[host])) for addr, (host, _pid, n) in ident.items()}


def set_worker_threads(threads: dict[str, int], model) -> int:
    """In a task: give numba this worker's share of threads (from :func:`host_threads`); returns it.

    numba's setting is per calling thread and bounded by ``NUMBA_NUM_THREADS``. Setting it starts
    numba's threads, which fixes the threading layer: a batched FK of ``model`` runs first, so that
    the layer is the one icubkin picks for its own batches (:mod:`icubkin.kernels.threads`).
    """
    import numba
    import numpy as np

    from ..kinematics import fk

    fk(model, model.clip(np.zeros((2, model.nq))))

    try:
        from distributed import get_worker

        n = threads.get(get_worker().address, 1)
    except ValueError:  # not in a worker (a test calling the task directly)
        n = cores()
    limit = int(getattr(numba.config, "NUMBA_NUM_THREADS"))  # noqa: B009 (set at run time: not visible to mypy)
    n = max(1, min(int(n), limit))
    numba.set_num_threads(n)
    return n


def progress(futures: Iterable[Any], total: int, desc: str, *, initial: int = 0) -> Iterator[Any]:
    """Yield ``futures`` as they complete, with a tqdm bar on stderr (hidden when stderr is not a terminal)."""
    from distributed import as_completed
    from tqdm import tqdm

    bar = tqdm(total=total, initial=initial, desc=desc, unit="block", file=sys.stderr, disable=not sys.stderr.isatty())
    try:
        for f in as_completed(futures):
            yield f
            bar.update(1)
    finally:
        bar.close()
