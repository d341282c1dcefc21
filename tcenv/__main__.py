import sys

from tcenv.cli import main

sys.exit(main())
