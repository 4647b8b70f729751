"""``python -m phaseplane``: the same as the ``phaseplane`` command."""

import sys

from .cli import main

sys.exit(main())
