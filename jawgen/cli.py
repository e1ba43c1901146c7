"""The `jawgen` command line: a thin layer over the library API.

Exit codes: 0 success; 1 a valid part with no design (or a failed check / verification), with reasons; 2 bad input
(the message names the field and the fix).  Errors go to standard error; with --json, standard output carries only the
JSON result.
"""
from __future__ import annotations

import argparse
import functools
import json
import sys
from pathlib import Path

from .cli_part import add_strict, load_part_checked
from .environment import version_report
from .part import PartError
from .reproducible import source_date

EXIT_OK, EXIT_NO_DESIGN, EXIT_BAD_INPUT = 0, 1, 2


class _VersionAction(argparse.Action):
    """--version: jawgen's and its libraries' versions, Python and the platform (for bug reports)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, help=None):
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        print(version_report())
        parser.exit()


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # usage errors are bad input: exit 2 with one clear line
        self.print_usage(sys.stderr)
        print(f"jawgen: error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)


def _log(args, msg: str, level: int = 1):
    """Progress and summaries on stderr (when --json) or stdout; -q keeps level 0 (the result), -v adds 2."""
    verbosity = 1 + args.verbose - (1 if args.quiet else 0)
    if level <= verbosity:
        print(msg, file=sys.stderr if getattr(args, "json", False) else sys.stdout)


def _emit_json(obj):
    print(json.dumps(obj, indent=2, sort_keys=False, allow_nan=False))


# ----------------------------------------------------------------------------------------------------------------

def cmd_analyze(args) -> int:
    from .mechanics.analysis import analyze

    part = load_part_checked(args.part, args.strict)
    res = analyze(part, d_A_prime=args.d_A_prime)
    d = res.to_dict()
    if args.json:
        _emit_json(d)
    else:
        u = part.units
        _log(args, f"{part.name}: {len(part.geometry.vertices)} hull vertices ({u}), toppling "
                   f"{d['direction']} to {d['target_angle_deg']:.2f}°", 0)
        if d["dropped_points"]:
            _log(args, f"  note: {d['dropped_points']} outline point(s) inside the convex hull or collinear were "
                       f"dropped")
        piv = ", ".join(f"v{p['vertex']} [{p['from_deg']:.1f}°, {p['to_deg']:.1f}°)" for p in d["pivots"])
        _log(args, f"  pivots: {piv}")
        _log(args, f"  stable at {', '.join(f'{a:.2f}°' for a in d['stable_angles_deg'])}; "
                   f"θt = {d['theta_t_deg']:.2f}°, θn = {d['theta_n_deg']:.2f}°")
        _log(args, f"  jaw drive: {d['drive']} (the verdicts assume it; [gripper] drive)")
        for c in d["candidates"]:
            feas = ", ".join(f"[{lo:.4g}, {hi:.4g}]" for lo, hi in c["feasible_d_A"]) or "none"
            tag = " (requested)" if c["requested"] else ""
            edge = f"e{c['edge']}" if c["edge"] else "—"
            _log(args, f"  dA' = {c['d_A_prime']:.4g} {u} on {edge}{tag}: feasible dA {feas}")
        if not d["feasible"]:
            _log(args, "  no toppling-tip height works for any A' candidate (see `jawgen plot-graph`)")
    return EXIT_OK if res.feasible else EXIT_NO_DESIGN


def cmd_plot_graph(args) -> int:
    from .mechanics.analysis import analyze
    from .plots import toppling_graph_figure

    part = load_part_checked(args.part, args.strict)
    res = analyze(part, d_A_prime=args.d_A_prime)
    cand = None
    if args.d_A_prime:
        want = args.d_A_prime[-1]
        cand = min(res.candidates, key=lambda c: abs(c.d_A_prime - want))
    fig = toppling_graph_figure(res, cand, d_A=args.d_A)
    out = Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".tmp")
    fig.savefig(tmp, format=out.suffix.lstrip(".") or "png")
    tmp.replace(out)
    _log(args, f"wrote {out}")
    return EXIT_OK


# ----------------------------------------------------------------------------------------------------------------

def build_parser() -> argparse.ArgumentParser:
    top = argparse.ArgumentParser(add_help=False)
    top.add_argument("-q", "--quiet", action="store_true", help="print only errors and the result")
    top.add_argument("-v", "--verbose", action="count", default=0, help="more detail (repeat for tracebacks)")
    # the subcommands accept the same flags; SUPPRESS keeps `jawgen -q CMD` from being reset by CMD's defaults
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS,
                        help="print only errors and the result")
    common.add_argument("-v", "--verbose", action="count", default=argparse.SUPPRESS,
                        help="more detail (repeat for tracebacks)")
    p = _Parser(prog="jawgen", description="Design gripper jaws that re-orient a part while they grasp it.",
                parents=[top],
                epilog="Exit codes: 0 ok, 1 no design / failed check (reasons printed), 2 bad input.")
    p.add_argument("--version", action=_VersionAction,
                   help="print the versions of jawgen, its libraries, Python and the platform")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    a = sub.add_parser("analyze", parents=[common], help="constrained toppling analysis of a part",
                       description="Pivots, stable orientations, θt, θn and the feasible toppling-tip heights dA for "
                                   "each constraining-tip height dA' (paper Section 4).")
    a.add_argument("part", help="part file (.toml)")
    a.add_argument("--json", action="store_true", help="print JSON only")
    a.add_argument("--d-A-prime", dest="d_A_prime", type=float, action="append",
                   help="also analyse this constraining-tip height (part units); repeatable")
    add_strict(a)
    a.set_defaults(func=cmd_analyze)

    g = sub.add_parser("plot-graph", parents=[common], help="draw the constrained toppling graph",
                       description="Draw R, V_i, H_i, J_i over θ with the feasible dA band (the paper's Figure 7).")
    g.add_argument("part", help="part file (.toml)")
    g.add_argument("-o", "--output", required=True, help="image file to write (.png, .svg, .pdf)")
    g.add_argument("--d-A-prime", dest="d_A_prime", type=float, action="append",
                   help="constraining-tip height to draw (default: the candidate with the widest feasible band)")
    g.add_argument("--d-A", dest="d_A", type=float, help="draw this toppling-tip height")
    add_strict(g)
    g.set_defaults(func=cmd_plot_graph)

    _add_later_commands(sub, common)
    return p


def _add_later_commands(sub, common):
    """Commands of the design pipeline (registered here, implemented in jawgen.cli_design)."""
    try:
        from . import cli_design
    except ImportError:  # pragma: no cover
        return
    cli_design.register(sub, common)
    from . import cli_serve
    cli_serve.register(sub, common)


def _quiet_stdout():
    """Point stdout at /dev/null so that the interpreter's final flush into a closed pipe raises nothing."""
    import os

    try:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    except (OSError, ValueError):  # stdout is not a real file (a test's capture): nothing will be flushed
        pass


@functools.lru_cache(maxsize=1)
def _cached_parser() -> argparse.ArgumentParser:
    """The parser, built once per process: building it costs ~10 ms (argparse formats and translates every help
    string), which dominated the fuzz tests' in-process runs; parse_args leaves the parser unchanged."""
    return build_parser()


def main(argv=None) -> int:
    parser = _cached_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "command", None):
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    try:
        source_date()  # a malformed SOURCE_DATE_EPOCH is bad input, refused before a library trips on it
        code = int(args.func(args))
        sys.stdout.flush()                       # a closed pipe shows here, not in the interpreter's exit
        return code
    except BrokenPipeError:  # the reader closed the pipe (`| head -1`): end quietly, as other Unix tools do
        _quiet_stdout()
        return EXIT_OK
    except PartError as exc:
        print(f"jawgen: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("jawgen: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # an internal error: say so plainly; the traceback only with -vv
        if args.verbose >= 2:
            raise
        print(f"jawgen: internal error: {type(exc).__name__}: {exc} (run with -vv for the traceback; please "
              f"report it with the output of `jawgen --version`)", file=sys.stderr)
        return 3


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
