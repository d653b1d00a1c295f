"""``python -m valvewatch``: the command line, as the ``valvewatch`` script."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
