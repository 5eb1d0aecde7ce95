"""`python -m obbcpg`: the same as the `obbcpg` command."""

import sys

from .cli import main

sys.exit(main())
