"""Compiled kernels (numba, nopython, cached): arrays in, arrays out, no validation.

The layout they read is built by :mod:`icubkin.model.compiled`. Kernels trust
their input; the public API checks shapes and names before calling them. The
one check a kernel makes is finiteness of ``q``, returned as a flag, because
doing it in numpy would cost more than the kernel itself on one configuration.

Threading: batch kernels run on numba's ``workqueue`` layer unless the user
chose one (``NUMBA_THREADING_LAYER``). On a small shared machine OpenMP's
spinning workers measured 1.2-2.4x slower and far noisier (docs/design.md).
``workqueue`` does not support parallel kernels launched from several Python
threads at once: set ``NUMBA_THREADING_LAYER=omp`` (or ``tbb``) for that.
"""

import os as _os

import numba as _numba

if "NUMBA_THREADING_LAYER" not in _os.environ:
    _numba.config.THREADING_LAYER = "workqueue"
