"""``python -m tetheropt.cli``: the ``tetheropt`` command."""

import sys

from .main import main

sys.exit(main())
