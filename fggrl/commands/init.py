"""``fggrl init [FOLDER]``: copy the shipped specs and machines into a folder, to edit them there."""

from __future__ import annotations


def add_parsers(sub) -> None:
    p = sub.add_parser("init", help="copy the shipped specs/ and machines/ into FOLDER for editing",
                       description="Copy the shipped specs/ and machines/ into FOLDER (default: the current "
                                   "folder), to edit them. Commands run there use the copies they are given "
                                   "(specs/..., machines); the copies name each other.")
    p.add_argument("folder", nargs="?", default=".", metavar="FOLDER",
                   help="where specs/ and machines/ go (default: the current folder, .)")
    p.add_argument("--force", action="store_true", help="overwrite files already there (default: refuse)")
    p.set_defaults(func=run)


def shipped_files() -> list[tuple[str, object]]:
    """(path under FOLDER, shipped file) for every TOML of the shipped specs and machines."""
    from fggrl.specs.paths import SHIPPED

    return [(f"{name}/{f.relative_to(root).as_posix()}", f) for name, root in SHIPPED.items()
            for f in sorted(root.rglob("*.toml"))]


def run(args) -> int:
    from pathlib import Path

    from fggrl.errors import UsageError
    from fggrl.specs.paths import output_folder

    folder = output_folder(args.folder, "FOLDER")
    files = shipped_files()
    there = [name for name, _ in files if (folder / name).exists()]
    if there and not args.force:
        raise UsageError(f"{folder}: {len(there)} of the files are there already ({there[0]}, ...); "
                         "edit those, or add --force to overwrite them with the shipped ones")
    for name, source in files:
        target = folder / name
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(Path(source).read_bytes())
    where = "" if folder == Path(".") else f"cd {folder} && "
    print(f"copied {len(files)} files into {folder / 'specs'} and {folder / 'machines'}.\n"
          f"Edit them, then name them (a command given no spec uses the shipped one); run in {folder}:\n"
          f"    {where}fggrl run --experiment specs/experiments/paper-table1.toml --machines machines\n"
          f"    {where}fggrl montecarlo --learning specs/learning.toml --episodes 200\n"
          f"An experiment names its robot and learning specs relative to specs/, so an edited specs/learning.toml\n"
          f"is the one specs/experiments/*.toml use. docs/specs.md says what a spec may hold.")
    return 0
