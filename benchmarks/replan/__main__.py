"""``python -m benchmarks.replan``."""

from benchmarks.replan.cli import main

raise SystemExit(main())
