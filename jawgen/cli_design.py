"""The pipeline commands of the `jawgen` CLI: design, check, verify, poses, batch (thin wrappers of the library)."""
from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from . import cli_poses
from .cli_part import add_strict, load_part_checked
from .part import PartError


def _cli():
    from . import cli

    return cli


def _fmt_tips(tips: dict, units: str) -> str:
    return (f"dA = {tips['d_A']:.4g}, dA' = {tips['d_A_prime']:.4g}, dB = {tips['d_B']:.4g}, "
            f"dB' = {tips['d_B_prime']:.4g}, xAB = {tips['x_AB']:.4g}, xA'B' = {tips['x_A_prime_B_prime']:.4g} "
            f"({units})")


def progress_bar(stream=None, delay: float = 3.0, width: int = 24):
    """A `progress(done, total, label)` callback for the slow steps of a run (the 3D-sweep jaws): nothing for the
    first `delay` seconds, then a text bar on `stream` (stderr), redrawn in place on a terminal and printed every
    10 % (as a line) otherwise (logs, CI). Ends its line when done == total."""
    stream = stream or sys.stderr
    tty = hasattr(stream, "isatty") and stream.isatty()
    t0 = time.perf_counter()
    state = {"len": 0, "tenth": -1}

    def update(done: int, total: int, label: str) -> None:
        elapsed = time.perf_counter() - t0
        if elapsed < delay and not state["len"]:
            return
        filled = width * done // max(total, 1)
        line = f"[{'#' * filled}{'.' * (width - filled)}] {done}/{total}  {elapsed:.1f} s  {label}"
        tenth = 10 * done // max(total, 1)
        if tty:
            stream.write("\r" + line.ljust(state["len"]) + ("\n" if done >= total else ""))
        elif tenth != state["tenth"] or done >= total:
            stream.write(line + "\n")
        else:
            return
        state["len"], state["tenth"] = (0 if done >= total else max(len(line), 1)), tenth
        stream.flush()

    return update


def cmd_design(args) -> int:
    from .pipeline import run

    cli = _cli()
    part = cli_poses.part_for_design(args) or load_part_checked(args.part, args.strict)
    for name, value in (("d_A", args.d_A), ("d_A_prime", args.d_A_prime)):
        if value is not None and not (value > 0 and value < float("inf")):
            raise PartError(name, f"--{name.replace('_', '-')} {value}: a tip height above the table, > 0 "
                                  f"({part.units})")
    out = Path(args.output) if args.output else Path("out") / part.name
    try:
        if out.exists() and (not out.is_dir() or (any(out.iterdir()) and not (out / "design.json").is_file())):
            # never replace something that is not jawgen output (a file, or a folder of the user's)
            raise PartError("output", f"{out} exists and is not a jawgen output folder (no design.json in it); "
                                      f"choose a new or empty folder with -o")
        show = args.sweep == "3d" and not args.quiet and not args.json  # the 3D-sweep jaws take a while
        res = run(part, out, jaws=args.jaws, report=not args.no_report, verify=args.verify, sweep=args.sweep,
                  simulate_with=args.simulate_with, robust=not args.no_robustness, d_A=args.d_A,
                  d_A_prime=args.d_A_prime, alternative=args.alternative,
                  progress=progress_bar(sys.stderr) if show else None)
    except OSError as exc:
        raise PartError("output", f"cannot write {out}: {exc.strerror or exc}; choose another folder with -o")
    doc = json.loads((out / "design.json").read_text())
    if args.json:
        cli._emit_json(doc)
    else:
        if doc["feasible"]:
            rb = {True: " (robust)", False: " (NOT robust: see design.json robustness)", None: ""}[doc.get("robust")]
            cli._log(args, f"{part.name}: design found{rb} — {_fmt_tips(doc['tips'], doc['units'])}", 0)
            m = doc["margins"]
            cli._log(args, "  margins: " + ", ".join(f"{k} {v:.4g}" for k, v in m.items() if v is not None))
            cli._log(args, f"  tolerance: ±{doc.get('tolerance') or 0.0:.4g} {doc['units']} on dA, dA', dB, dB', xAB, "
                           f"xA'B' at once (docs/tolerance.md)")
            cli._log(args, f"  contact edges: A {doc['contact_edges']['A']}, A' {doc['contact_edges']['A_prime']}, "
                           f"B e{doc['contact_edges']['B']}, B' e{doc['contact_edges']['B_prime']}; "
                           f"{len(doc['alternatives'])} alternatives")
        else:
            cli._log(args, f"{part.name}: no compensatory grasp to {doc['target_angle_deg']:.2f}°", 0)
            for r in doc["reasons"]:
                cli._log(args, f"  - {r}", 0)
        if doc.get("dropped_points"):
            cli._log(args, f"  note: {doc['dropped_points']} outline point(s) inside the convex hull or collinear "
                           f"were dropped (the design is for the hull)")
        cli._log(args, f"  wrote {out}/ ({len(res.files)} files, {res.timings.get('total', 0):.2f} s)")
    for note in res.notes:  # on stderr with --json
        cli._log(args, f"  note: {note}")
    for m in res.messages:
        print(f"jawgen: {m}", file=sys.stderr)
    return res.exit_code


def register(sub, common):
    d = sub.add_parser("design", parents=[common], help="design the tips and jaws of a part and write out/<part>/",
                       description="Toppling analysis, tip design, jaw solids, checks and report for one part. "
                                   "Writes DIR/design.json (and jaws, checks.json, report.html) into a temporary "
                                   "folder and moves it into place.")
    d.add_argument("part", help="part file (.toml)")
    d.add_argument("-o", "--output", help="output folder (default out/<part name>/)")
    d.add_argument("--jaws", choices=("tips", "swept", "both", "none"), default="both",
                   help="jaw styles to build (default both)")
    d.add_argument("--no-report", action="store_true", help="skip report.html and grasp.gif")
    d.add_argument("--verify", action="store_true", help="also simulate the grasp (needs jawgen[sim])")
    d.add_argument("--sweep", choices=("2d", "3d"), default="2d", help="cut the jaws from the 2D or 3D sweep")
    d.add_argument("--simulate-with", choices=("capsules", "jaws"), default="capsules",
                   help="with --verify: tips as capsules, or the generated jaw meshes")
    d.add_argument("--no-robustness", action="store_true",
                   help="skip the uncertainty analysis (friction ranges, ε, COM disc); design.json then has no "
                        "`robust` flag")
    d.add_argument("--d-A", dest="d_A", type=float, help="pin the toppling-tip height dA (part units)")
    d.add_argument("--d-A-prime", dest="d_A_prime", type=float,
                   help="pin the constraining-tip height dA' (part units)")
    d.add_argument("--alternative", type=int, metavar="K",
                   help="build the K-th of the ranked designs (0 the best; design.json lists the alternatives)")
    d.add_argument("--json", action="store_true", help="print design.json only")
    add_strict(d)
    cli_poses.add_design_flags(d)
    d.set_defaults(func=cmd_design)
    _register_more(sub, common)


def _register_more(sub, common):
    """Further commands; each registers only if its module is present."""
    for name in ("check", "verify", "poses", "batch", "parts"):
        try:
            mod = __import__(f"jawgen.cli_{name}", fromlist=["register"])
        except ImportError:
            continue
        mod.register(sub, common)
