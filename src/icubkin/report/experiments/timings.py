"""The last section: how long each stage took [s] and the environment it ran in (versions, machine).

A section without an experiment of its own: it reads the run's timings and
environment (:attr:`icubkin.report.common.Results.timings`, ``meta``).
"""

from __future__ import annotations

from ..common import Experiment, Results
from ..document import Block, Heading, Para, Table

__all__ = ["EXPERIMENT"]


def section(res: Results) -> list[Block]:
    rows = [[k, f"{v:.1f} s"] for k, v in res.timings.items()]
    m = res.meta
    return [
        Heading(2, "Run time and environment", "timings"),
        Table(["stage", "wall time"], rows),
        Para(
            ", ".join(f"{k} {v}" for k, v in m.items()) + ". Numba kernels compile on the first run "
            "(cached afterwards), which adds to the first run's time."
        ),
    ]


EXPERIMENT = Experiment("timings", section, anchor="timings")
