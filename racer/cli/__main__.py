"""``python -m racer.cli ...``: the command line, the same as the ``racer`` script."""

import sys

from racer.cli import main

sys.exit(main())
