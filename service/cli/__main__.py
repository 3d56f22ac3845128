import sys

from gridpilot.service.cli import main

sys.exit(main())
