"""``python -m icubkin.cli``: the ``icubkin`` console script."""

import sys

from .main import main

sys.exit(main())
