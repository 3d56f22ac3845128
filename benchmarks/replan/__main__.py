"""``python -m gridpilot.benchmarks.replan``."""

from gridpilot.benchmarks.replan.cli import main

raise SystemExit(main())
