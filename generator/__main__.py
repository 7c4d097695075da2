"""``python -m generator ...``: the same command line as ``robot-dyngen`` and ``python cli.py``."""

from cli import run

if __name__ == "__main__":
    run()
