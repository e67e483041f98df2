"""Calling a compiled kernel without numba's per-call dispatch, for the one-configuration paths.

numba's dispatcher resolves the argument types on every call (about 0.12 us
for four arrays), then calls the compiled wrapper. The thin layer always passes
the same kinds of arrays (C-contiguous, native float64 or int64), so after the
first call through the dispatcher we keep that compiled wrapper and call it
directly. The caller must guarantee the array kinds; anything else goes through
the dispatcher. If numba's internals ever change shape, this falls back to the
dispatcher for good.
"""

from __future__ import annotations

import numba


class Direct:
    """A kernel called through its compiled entry point once it is known.

    Args:
        kernel: a numba ``@njit`` dispatcher.
    """

    __slots__ = ("kernel", "entry", "failed")

    def __init__(self, kernel):
        self.kernel = kernel
        self.entry = None
        self.failed = False

    def __call__(self, *args):
        entry = self.entry
        if entry is not None:
            return entry(*args)
        result = self.kernel(*args)
        if not self.failed:
            self._learn(args)
        return result

    def _learn(self, args) -> None:
        try:
            sig = tuple(numba.typeof(a) for a in args)
            self.entry = self.kernel.overloads[sig].entry_point
        except Exception:  # internals changed: keep using the dispatcher
            self.failed = True
