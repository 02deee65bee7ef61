"""``python -m swaygym.benchmark``: see :mod:`swaygym.benchmark.cli`."""

import sys

from swaygym.benchmark.cli import main

sys.exit(main())
