"""``python -m adaptive_rfpt ...``: the same as the ``adaptive-rfpt`` command."""

import sys

from .cli.entry import main

sys.exit(main())
