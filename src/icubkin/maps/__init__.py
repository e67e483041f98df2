"""Reachability and capability maps of a chain's workspace, computed on Dask (``pip install 'icubkin[dask]'``).

For each voxel of a cubic grid around the chain's base (bounded by the reach sphere), a map records
reuleaux's reachability index ``D = 100 R / N`` (the share of N hand orientations, a fixed uniform
set on SO(3), that the IK reaches within tolerance and joint limits), the best manipulability at the
reached solutions, and whether the position alone is reachable. The map is a Zarr store
(``DIR/map.zarr``) that ``xarray.open_zarr`` reads::

    from icubkin.maps import MapSpec, reachability_map, read_map
    run = reachability_map(icubkin.icub().chain("r_hand"), "out", MapSpec("r_hand", 0.05, 20))
    ds = read_map("out")            # ds.reachability_index.sel(x=..., y=..., z=..., method="nearest")

``icubkin reachability`` is the command line; docs/reachability.md the guide.
"""

from .block import BlockResult, MapSpec, manipulability, solve_block
from .build import MapRun, grid_of, map_parameters, reachability_map
from .figures import index_colors, map_points, slices
from .grid import Grid, make_grid, reach_sphere, voxel_seed
from .orientations import rotations, super_fibonacci
from .store import STORE_NAME, MapMismatchError, read_map

__all__ = [
    "MapSpec",
    "MapRun",
    "BlockResult",
    "Grid",
    "MapMismatchError",
    "STORE_NAME",
    "reachability_map",
    "read_map",
    "solve_block",
    "manipulability",
    "grid_of",
    "map_parameters",
    "make_grid",
    "reach_sphere",
    "voxel_seed",
    "super_fibonacci",
    "rotations",
    "slices",
    "map_points",
    "index_colors",
]
