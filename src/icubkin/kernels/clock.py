"""A monotonic wall clock inside numba kernels: ``monotonic()`` [s], as ``time.monotonic()`` reads it.

The IK kernel checks its time budget once per iteration, so the clock must be cheap (one
``clock_gettime`` through the vDSO: about 20-30 ns, measured in tests/test_ik_timeout.py) and it
must survive numba's on-disk cache. A ``ctypes`` function pointer would embed the address of
``clock_gettime`` in this process into the compiled code, which is then wrong in the next
process (numba refuses to cache it). Instead the intrinsic declares the C symbol by name, the way
numba's own libm calls are emitted, and LLVM resolves it against the process's libc when the
(cached) object code is linked.

``clock_gettime(CLOCK_MONOTONIC, &ts)`` with a ``struct timespec {int64 tv_sec; int64 tv_nsec}`` on
the stack: the layout of every 64-bit Linux and macOS. ``CLOCK_MONOTONIC`` is 1 on Linux and 6 on
macOS; Python's ``time.monotonic()`` reads the same clock on both. (Windows has no
``clock_gettime``: there a kernel using this clock fails to link.)
"""

from __future__ import annotations

import sys

from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

__all__ = ["monotonic", "CLOCK_MONOTONIC"]

CLOCK_MONOTONIC = 6 if sys.platform == "darwin" else 1


@intrinsic
def _clock_gettime_monotonic(typingctx):
    """Seconds of CLOCK_MONOTONIC as a float64 (nanoseconds kept: 2**53 ns is 104 days of uptime)."""
    sig = types.float64()

    def codegen(context, builder, signature, args):
        i32, i64 = ir.IntType(32), ir.IntType(64)
        timespec = ir.LiteralStructType([i64, i64])
        fnty = ir.FunctionType(i32, [i32, timespec.as_pointer()])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "clock_gettime")
        ts = cgutils.alloca_once(builder, timespec)
        builder.call(fn, [ir.Constant(i32, CLOCK_MONOTONIC), ts])
        zero = ir.Constant(i32, 0)
        sec = builder.load(builder.gep(ts, [zero, zero], inbounds=True))
        nsec = builder.load(builder.gep(ts, [zero, ir.Constant(i32, 1)], inbounds=True))
        dbl = ir.DoubleType()
        return builder.fadd(builder.sitofp(sec, dbl), builder.fmul(builder.sitofp(nsec, dbl), ir.Constant(dbl, 1e-9)))

    return sig, codegen


@njit(cache=True, inline="always")
def monotonic():
    """Seconds on the monotonic clock (the clock of ``time.monotonic()``), from compiled code."""
    return _clock_gettime_monotonic()
