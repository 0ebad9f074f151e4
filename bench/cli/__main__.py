"""``python -m bench.cli``: the same as the ``agvbench`` entry point."""

import sys

from bench.cli import main

sys.exit(main())
