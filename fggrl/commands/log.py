"""``fggrl log info`` and ``fggrl log export``: look into a log, or take a topic out to CSV."""


def add_parsers(sub) -> None:
    from fggrl.log.cli import add_parsers as add_log_parsers

    add_log_parsers(sub)
