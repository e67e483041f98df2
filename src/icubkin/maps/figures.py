"""Pictures of a map: slices through a point (the shoulder) as a PNG, and coloured points for the viewer.

matplotlib (Agg) is imported only by :func:`slices`; :func:`index_colors` needs numpy alone.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["slices", "map_points", "index_colors"]

#: the colour scale of the index, 0 % .. 100 %: dark red, orange, yellow, green, dark green (RGB)
_STOPS = np.array([[120, 20, 30], [230, 90, 40], [240, 210, 60], [90, 190, 80], [20, 110, 60]], dtype=np.float64)


def index_colors(index, top: float = 100.0) -> np.ndarray:
    """(n, 3) uint8 RGB for reachability indices (n,) in %: 0 dark red .. ``top`` and above dark green."""
    t = np.clip(np.asarray(index, dtype=np.float64) / max(float(top), 1e-12), 0.0, 1.0) * (len(_STOPS) - 1)
    k = np.minimum(t.astype(np.int64), len(_STOPS) - 2)
    f = (t - k)[:, None]
    return np.round(_STOPS[k] * (1 - f) + _STOPS[k + 1] * f).astype(np.uint8)


def map_points(ds, *, include_position_only: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """(n, 3) voxel centres [m, the map's base frame] and (n,) indices [%] of the reachable voxels.

    A voxel is listed when some orientation was reached (index > 0), or, with
    ``include_position_only``, when its position alone was (index 0, drawn in the scale's 0 colour).
    """
    index = np.asarray(ds["reachability_index"].values)
    keep = index > 0
    if include_position_only:
        keep |= np.asarray(ds["position_reachable"].values)
    i, j, k = np.nonzero(keep)
    pts = np.stack([ds["x"].values[i], ds["y"].values[j], ds["z"].values[k]], axis=-1)
    return pts, index[keep]


def _nearest(axis: np.ndarray, v: float) -> int:
    return int(np.argmin(np.abs(axis - v)))


def slices(ds, through, path: Path | str, *, title: str = "") -> Path:
    """Three slices of the index and of the best manipulability through ``through`` (3,) [m]: a PNG.

    Planes: z = const (seen from above), y = const (from the side), x = const (from the front),
    each through the voxel nearest ``through`` (the shoulder, say) and marked with a cross. Voxels
    whose position is unreachable are blank; the index's colour scale ends at the map's highest
    index (rounded up to 10 %), so that low indices stay readable.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    x, y, z = (ds[d].values for d in ("x", "y", "z"))
    p = np.asarray(through, dtype=np.float64)
    ix, iy, iz = _nearest(x, p[0]), _nearest(y, p[1]), _nearest(z, p[2])
    index = np.where(ds["position_reachable"].values, ds["reachability_index"].values, np.nan)
    manip = np.asarray(ds["best_manipulability"].values)
    vmax = float(min(100.0, max(10.0, 10.0 * np.ceil(np.nanmax(index, initial=0.0) / 10.0))))
    cuts = [
        (f"z = {z[iz]:.3f} m", index[:, :, iz], manip[:, :, iz], x, y, "x [m]", "y [m]", (p[0], p[1])),
        (f"y = {y[iy]:.3f} m", index[:, iy, :], manip[:, iy, :], x, z, "x [m]", "z [m]", (p[0], p[2])),
        (f"x = {x[ix]:.3f} m", index[ix, :, :], manip[ix, :, :], y, z, "y [m]", "z [m]", (p[1], p[2])),
    ]
    fig, axes = plt.subplots(2, 3, figsize=(13, 8), constrained_layout=True)
    half = float(ds.attrs.get("resolution_m", x[1] - x[0] if len(x) > 1 else 0.05)) / 2
    top = np.nanmax(manip) if np.isfinite(manip).any() else 1.0
    for c, (name, a, m, h, v, hl, vl, mark) in enumerate(cuts):
        extent = (h[0] - half, h[-1] + half, v[0] - half, v[-1] + half)
        im0 = axes[0, c].imshow(a.T, origin="lower", extent=extent, vmin=0, vmax=vmax, cmap="RdYlGn")
        im1 = axes[1, c].imshow(m.T, origin="lower", extent=extent, vmin=0, vmax=top, cmap="viridis")
        for r in (0, 1):
            axes[r, c].plot(*mark, "k+", markersize=12)
            axes[r, c].set_xlabel(hl)
            axes[r, c].set_ylabel(vl)
            axes[r, c].set_aspect("equal")
        axes[0, c].set_title(f"reachability index, {name}")
        for r in (0, 1):
            axes[r, c].set_facecolor((0.92, 0.92, 0.92))  # blank: position unreachable
        axes[1, c].set_title(f"best manipulability, {name}")
    fig.colorbar(im0, ax=axes[0, :].tolist(), label="reachability index D [%]", shrink=0.8)
    fig.colorbar(im1, ax=axes[1, :].tolist(), label="sqrt(det(J J^T))", shrink=0.8)
    if title:
        fig.suptitle(title)
    out = Path(path)
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out
