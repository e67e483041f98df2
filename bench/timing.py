"""Timing shared by the benchmarks: cases interleaved round-robin, so that a shared machine's load
falls on every library alike."""

from __future__ import annotations

import statistics
import timeit


def interleaved(cases: dict, repeats: int, target_s: float) -> dict:
    """{name: (min, median) seconds per call} of the callables ``cases``; each repeat times every case
    once, with a call count sized so that one timing takes about ``target_s`` seconds."""
    numbers = {}
    for name, fn in cases.items():
        fn()
        n, t = 1, 0.0
        while t < target_s / 4:
            n *= 2
            t = timeit.timeit(fn, number=n)
        numbers[name] = max(1, int(n * target_s / max(t, 1e-9)))
    runs: dict[str, list[float]] = {name: [] for name in cases}
    for _ in range(repeats):
        for name, fn in cases.items():
            runs[name].append(timeit.timeit(fn, number=numbers[name]) / numbers[name])
    return {name: (min(r), statistics.median(r)) for name, r in runs.items()}
