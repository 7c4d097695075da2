"""``python -m generator ...``: the same command line as ``robot-dyngen`` and ``python cli.py``."""

import sys

from cli import main

if __name__ == "__main__":
    sys.exit(main())
