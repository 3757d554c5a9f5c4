"""`python -m envs.cli`: the same entry point as the `privnav` script."""

import sys

from envs.cli import main

sys.exit(main())
