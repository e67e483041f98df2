"""Build a reachability map: blocks as Dask tasks, written into ``DIR/map.zarr`` as they finish.

``reachability_map(chain, out, spec)`` makes (or resumes) the map of ``chain``'s tip:

- the grid (:mod:`.grid`) around the reach sphere; blocks with no voxel inside it are written at
  once (index 0, nothing reachable), without IK;
- the other blocks are submitted to a ``distributed`` client (a LocalCluster by default, or the
  cluster at ``scheduler``), each one :func:`.block.solve_block` call; the client writes each
  block's values and then its done flag as the block returns (workers need no access to ``DIR``);
- a rerun on the same ``DIR`` checks the stored parameters (:class:`.store.MapMismatchError` if
  they differ) and computes only the blocks whose flag is not set.
"""

from __future__ import annotations

import hashlib
import json
import platform
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..dask.cluster import client as open_client
from ..dask.cluster import host_threads, progress
from ..errors import ModelError
from ..ik.api import as_model
from ..model.compiled import Model, ModelKind
from . import store
from .block import BlockResult, MapSpec, solve_block
from .grid import Grid, make_grid, reach_sphere
from .orientations import SET_NAME, super_fibonacci

__all__ = ["MapRun", "reachability_map", "map_parameters", "grid_of", "model_digest", "software_versions"]


@dataclass(frozen=True)
class MapRun:
    """What one run did: sizes, the solves it ran, its wall time [s] (cluster start included), the
    workers' busy time [s] (the blocks' durations summed)."""

    path: Path
    voxels: int
    within: int
    position_reachable: int
    blocks: int
    blocks_resumed: int
    blocks_computed: int
    solves: int
    seconds: float
    workers: int
    busy_seconds: float = 0.0

    @property
    def solves_per_busy_second(self) -> float:
        """Solves per second of one worker's time (the blocks' own durations, summed)."""
        return self.solves / self.busy_seconds if self.busy_seconds > 0 else 0.0

    @property
    def solves_per_second(self) -> float:
        return self.solves / self.seconds if self.seconds > 0 else 0.0

    def line(self) -> str:
        """The one-line summary the CLI prints."""
        return (
            f"reachability: {self.voxels} voxels ({self.within} within the reach bound, {self.position_reachable} "
            f"position-reachable), {self.blocks} blocks ({self.blocks_resumed} already done), {self.solves} IK solves "
            f"in {self.seconds:.1f} s ({self.solves_per_second:.0f} solves/s, {self.workers} workers; "
            f"{self.solves_per_busy_second:.0f} solves/s per busy worker) -> {self.path}"
        )


def model_digest(model: Model) -> str:
    """SHA-256 of the compiled arrays and limits: the same digest means the same kinematics."""
    h = hashlib.sha256()
    for a in (model.kernel_ints, model.kernel_geo, model.lower, model.upper):
        h.update(np.ascontiguousarray(a).tobytes())
    h.update("\0".join(model.joint_names).encode())
    return h.hexdigest()


def software_versions() -> dict[str, str]:
    import dask
    import numba

    from .. import __version__

    versions = {"icubkin": __version__, "python": platform.python_version(), "numpy": np.__version__}
    versions.update(numba=numba.__version__, dask=dask.__version__)
    for name in ("distributed", "zarr", "xarray"):
        try:
            versions[name] = __import__(name).__version__
        except ImportError:  # pragma: no cover - part of the extra
            pass
    return versions


def grid_of(model: Model, spec: MapSpec) -> Grid:
    """The map's grid: the lattice box around the reach sphere of ``spec.tip`` (frozen joints at q0)."""
    centre, radius = reach_sphere(model, spec.tip, model.clip(model.neutral()), spec.frozen)
    return make_grid(centre, radius, spec.resolution, spec.block)


def map_parameters(model: Model, spec: MapSpec, grid: Grid) -> dict[str, Any]:
    """Everything the values depend on (checked when a run resumes)."""
    from .. import __version__

    return {
        **spec.as_dict(),
        "base": model.base_name,
        "joints": list(model.joint_names),
        "model_sha256": model_digest(model),
        "q0": [float(v) for v in model.clip(model.neutral())],
        "grid_start": list(grid.start),
        "grid_shape": list(grid.shape),
        "orientation_set": SET_NAME,
        "icubkin_version": __version__,
    }


def _attrs(params: dict[str, Any], grid: Grid, label: str, extra: dict[str, Any]) -> dict[str, Any]:
    return {
        "title": f"reachability map of {params['tip']} ({label})",
        "model": label,
        "tip": params["tip"],
        "base": params["base"],
        "frame": f"coordinates x, y, z [m] are voxel centres in the chain's base frame {params['base']!r}",
        "icubkin_version": params["icubkin_version"],
        "resolution_m": params["resolution"],
        "orientations": params["orientations"],
        "orientation_set": SET_NAME,
        "frozen_joints": ", ".join(params["frozen"]) or "none",
        "tol_pos_m": params["tol_pos"],
        "tol_rot_rad": params["tol_rot"],
        "max_iter_position": params["max_iter_position"],
        "max_iter_pose": params["max_iter_pose"],
        "constraints": params["constraints"],
        "seed": params["seed"],
        "seeds": "each voxel's IK seed = blake2b(seed, the voxel's lattice index) (icubkin.maps.grid.voxel_seed)",
        "reach_sphere_centre_m": list(grid.centre),
        "reach_sphere_radius_m": grid.radius,
        "index": "reuleaux's reachability index D = 100 R / N [%]: R of the N orientations reached",
        "parameters": json.dumps(params, sort_keys=True),
        "software": json.dumps(software_versions(), sort_keys=True),
        **extra,
    }


