"""``python -m fggrl``: the same command line as ``fggrl``."""

if __name__ == "__main__":  # not when a spawned worker imports this module as __mp_main__
    from fggrl.signals import exit_at_once

    exit_at_once()  # first, before the heavier imports: a stop signal from here on gives its exit code
    from fggrl.cli import console

    console()
