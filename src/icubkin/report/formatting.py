"""How numbers and names are written in the report (text, tables and figure labels alike)."""

from __future__ import annotations

import numpy as np

__all__ = ["FRAME", "CHECK", "CROSS", "mm", "rad", "pct", "plain", "joint_list", "yes_no"]

#: The frame every position of the report is in (x backward, y to the robot's right, z up).
FRAME = "iCub root frame"
CHECK, CROSS = "\u2713", "\u2717"


def mm(x_m: float | None) -> str:
    """A distance given in metres, written in millimetres with sensible digits ("NaN" for None or NaN)."""
    if x_m is None or not np.isfinite(x_m):
        return "NaN"
    v = float(x_m) * 1000.0
    if v >= 99.95:
        return f"{v:.0f} mm"
    if v >= 0.995:
        return f"{v:.1f} mm"
    if v >= 0.00995:
        return f"{v:.2f} mm"
    return f"{v:.0e} mm"


def rad(x: float | None) -> str:
    """An angle [rad] with sensible digits ("NaN" for None or NaN)."""
    if x is None or not np.isfinite(x):
        return "NaN"
    return f"{x:.3f} rad" if abs(x) >= 0.0995 or x == 0 else (f"{x:.4f} rad" if abs(x) >= 0.001 else f"{x:.0e} rad")


def pct(f: float) -> str:
    """A fraction as a whole percentage ("40 %")."""
    return f"{100.0 * float(f):.0f} %"


def plain(x: float) -> str:
    """A number in its shortest form (``%g``: 0.1, 1e-05, 250)."""
    return f"{float(x):g}"


def joint_list(names) -> str:
    """Joint names without the arm's ``r_`` prefix, comma-separated ("none" if empty)."""
    return ", ".join(n[2:] if n.startswith("r_") else n for n in names) if names else "none"


def yes_no(b) -> str:
    """A flag as "yes" or "no"."""
    return "yes" if b else "no"
