"""``python -m wlbfmu``: the ``wlbfmu`` command line."""

from __future__ import annotations

import sys

from wlbfmu.cli import main

sys.exit(main())
