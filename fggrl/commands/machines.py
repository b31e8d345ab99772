"""``fggrl machines show``: the leg and supervisor machines, validated, as text or mermaid."""

from __future__ import annotations

NAMES = ("leg", "supervisor")


def add_parsers(sub) -> None:
    p = sub.add_parser("machines", help="the declarative state machines (machines/*.toml)")
    msub = p.add_subparsers(dest="action", metavar="ACTION")
    msub.required = True
    show = msub.add_parser("show", help="validate machine definitions and print them")
    show.add_argument("machines", nargs="*", metavar="MACHINE",
                      help="leg, supervisor, or a machine file (default: leg and supervisor)")
    show.add_argument("--machines", dest="folder", metavar="DIR",
                      help="folder with leg.toml and supervisor.toml, as for `fggrl run` (default: machines/)")
    show.add_argument("--format", choices=("text", "mermaid"), default="text", help="output format (default: text)")
    show.set_defaults(func=run_show)


def run_show(args) -> int:
    from fggrl.runtime.models import load_machine
    from fggrl.runtime.render import FORMATS
    from fggrl.specs.paths import machine_files

    names = args.machines or list(NAMES)
    if args.folder is not None:  # the names leg and supervisor mean the folder's files, as for `fggrl run`
        files = dict(zip(NAMES, machine_files(args.folder)))
        names = [files.get(m, m) for m in names]
    specs = [load_machine(m) for m in names]
    render = FORMATS[args.format]
    blocks = [render(s) for s in specs]
    if args.format == "mermaid":
        blocks = [f"```mermaid\n{b}\n```" for b in blocks] if len(blocks) > 1 else blocks
    print("\n\n".join(blocks))
    return 0
