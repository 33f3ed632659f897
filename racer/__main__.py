"""``python -m racer ...``: the command line, the same as the ``racer`` script."""

import sys

from racer.cli import main

if __name__ == "__main__":
    sys.exit(main())
