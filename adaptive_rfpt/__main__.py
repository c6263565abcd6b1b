"""``python -m adaptive_rfpt ...``: the same as the ``adaptive-rfpt`` command."""

import sys

from .cli import main

sys.exit(main())
