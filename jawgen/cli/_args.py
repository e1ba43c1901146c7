"""Flags several commands share: -q/-v (`common_options`), and loading a part file on the command line: its
warnings (unknown keys) on stderr, and `--strict`, which makes them bad input (exit 2).  The library returns
the warnings (`Part.warnings`); only the CLI prints them.  Private to the `jawgen.cli` package."""
from __future__ import annotations

import argparse
import sys

from ..part import Part, PartError, load_part


def common_options() -> argparse.ArgumentParser:
    """The parent parser of every sub-command: -q and -v, accepted after the command too.  Their defaults are
    SUPPRESSed, so that `jawgen -q CMD` is not reset by CMD's defaults."""
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS,
                        help="print only errors and the result")
    common.add_argument("-v", "--verbose", action="count", default=argparse.SUPPRESS,
                        help="more detail (repeat for tracebacks)")
    return common


def add_strict(parser) -> None:
    """The `--strict` flag of a command that loads a part file."""
    parser.add_argument("--strict", action="store_true",
                        help="an unknown part-file key (a likely typo) is an error, exit 2, not a warning")


def strict_error(part: Part) -> PartError:
    """The bad-input error `--strict` raises for a part with warnings: the first unknown key's field, all
    listed."""
    return warnings_error(part.warnings)


def warnings_error(warnings) -> PartError:
    """The bad-input error `--strict` raises for a sequence of PartWarning: the first one's field, all
    listed."""
    listed = "; ".join(str(w) for w in warnings)
    return PartError(warnings[0].field, f"--strict refuses unknown part-file keys: {listed}")


def report_warnings(warnings, strict: bool) -> None:
    """Print each PartWarning to stderr; with `strict`, any warning raises PartError instead (exit 2)."""
    if strict and warnings:
        raise warnings_error(warnings)
    for w in warnings:
        print(f"jawgen: warning: {w}", file=sys.stderr)


def load_part_checked(path, strict: bool) -> Part:
    """load_part, printing each PartWarning to stderr; with `strict`, a part with warnings raises
    PartError."""
    part = load_part(path)
    report_warnings(part.warnings, strict)
    return part
