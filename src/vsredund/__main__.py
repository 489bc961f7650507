"""``python -m vsredund``: the same command line as the ``vsredund`` script."""

import sys

from vsredund.cli import main

sys.exit(main())
