"""Compiled kernels (numba, nopython, cached): arrays in, arrays out, no validation.

The layout they read is built by :mod:`icubkin.model.compiled`. Kernels trust
their input; the public API checks shapes and names before calling them. The
one check a kernel makes is finiteness of ``q``, returned as a flag, because
doing it in numpy would cost more than the kernel itself on one configuration.

Threading: batch kernels start through :func:`icubkin.kernels.threads.launch` (safe from any
thread); importing icubkin changes nothing in numba's configuration.
"""
