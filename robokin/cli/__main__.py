"""``python -m robokin.cli``: the same as the ``robokin`` console script."""

import sys

from . import main

sys.exit(main())
