"""The ``icubkin`` command line (``icubkin --help``; ``python -m icubkin.cli`` is the same).

Joint values are given by name (``r_elbow=1.85``, ``r_elbow=106deg``) or as one comma-separated
vector (``--q 0,0,0.3,...``), radians unless suffixed ``deg``. Bad input exits with code 2 and a
one-line message. One module per command group (see :mod:`icubkin.cli.main`).
"""

from .main import build_parser, main

__all__ = ["build_parser", "main"]
