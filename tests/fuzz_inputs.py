"""What the fuzz tests share (tests/test_fuzz.py, tests/test_fuzz_ik.py): recipes for hostile arrays, the checks.

A *recipe* (a dtype, a kind of bad value, a batch shape, a change of the last axis, a seed, a
strided view) is cheap for hypothesis to draw and shrink; :func:`build` turns it into the array.
"""

from __future__ import annotations

import os
import warnings

import numpy as np
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

import icubkin
from icubkin.errors import IcubkinError

#: examples per test by default: together about 34,600 examples making about 100,000 calls at the entry
#: points in about 70 s on a 2-core machine (the IK solves cost the most; KDL's methods are Python loops).
#: ``ICUBKIN_FUZZ_EXAMPLES`` sets the total instead, shared in these proportions.
DEFAULT_EXAMPLES = {
    "kinematics": 11000,
    "views": 4000,
    "jointset": 5000,
    "spatial": 5000,
    "ik_velocity": 2500,
    "ik_default": 2000,
    "ik_kdl": 400,
    "out": 2000,
    "urdf": 1200,
    "describe": 1500,
}
_DEFAULT_TOTAL = sum(DEFAULT_EXAMPLES.values())
TOTAL = int(os.environ.get("ICUBKIN_FUZZ_EXAMPLES", str(_DEFAULT_TOTAL)))


def fuzz(name: str):
    return settings(
        max_examples=max(1, round(DEFAULT_EXAMPLES[name] * TOTAL / _DEFAULT_TOTAL)),
        deadline=None,
        database=None,
        derandomize=True,
        suppress_health_check=list(HealthCheck),
    )


ROBOT = icubkin.icub()
TREE = icubkin.compile(ROBOT)
CHAIN = ROBOT.chain("r_hand")
CHAIN_MODEL = icubkin.compile(CHAIN)
TIPS = ("r_hand", "l_hand", "head", "l_foot")
nan, inf = float("nan"), float("inf")

# --- recipes ----------------------------------------------------------------------------------------------

DTYPES = ["float64", "float32", "float16", "int64", "int8", "uint8", "bool", "complex", "object", "str", "list"]
VALUES = ["normal", "nan", "inf", "-inf", "huge", "1e300", "tiny", "zero", "none", "bigint"]
recipes = st.tuples(
    st.sampled_from(DTYPES),
    st.sampled_from(VALUES),
    st.lists(st.integers(0, 3), max_size=3),  # batch shape
    st.integers(-2, 2),  # the last axis: n + this (0 = right)
    st.integers(0, 2**32 - 1),
    st.booleans(),  # a non-contiguous view
)


def build(recipe, n: int, scale: float = 1.0):
    """The array (or list) a recipe describes: batch shape + (n + delta,)."""
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # casting NaN to int, say: the point is the odd array
        return _build(recipe, n, scale)


def _build(recipe, n: int, scale: float):
    dtype, value, batch, delta, seed, strided = recipe
    rng = np.random.default_rng(seed)
    shape = tuple(batch) + (max(n + delta, 0),)
    a = rng.uniform(-2.0, 2.0, size=shape) * scale
    if a.size:
        flat = a.reshape(-1)
        k = rng.integers(0, a.size)
        flat[k] = {"nan": nan, "inf": inf, "-inf": -inf, "huge": 1e300 * rng.choice([-1, 1]), "1e300": 1e300}.get(
            value, flat[k]
        )
        if value == "tiny":
            a *= 1e-300
        if value == "zero":
            a[...] = 0.0
    if strided and a.ndim:
        a = np.repeat(a, 2, axis=-1)[..., ::2]
    if dtype == "list" or value in ("none", "bigint"):
        out = a.tolist()
        if value in ("none", "bigint") and a.size:
            cell = out
            while isinstance(cell, list) and isinstance(cell[0], list):
                cell = cell[0]
            if isinstance(cell, list):
                cell[0] = None if value == "none" else 10**400
        return out
    if dtype == "complex":
        return a + 1j * rng.uniform(size=shape)[..., : a.shape[-1]]
    if dtype == "object":
        return a.astype(object)
    if dtype == "str":
        return a.astype(str)
    return a.astype(dtype) if dtype != "float64" else a


def check_finite(x, shape=None):
    arr = np.asarray(x)
    assert arr.dtype.kind in "fiub", arr.dtype
    assert np.all(np.isfinite(arr)), "a NaN or infinity in an answer"
    if shape is not None:
        assert arr.shape == shape, (arr.shape, shape)


CALLS = [0]  # entry-point calls made (for the count in the report)


def attempt(call, *args, **kwargs):
    """``call(...)``, or None when it raised an IcubkinError (any other exception fails the test)."""
    CALLS[0] += 1
    try:
        return call(*args, **kwargs)
    except IcubkinError:
        return None


def batch_of(q, n: int):
    """The batch shape of a q the call accepted (a valid one has n columns)."""
    a = np.asarray(q, dtype=np.float64)
    assert a.shape[-1] == n
    return a.shape[:-1]
