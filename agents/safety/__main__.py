"""`python -m agents.safety`: the safety monitor (monitor.py), as `tessera demo` and `tessera serve
--spawn-workers` start it."""

import sys

from .monitor import run_main

sys.exit(run_main())
