"""`jawgen design PART`: the whole pipeline for one part (a thin wrapper of `jawgen.pipeline.run`):
design.json, the jaws, checks and report in DIR, a summary on stdout."""
from __future__ import annotations

import json
import sys
from pathlib import Path

from ..part import PartError
from ..pipeline import run
from ._args import add_strict, load_part_checked
from ._output import delayed_progress_bar as progress_bar
from ._output import emit_json, log
from .poses import add_design_flags, part_for_design

__all__ = ["DESCRIPTION", "cmd_design", "design_arguments", "progress_bar"]

DESCRIPTION = (
    "Toppling analysis, tip design, jaw solids, checks and report for one part. Writes DIR/design.json "
    "(and jaws, checks.json, report.html) into a temporary folder and moves it into place."
)


def _fmt_tips(tips: dict, units: str) -> str:
    return (
        f"dA = {tips['d_A']:.4g}, dA' = {tips['d_A_prime']:.4g}, dB = {tips['d_B']:.4g}, "
        f"dB' = {tips['d_B_prime']:.4g}, xAB = {tips['x_AB']:.4g}, xA'B' = {tips['x_A_prime_B_prime']:.4g} "
        f"({units})"
    )


def cmd_design(args) -> int:
    part = part_for_design(args) or load_part_checked(args.part, args.strict)
    for name, value in (("d_A", args.d_A), ("d_A_prime", args.d_A_prime)):
        if value is not None and not (value > 0 and value < float("inf")):
            raise PartError(name, f"--{name.replace('_', '-')} {value}: a tip height above the table, > 0 "
                                  f"({part.units})")
    out = Path(args.output) if args.output else Path("out") / part.name
    try:
        if out.exists() and (
            not out.is_dir() or (any(out.iterdir()) and not (out / "design.json").is_file())
        ):
            # never replace something that is not jawgen output (a file, or a folder of the user's)
            raise PartError(
                "output",
                f"{out} exists and is not a jawgen output folder (no design.json in it); "
                f"choose a new or empty folder with -o",
            )
        show = args.sweep == "3d" and not args.quiet and not args.json  # the 3D-sweep jaws take a while
        res = run(part, out, jaws=args.jaws, report=not args.no_report, verify=args.verify, sweep=args.sweep,
                  simulate_with=args.simulate_with, robust=not args.no_robustness, d_A=args.d_A,
                  d_A_prime=args.d_A_prime, alternative=args.alternative,
                  progress=progress_bar(sys.stderr) if show else None)
    except OSError as exc:
        raise PartError(
            "output", f"cannot write {out}: {exc.strerror or exc}; choose another folder with -o"
        ) from exc
    doc = json.loads((out / "design.json").read_text())
    if args.json:
        emit_json(doc)
    else:
        if doc["feasible"]:
            rb = {True: " (robust)", False: " (NOT robust: see design.json robustness)", None: ""}[
                doc.get("robust")
            ]
            log(args, f"{part.name}: design found{rb} — {_fmt_tips(doc['tips'], doc['units'])}", 0)
            m = doc["margins"]
            log(args, "  margins: " + ", ".join(f"{k} {v:.4g}" for k, v in m.items() if v is not None))
            log(
                args,
                f"  tolerance: ±{doc.get('tolerance') or 0.0:.4g} {doc['units']} on dA, dA', dB, dB', xAB, "
                f"xA'B' at once (docs/tolerance.md)",
            )
            log(
                args,
                f"  contact edges: A {doc['contact_edges']['A']}, A' {doc['contact_edges']['A_prime']}, "
                f"B e{doc['contact_edges']['B']}, B' e{doc['contact_edges']['B_prime']}; "
                f"{len(doc['alternatives'])} alternatives",
            )
        else:
            log(args, f"{part.name}: no compensatory grasp to {doc['target_angle_deg']:.2f}°", 0)
            for r in doc["reasons"]:
                log(args, f"  - {r}", 0)
        if doc.get("dropped_points"):
            log(args, f"  note: {doc['dropped_points']} outline point(s) inside the convex hull or collinear "
                      f"were dropped (the design is for the hull)")
        log(args, f"  wrote {out}/ ({len(res.files)} files, {res.timings.get('total', 0):.2f} s)")
    for note in res.notes:  # on stderr with --json
        log(args, f"  note: {note}")
    for m in res.messages:
        print(f"jawgen: {m}", file=sys.stderr)
    return res.exit_code




def design_arguments(d) -> None:
    d.add_argument("part", help="part file (.toml)")
    d.add_argument("-o", "--output", help="output folder (default out/<part name>/)")
    d.add_argument("--jaws", choices=("tips", "swept", "both", "none"), default="both",
                   help="jaw styles to build (default both)")
    d.add_argument("--no-report", action="store_true", help="skip report.html and grasp.gif")
    d.add_argument("--verify", action="store_true", help="also simulate the grasp (needs jawgen[sim])")
    d.add_argument("--sweep", choices=("2d", "3d"), default="2d", help="cut the jaws from the 2D or 3D sweep")
    d.add_argument("--simulate-with", choices=("capsules", "jaws"), default="capsules",
                   help="with --verify: tips as capsules, or the generated jaw meshes")
    d.add_argument(
        "--no-robustness",
        action="store_true",
        help="skip the uncertainty analysis (friction ranges, ε, COM disc); design.json then has no "
        "`robust` flag",
    )
    d.add_argument("--d-A", dest="d_A", type=float, help="pin the toppling-tip height dA (part units)")
    d.add_argument("--d-A-prime", dest="d_A_prime", type=float,
                   help="pin the constraining-tip height dA' (part units)")
    d.add_argument(
        "--alternative",
        type=int,
        metavar="K",
        help="build the K-th of the ranked designs (0 the best; design.json lists the alternatives)",
    )
    d.add_argument("--json", action="store_true", help="print design.json only")
    add_strict(d)
    add_design_flags(d)
