"""icubkin.kinematics.direct.Direct: the shortcut past numba's dispatcher, and its fallback.

Direct reaches into numba's internals (``Dispatcher.overloads[signature].entry_point``), which is why
pyproject.toml bounds numba from above. If those internals change shape, Direct must keep working
through the dispatcher: these tests break the lookup on purpose and check the answers and ``failed``.
"""

from __future__ import annotations

import numba
import numpy as np
import pytest
from numba import njit

from icubkin.kinematics.direct import Direct


@njit(cache=False)
def _weighted_sum(x, w, out):
    """out[0] = sum(x * w); returns 2 * out[0] (a result and a side effect, both checked)."""
    acc = 0.0
    for i in range(x.size):
        acc += x[i] * w[i]
    out[0] = acc
    return 2.0 * acc


class _ChangedInternals:
    """A dispatcher stand-in whose ``overloads`` no longer maps signatures to compile results."""

    def __init__(self, kernel):
        self.kernel = kernel
        self.calls = 0

    def __call__(self, *args):
        self.calls += 1
        return self.kernel(*args)

    @property
    def overloads(self):
        raise AttributeError("overloads moved (simulated numba change)")


def _args(seed: int):
    rng = np.random.default_rng(seed)
    return rng.normal(size=7), rng.normal(size=7), np.zeros(1)


def _check(direct, seed: int) -> None:
    x, w, out = _args(seed)
    expected = float(np.dot(x, w))
    assert direct(x, w, out) == pytest.approx(2.0 * expected, rel=1e-14, abs=1e-15)
    assert out[0] == pytest.approx(expected, rel=1e-14, abs=1e-15)


def test_direct_learns_the_entry_point_and_calls_it():
    d = Direct(_weighted_sum)
    assert d.entry is None and not d.failed
    _check(d, 0)
    assert d.entry is not None and not d.failed, "numba's internals changed: Direct fell back to the dispatcher"
    for seed in (1, 2, 3):
        _check(d, seed)


def test_fallback_when_numba_typeof_fails(monkeypatch):
    def broken_typeof(*args, **kwargs):
        raise TypeError("typeof changed (simulated numba change)")

    d = Direct(_weighted_sum)
    monkeypatch.setattr(numba, "typeof", broken_typeof)
    _check(d, 0)  # the first call answers through the dispatcher, then learning fails
    assert d.failed and d.entry is None
    for seed in (1, 2):
        _check(d, seed)
    monkeypatch.undo()
    _check(d, 3)
    assert d.failed and d.entry is None, "after a failure Direct stays on the dispatcher for good"


def test_fallback_when_the_overloads_lookup_fails():
    kernel = _ChangedInternals(_weighted_sum)
    d = Direct(kernel)
    for seed in range(4):
        _check(d, seed)
    assert d.failed and d.entry is None
    assert kernel.calls == 4, "every call must go through the dispatcher"
