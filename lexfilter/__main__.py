"""``python -m lexfilter``: the command line (see :mod:`lexfilter.cli`)."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
