"""``python -m analysis.cli``: the ``sizecontrol`` command line."""

import sys

from analysis.cli import main

sys.exit(main())
