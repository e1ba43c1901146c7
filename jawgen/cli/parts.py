"""`jawgen parts`: the parts shipped with jawgen — list them, or copy one out to edit.

A shipped part is also reachable by name wherever a part file is expected (`jawgen design videotape-lever`).
"""
from __future__ import annotations

import shutil
import sys
from pathlib import Path

from ..part import PartError, part_file, shipped_parts
from ._args import common_options

try:
    import tomllib
except ImportError:  # Python < 3.11
    import tomli as tomllib


def _summary(path: Path) -> tuple[str, str, str]:
    """(units, kind "outline" or "mesh", the file's first comment line) of a part file, not built."""
    text = path.read_text(encoding="utf-8")
    data = tomllib.loads(text)
    first = next((ln.lstrip("# ").strip() for ln in text.splitlines() if ln.startswith("#")), "")
    if first.startswith(f"{path.stem}:"):
        first = first[len(path.stem) + 1:].strip()
    return str(data.get("units", "?")), "mesh" if "mesh" in data else "outline", first


def _companions(path: Path) -> list[Path]:
    """Files a part file refers to by a relative path (its `mesh`), relative to the part file's folder."""
    mesh = tomllib.loads(path.read_text(encoding="utf-8")).get("mesh")
    if isinstance(mesh, str) and not Path(mesh).is_absolute() and ".." not in Path(mesh).parts:
        return [Path(mesh)]
    return []


def cmd_parts_list(args) -> int:
    parts = shipped_parts()
    if not parts:
        print("jawgen: no shipped parts found (a broken install? reinstall jawgen)", file=sys.stderr)
        return 1
    width = max(map(len, parts))
    for name, path in parts.items():
        units, kind, about = _summary(path)
        print(f"{name:<{width}}  {units:<2}  {kind:<7}  {about if len(about) <= 80 else about[:79] + '…'}")
    print(
        f"\n{len(parts)} shipped parts in {next(iter(parts.values())).parent}; `jawgen design NAME` designs "
        f"one, `jawgen parts copy NAME [DIR]` copies one out to edit",
        file=sys.stderr,
    )
    return 0


def cmd_parts_copy(args) -> int:
    shipped = shipped_parts()
    name = args.name[:-5] if args.name.endswith(".toml") else args.name
    if name not in shipped:
        part_file(name)  # raises PartError naming the closest shipped parts
        raise PartError("name", f"{args.name} is a file, not a shipped part; `jawgen parts` lists those")
    src = shipped[name]
    dest = Path(args.dir)
    files = [Path(src.name)] + _companions(src)
    clash = [str(dest / f) for f in files if (dest / f).exists()]
    if clash:
        raise PartError("output", f"{', '.join(clash)} already exist(s); choose another folder or remove "
                                  f"them first")
    if dest.exists() and not dest.is_dir():
        raise PartError("output", f"{dest} is not a folder; choose a folder to copy the part into")
    try:
        for f in files:
            (dest / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(src.parent / f, dest / f)
    except OSError as exc:
        raise PartError(
            "output", f"cannot write into {dest}: {exc.strerror or exc}; choose another folder"
        ) from exc
    copied = ", ".join(str(dest / f) for f in files)
    print(f"copied {copied}; edit it, then `jawgen design {dest / src.name}`")
    return 0


DESCRIPTION = (
    "The parts shipped with jawgen. Any command that takes a part file also takes a shipped part's "
    "name (e.g. `jawgen design videotape-lever`)."
)


def parts_arguments(p) -> None:
    """`jawgen parts [list | copy NAME [DIR]]`: the actions are sub-commands of their own."""
    p.set_defaults(func=cmd_parts_list)
    common = common_options()
    ps = p.add_subparsers(dest="parts_command", metavar="ACTION")
    ps.add_parser("list", parents=[common], help="list the shipped parts (the default)").set_defaults(
        func=cmd_parts_list)
    c = ps.add_parser("copy", parents=[common],
                      help="copy a shipped part (and its mesh) into a folder to edit")
    c.add_argument("name", help="shipped part name, e.g. videotape-lever")
    c.add_argument("dir", nargs="?", default=".", help="folder to copy into (default: the current folder)")
    c.set_defaults(func=cmd_parts_copy)
