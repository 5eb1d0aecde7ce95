"""`python -m obbcpg.cli`: the same as the `obbcpg` command."""

import sys

from . import main

sys.exit(main())
