"""The CLI's one output helper: exit codes, progress and summaries (`log`), the JSON result (`emit_json`), and
the text progress bars of the slow commands.  Private to the `jawgen.cli` package."""
from __future__ import annotations

import json
import sys
import time

EXIT_OK, EXIT_NO_DESIGN, EXIT_BAD_INPUT = 0, 1, 2
EXIT_INTERNAL, EXIT_INTERRUPTED = 3, 130


def log(args, msg: str, level: int = 1) -> None:
    """Progress and summaries on stderr (when --json) or stdout; -q keeps level 0 (the result), -v adds 2."""
    verbosity = 1 + args.verbose - (1 if args.quiet else 0)
    if level <= verbosity:
        print(msg, file=sys.stderr if getattr(args, "json", False) else sys.stdout)


def emit_json(obj) -> None:
    """The command's result as indented JSON on stdout (no NaN: JSON readers refuse it)."""
    print(json.dumps(obj, indent=2, sort_keys=False, allow_nan=False))


def error(msg: str) -> None:
    """One `jawgen: error: ...` line on stderr (the message names the field and the fix)."""
    print(f"jawgen: error: {msg}", file=sys.stderr)


def delayed_progress_bar(stream=None, delay: float = 3.0, width: int = 24):
    """A `progress(done, total, label)` callback for the slow steps of a run (the 3D-sweep jaws): nothing for
    the first `delay` seconds, then a text bar on `stream` (stderr), redrawn in place on a terminal and
    printed every 10 % (as a line) otherwise (logs, CI). Ends its line when done == total."""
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


def row_progress_bar(stream=None, width: int = 24):
    """A `progress(done, total, row)` callback drawing a text bar on `stream` (stderr): redrawn in place on a
    terminal, one line per finished part otherwise (logs, CI)."""
    stream = stream or sys.stderr
    tty = hasattr(stream, "isatty") and stream.isatty()
    t0 = time.perf_counter()
    state = {"len": 0}

    def update(done: int, total: int, row) -> None:
        filled = width * done // max(total, 1)
        what = "" if row is None else f"  {row.part}: {row.status}"
        elapsed = time.perf_counter() - t0
        line = f"[{'#' * filled}{'.' * (width - filled)}] {done}/{total}  {elapsed:.1f} s{what}"
        if tty:
            stream.write("\r" + line.ljust(state["len"]) + ("\n" if done == total else ""))
            state["len"] = len(line)
        elif row is not None:
            stream.write(line + "\n")
        stream.flush()

    return update
