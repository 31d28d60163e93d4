"""``python -m adsmc.cli``: the ``adsmc`` command."""

import sys

from . import main

sys.exit(main())
