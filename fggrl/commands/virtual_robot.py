"""``fggrl virtual-robot``: a virtual SSC-32 hexapod on a pseudo-terminal or a TCP port."""


def add_parsers(sub) -> None:
    from fggrl.hardware.cli import add_parser

    add_parser(sub)
