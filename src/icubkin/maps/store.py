"""A map on disk: the Zarr store ``DIR/map.zarr`` (Zarr format 3, readable with ``xarray.open_zarr``).

Variables on the voxel grid (dimensions ``x, y, z``; coordinates = voxel centres in metres in the
chain's base frame), one Zarr chunk per block:

- ``reachability_index`` (float64, %): reuleaux's ``D = 100 R / N``;
- ``best_manipulability`` (float64): ``max sqrt(det(J J^T))`` over the reached orientations, NaN
  where none was reached;
- ``position_reachable`` (bool): the position-only IK reached the voxel centre;
- ``within_reach_bound`` (bool): the centre lies inside the reach sphere (outside it: no IK ran).

Also ``orientations_wxyz`` (N, 4), the orientation set as unit quaternions in the base frame, and
``block_done`` (the block grid, bool): a block's flag is set only after its values are written, so
an interrupted run resumes from the flags and loses nothing. The attributes hold the parameters
(``parameters``, JSON: checked when a run resumes), the model, tip, base, versions and the rest.
Until a block is written its floats read NaN and its flags False.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import IcubkinError
from .block import BlockResult
from .grid import Grid

__all__ = ["STORE_NAME", "VARIABLES", "create", "open_for_update", "write_block", "read_map", "MapMismatchError"]

STORE_NAME = "map.zarr"
#: the voxel variables: name -> (dtype, fill value while unwritten)
VARIABLES: dict[str, tuple[Any, Any]] = {
    "reachability_index": (np.float64, np.nan),
    "best_manipulability": (np.float64, np.nan),
    "position_reachable": (np.bool_, False),
    "within_reach_bound": (np.bool_, False),
}
_FIELDS = {
    "reachability_index": "index",
    "best_manipulability": "manipulability",
    "position_reachable": "position_reachable",
    "within_reach_bound": "within",
}


class MapMismatchError(IcubkinError):
    """An existing store was made with other parameters than the run that would resume it."""


def create(path: Path, grid: Grid, quaternions: np.ndarray, attrs: dict[str, Any]) -> None:
    """Write the store's skeleton (coordinates, orientations, attributes; no voxel values yet)."""
    import dask.array as da
    import xarray as xr

    dims = ("x", "y", "z")
    chunks = (grid.block,) * 3
    data: dict[str, tuple[tuple[str, ...], Any]] = {
        name: (dims, da.full(grid.shape, fill, dtype=dtype, chunks=chunks)) for name, (dtype, fill) in VARIABLES.items()
    }
    data["block_done"] = (("block_x", "block_y", "block_z"), np.zeros(grid.nblocks, dtype=bool))
    data["orientations_wxyz"] = (("orientation", "wxyz"), np.asarray(quaternions, dtype=np.float64))
    coords = {d: (d, grid.axis(i), {"units": "m"}) for i, d in enumerate(dims)}
    ds = xr.Dataset(data, coords=coords, attrs=attrs)
    ds["reachability_index"].attrs.update(units="%", long_name="reachability index D = 100 R / N")
    ds["best_manipulability"].attrs.update(long_name="best manipulability sqrt(det(J J^T)) at the reached poses")
    with warnings.catch_warnings():  # zarr notes that consolidated metadata is not in the v3 spec: xarray reads it
        warnings.filterwarnings("ignore", message="Consolidated metadata")
        ds.to_zarr(path, mode="w-", compute=False, consolidated=True, zarr_format=3)


def open_for_update(path: Path, parameters: dict[str, Any]):
    """The store's Zarr group, after checking its parameters equal ``parameters``; raises :class:`MapMismatchError`."""
    import zarr

    group = zarr.open_group(str(path), mode="r+")
    try:
        stored = json.loads(str(group.attrs["parameters"]))
    except KeyError:
        raise MapMismatchError(f"{path} is not a reachability map of icubkin (no 'parameters' attribute)") from None
    if stored != parameters:
        keys = sorted(k for k in set(stored) | set(parameters) if stored.get(k) != parameters.get(k))
        diff = "; ".join(f"{k}: stored {stored.get(k)!r}, asked {parameters.get(k)!r}" for k in keys)
        raise MapMismatchError(
            f"{path} was made with other parameters ({diff}); rerun with the stored ones, or choose another --out"
        )
    return group


def write_block(group, grid: Grid, result: BlockResult) -> None:
    """Write a block's values, then its done flag (in that order: a flag always means written values)."""
    sl = grid.slices(result.block)
    for name, field in _FIELDS.items():
        group[name][sl] = getattr(result, field)
    group["block_done"][np.unravel_index(result.block, grid.nblocks)] = True


def read_map(directory: Path | str):
    """The map in ``directory`` (or a ``.zarr`` path) as an ``xarray.Dataset`` (lazy, dask-backed)."""
    import xarray as xr

    path = Path(directory)
    if path.suffix != ".zarr":
        path = path / STORE_NAME
    if not path.exists():
        raise IcubkinError(f"no reachability map at {path} (make one with icubkin reachability --out DIR)")
    return xr.open_zarr(path)
