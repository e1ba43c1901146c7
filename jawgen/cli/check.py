"""`jawgen check out/<part>/`: check a written design folder, file by file (a thin wrapper of
`jawgen.folder_check.check_folder`)."""
from __future__ import annotations

from pathlib import Path

from .. import folder_check
from ..folder_check import check_folder
from ._output import EXIT_BAD_INPUT, EXIT_NO_DESIGN, EXIT_OK, emit_json, error, log

#: the command's --help text: the library module's description of what is checked
DESCRIPTION = folder_check.__doc__.split("\n\n")[1] if folder_check.__doc__ else None


def check_arguments(c) -> None:
    c.add_argument("folder", help="a folder written by `jawgen design` (holds design.json and the jaw files)")
    c.add_argument("--rebuild", action="store_true",
                   help="a folder without file hashes (older jawgen): rebuild the jaws from design.json and "
                        "compare the STL volumes")
    c.add_argument("--json", action="store_true", help="print the check report as JSON only")


def cmd_check(args) -> int:
    folder = Path(args.folder)
    if not (folder / "design.json").is_file():
        error(f"folder: no design.json in {folder}; run `jawgen design PART -o {folder}`")
        return EXIT_BAD_INPUT
    try:
        report = check_folder(folder, rebuild=args.rebuild)
    except ValueError as exc:  # FolderError, PartError (design.json's part), values edited by hand: bad input
        error(f"folder: {exc}")
        return EXIT_BAD_INPUT
    res = report.to_dict()
    if args.json:
        emit_json(res)
    else:
        bad = [c for c in res["checks"] if not c["ok"]]
        log(args, f"{folder}: {len(res['checks'])} checks, {len(bad)} failed", 0)
        for c in bad:
            log(args, f"  FAILED {c['name']}: {c['message']}", 0)
    return EXIT_OK if res["ok"] else EXIT_NO_DESIGN
