"""A tiny progress bar for the terminal (stderr), no dependency.

On a terminal the bar redraws itself on one line (``\\r``); elsewhere (a pipe,
a log file, pytest's capture) each stage prints one line when it starts and
one when it ends, so logs stay readable.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager


class Progress:
    """Stages of work, each with a number of units, drawn as ``[#####.....] 12/40 stage``.

    Usage::

        bar = Progress()
        bar.start("reaching grid", total=64)
        for ...:
            bar.advance()
        bar.done()

    ``Progress(enabled=False)`` draws nothing; :meth:`advance` is cheap.
    """

    def __init__(self, stream=None, enabled: bool = True, width: int = 28):
        self.stream = sys.stderr if stream is None else stream
        self.enabled = enabled
        self.width = width
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.name = ""
        self.total = 0
        self.count = 0
        self._t0 = 0.0
        self._last = 0.0
        self.timings: dict[str, float] = {}

    def start(self, name: str, total: int = 1) -> None:
        self.name, self.total, self.count = name, max(int(total), 1), 0
        self._t0 = self._last = time.perf_counter()
        if self.enabled and not self.tty:
            print(f"icubkin reproduce: {name} ...", file=self.stream, flush=True)
        self._draw(force=True)

    def advance(self, n: int = 1) -> None:
        self.count = min(self.count + n, self.total)
        self._draw()

    def done(self) -> float:
        """End the stage; returns (and records) its wall time [s]."""
        self.count = self.total
        elapsed = time.perf_counter() - self._t0
        self.timings[self.name] = elapsed
        if self.enabled:
            if self.tty:
                self._draw(force=True)
                self.stream.write("\n")
                self.stream.flush()
            else:
                print(f"icubkin reproduce: {self.name} done in {elapsed:.1f} s", file=self.stream, flush=True)
        return elapsed

    @contextmanager
    def stage(self, name: str, total: int = 1) -> Iterator[Progress]:
        """``with bar.stage(name, total): ...``: :meth:`start`, then :meth:`done` when the block ends."""
        self.start(name, total)
        yield self
        self.done()

    def __call__(self) -> None:  # a callable tick for the experiments
        self.advance()

    def _draw(self, force: bool = False) -> None:
        if not (self.enabled and self.tty):
            return
        now = time.perf_counter()
        if not force and now - self._last < 0.1 and self.count < self.total:
            return
        self._last = now
        filled = int(self.width * self.count / self.total)
        bar = "#" * filled + "." * (self.width - filled)
        self.stream.write(f"\r[{bar}] {self.count:>4}/{self.total:<4} {self.name:<40.40} {now - self._t0:6.1f} s")
        self.stream.flush()