def _empty_block(grid: Grid, b: int) -> BlockResult:
    """A block with no voxel in reach: values known without IK."""
    shape = tuple(s.stop - s.start for s in grid.slices(b))
    z = np.zeros(shape, dtype=bool)
    return BlockResult(b, np.zeros(shape), np.full(shape, np.nan), z, z.copy())


def reachability_map(
    chain,
    out: Path | str,
    spec: MapSpec,
    *,
    label: str = "",
    attrs: dict[str, Any] | None = None,
    client=None,
    scheduler: str | None = None,
    workers: int | None = None,
    processes: bool = True,
    on_block: Callable[[BlockResult], None] | None = None,
) -> MapRun:
    """Make or resume the map of ``chain`` (a Chain or its compiled model) in ``out/map.zarr``.

    Args:
        spec: what to compute (:class:`~icubkin.maps.block.MapSpec`).
        label: the model's name in the metadata (e.g. ``"icub 2008, root frame"``); attrs: more attributes.
        client: a ``distributed.Client`` to use; else one is opened from ``scheduler`` / ``workers`` /
            ``processes`` (:func:`icubkin.dask.client`) and closed at the end.
        on_block: called with each block's result after it is written (progress hooks, tests).
    """
    model = as_model(chain)
    if model.kind is not ModelKind.CHAIN or spec.tip != model.tip_name:
        raise ModelError(f"a map is of a chain's tip: the chain ends at {model.tip_name!r}, the spec asks {spec.tip!r}")
    model.columns(spec.frozen)  # unknown joint names fail here, not in a task
    grid = grid_of(model, spec)
    params = map_parameters(model, spec, grid)
    path = Path(out) / store.STORE_NAME
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        store.create(path, grid, super_fibonacci(spec.orientations), _attrs(params, grid, label, attrs or {}))
    group = store.open_for_update(path, params)
    done = np.asarray(group["block_done"][...]).ravel()
    t0 = time.perf_counter()
    todo = [b for b in range(grid.block_count) if not done[b]]
    resumed = grid.block_count - len(todo)
    work = []
    for b in todo:
        if grid.block_in_reach(b):
            work.append(b)
        else:
            store.write_block(group, grid, _empty_block(grid, b))
    # the blocks nearest the sphere's centre (the shoulder) hold the reachable voxels and most of the
    # solves: submitted first, they do not leave one worker busy at the end while the others idle
    work.sort(key=lambda b: float(np.linalg.norm(grid.positions(b).mean(axis=(0, 1, 2)) - grid.centre)))
    solves, nworkers, busy = 0, 0, 0.0
    if work:
        if client is None:
            with open_client(scheduler, workers, processes=processes) as c:
                solves, nworkers, busy = _run(c, model, spec, grid, group, work, resumed, on_block)
        else:
            solves, nworkers, busy = _run(client, model, spec, grid, group, work, resumed, on_block)
    seconds = time.perf_counter() - t0
    pr = np.asarray(group["position_reachable"][...])
    within = np.asarray(group["within_reach_bound"][...])
    run = MapRun(
        path,
        grid.size,
        int(within.sum()),
        int(pr.sum()),
        grid.block_count,
        resumed,
        len(work),
        solves,
        seconds,
        nworkers,
        busy,
    )
    _log_run(Path(out), run)
    return run


def _run(c, model, spec, grid, group, work, resumed, on_block) -> tuple[int, int, float]:
    threads = host_threads(c)
    [shared] = c.scatter([model], broadcast=True)
    futures = [c.submit(solve_block, shared, spec, grid, b, threads, pure=False) for b in work]
    solves, busy = 0, 0.0
    try:
        for f in progress(futures, total=len(work) + resumed, desc="blocks", initial=resumed):
            result = f.result()
            store.write_block(group, grid, result)
            solves += result.solves
            busy += result.seconds
            if on_block is not None:
                on_block(result)
    finally:
        for f in futures:
            f.cancel()
    return solves, len(threads), busy


def _log_run(out: Path, run: MapRun) -> None:
    """Append the run's summary to ``out/runs.json`` (kept outside the store: the map's values and
    attributes do not depend on how long a run took)."""
    log = out / "runs.json"
    runs = json.loads(log.read_text()) if log.exists() else []
    runs.append(
        {
            "voxels": run.voxels,
            "within": run.within,
            "position_reachable": run.position_reachable,
            "blocks": run.blocks,
            "blocks_resumed": run.blocks_resumed,
            "blocks_computed": run.blocks_computed,
            "solves": run.solves,
            "seconds": round(run.seconds, 3),
            "solves_per_second": round(run.solves_per_second, 1),
            "busy_seconds": round(run.busy_seconds, 3),
            "workers": run.workers,
            "time": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        }
    )
    log.write_text(json.dumps(runs, indent=1) + "\n")
