"""``python -m cummins.cli``: the ``cummins`` command."""

import sys

from . import main

sys.exit(main())
