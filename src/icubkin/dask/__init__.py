"""FK, Jacobian and IK over ``dask.array`` inputs, by blocks, through icubkin's batch calls (an extra).

``pip install 'icubkin[dask]'``. Each block of the input is one task that calls the batched
function of :mod:`icubkin.kinematics` or :mod:`icubkin.ik` on the whole block, so the unit of work
is a batch kernel and Dask only distributes them (no scheduler or worker pool of our own)::

    import dask.array as da, icubkin, icubkin.dask as ikd
    model = icubkin.compile(icubkin.icub().chain("r_hand"))
    Q = da.from_array(model.clip(np.zeros((10**6, model.nq))), chunks=(50_000, -1))
    T = ikd.fk(model, Q)                        # dask (10**6, 4, 4), base frame [m]
    res = ikd.ik(model, T, seed=0)              # DaskIKResult of dask arrays

:func:`cluster.client` opens a ``distributed`` client: a ``LocalCluster`` by default, or an
existing cluster by address. :mod:`icubkin.maps` builds reachability maps on top of this.
"""

from .arrays import DaskIKResult, block_seed, fk, ik, jacobian
from .cluster import client, cores, host_threads, progress, set_worker_threads

__all__ = [
    "fk",
    "jacobian",
    "ik",
    "DaskIKResult",
    "block_seed",
    "client",
    "cores",
    "host_threads",
    "progress",
    "set_worker_threads",
]
