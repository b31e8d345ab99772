"""``python -m fggrl``: the same command line as ``fggrl``."""

from fggrl.cli import console

if __name__ == "__main__":
    console()
