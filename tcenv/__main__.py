"""``python -m tcenv``: the ``tcenv`` command line."""

import sys

from tcenv.cli import main

sys.exit(main())
