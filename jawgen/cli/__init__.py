"""The `jawgen` command line: a thin layer over the library API.

Exit codes: 0 success; 1 a valid part with no design (or a failed check / verification), with reasons; 2 bad
input (the message names the field and the fix).  Errors go to standard error; with --json, standard output
carries only the JSON result.

The commands are the rows of `COMMANDS` (name, the function that runs it, the function that adds its flags,
its help); each lives in a module of this package that calls the library.  Output goes through `_output` only.
"""
from __future__ import annotations

import argparse
import functools
import os
import sys
from dataclasses import dataclass
from typing import Callable

from ..environment import version_report
from ..part import PartError
from ..reproducible import source_date
from . import analyze, batch, check, design, parts, poses, serve, verify
from ._args import common_options
from ._output import EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_INTERRUPTED, EXIT_NO_DESIGN, EXIT_OK, error

__all__ = ["COMMANDS", "Command", "EXIT_BAD_INPUT", "EXIT_NO_DESIGN", "EXIT_OK", "build_parser", "main"]


@dataclass(frozen=True)
class Command:
    """One `jawgen` sub-command: its name, `run(args) -> exit code`, `add_arguments(parser)` (its flags), the
    one-line help of `jawgen --help`, and the longer description (and epilog) of `jawgen NAME --help`."""

    name: str
    run: Callable[[argparse.Namespace], int]
    add_arguments: Callable[[argparse.ArgumentParser], None]
    help: str
    description: str | None = None
    epilog: str | None = None


#: every command, in the order `jawgen --help` lists them
COMMANDS = (
    Command("analyze", analyze.cmd_analyze, analyze.analyze_arguments,
            "constrained toppling analysis of a part", analyze.ANALYZE_DESCRIPTION),
    Command("plot-graph", analyze.cmd_plot_graph, analyze.plot_graph_arguments,
            "draw the constrained toppling graph", analyze.PLOT_GRAPH_DESCRIPTION),
    Command("design", design.cmd_design, design.design_arguments,
            "design the tips and jaws of a part and write out/<part>/", design.DESCRIPTION),
    Command("check", check.cmd_check, check.check_arguments,
            "check a design folder: its files, then every check", check.DESCRIPTION),
    Command("verify", verify.cmd_verify, verify.verify_arguments,
            "simulate a design with MuJoCo (pip install 'jawgen[sim]')", verify.DESCRIPTION),
    Command("poses", poses.cmd_poses, poses.poses_arguments,
            "stable poses of a mesh and feasible re-orientations", poses.DESCRIPTION),
    Command("batch", batch.cmd_batch, batch.batch_arguments,
            "design every part file of a folder (in parallel)", batch.DESCRIPTION, batch.EPILOG),
    Command("parts", parts.cmd_parts_list, parts.parts_arguments,
            "list the shipped parts, or copy one out to edit", parts.DESCRIPTION),
    Command("serve", serve.cmd_serve, serve.serve_arguments,
            "the design tool in a browser (needs jawgen[web])", serve.DESCRIPTION),
)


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


def build_parser() -> argparse.ArgumentParser:
    """The `jawgen` argument parser: the global flags, then one sub-parser per row of COMMANDS."""
    top = argparse.ArgumentParser(add_help=False)
    top.add_argument("-q", "--quiet", action="store_true", help="print only errors and the result")
    top.add_argument("-v", "--verbose", action="count", default=0, help="more detail (repeat for tracebacks)")
    common = common_options()
    p = _Parser(prog="jawgen", description="Design gripper jaws that re-orient a part while they grasp it.",
                parents=[top],
                epilog="Exit codes: 0 ok, 1 no design / failed check (reasons printed), 2 bad input.")
    p.add_argument("--version", action=_VersionAction,
                   help="print the versions of jawgen, its libraries, Python and the platform")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for command in COMMANDS:
        parser = sub.add_parser(command.name, parents=[common], help=command.help,
                                description=command.description, epilog=command.epilog)
        command.add_arguments(parser)
        parser.set_defaults(func=command.run)
    return p


def _quiet_stdout():
    """Point stdout at /dev/null so that the interpreter's final flush into a closed pipe raises nothing."""
    try:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    except (OSError, ValueError):  # stdout is not a real file (a test's capture): nothing will be flushed
        pass


@functools.lru_cache(maxsize=1)
def _parser() -> argparse.ArgumentParser:
    """The parser, built once per process: building it costs ~10 ms (argparse formats every help string),
    which dominated the tests' in-process runs; parse_args leaves the parser unchanged."""
    return build_parser()


def main(argv=None) -> int:
    """Run `jawgen ARGV...` and return its exit code (see the module docstring)."""
    parser = _parser()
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
        error(str(exc))
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("jawgen: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as exc:  # an internal error: say so plainly; the traceback only with -vv
        if args.verbose >= 2:
            raise
        print(f"jawgen: internal error: {type(exc).__name__}: {exc} (run with -vv for the traceback; please "
              f"report it with the output of `jawgen --version`)", file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
