"""Cheap validation kernels for the thin layer (numpy's equivalents cost more than the solve)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def frame_defects(T):
    """For frames ``T`` (B, 4, 4): (all finite, max |R^T R - I|, min det R, max last-row error)."""
    orth = 0.0
    det_min = np.inf
    row = 0.0
    for b in range(T.shape[0]):
        for i in range(4):
            for j in range(4):
                if not math.isfinite(T[b, i, j]):
                    return False, np.inf, 0.0, np.inf
        for i in range(3):
            for j in range(3):
                v = T[b, 0, i] * T[b, 0, j] + T[b, 1, i] * T[b, 1, j] + T[b, 2, i] * T[b, 2, j]
                orth = max(orth, abs(v - (1.0 if i == j else 0.0)))
        d = (T[b, 0, 0] * (T[b, 1, 1] * T[b, 2, 2] - T[b, 1, 2] * T[b, 2, 1])
             - T[b, 0, 1] * (T[b, 1, 0] * T[b, 2, 2] - T[b, 1, 2] * T[b, 2, 0])
             + T[b, 0, 2] * (T[b, 1, 0] * T[b, 2, 1] - T[b, 1, 1] * T[b, 2, 0]))
        det_min = min(det_min, d)
        row = max(row, abs(T[b, 3, 0]), abs(T[b, 3, 1]), abs(T[b, 3, 2]), abs(T[b, 3, 3] - 1.0))
    return True, orth, det_min, row
