"""`jawgen batch DIR -o OUTDIR`: every part file of a folder through the pipeline, in parallel (a thin wrapper
of `jawgen.batch.run_batch`); a progress bar on stderr, a summary table, OUTDIR/summary.csv."""
from __future__ import annotations

import argparse
import sys

from ..batch import BatchError, part_files, run_batch
from ._output import EXIT_BAD_INPUT, emit_json, log
from ._output import row_progress_bar as progress_bar

DESCRIPTION = (
    "Run `jawgen design` for every *.toml part file in FOLDER (sorted, not recursive), each into "
    "OUTDIR/<part name>/, in N worker processes or on a Dask cluster. One part's failure does not stop "
    "the others. Prints a summary table and writes OUTDIR/summary.csv."
)
EPILOG = (
    "Exit code: the worst part's — 0 all ok, 1 a part with no design or a failed check, 2 a bad part file, "
    "3 an internal error."
)


def _jobs(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        n = -1
    if n < 0:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 0 (0 = all cores), got {text!r}")
    return n


def _num(v) -> str:
    return "—" if v is None else f"{v:.4g}"


def _yes(v) -> str:
    return "—" if v is None else ("yes" if v else "NO")


def summary_table(rows, width: int = 60) -> str:
    """The summary as an aligned text table (messages shortened to `width` characters; summary.csv has them
    all)."""
    head = ("part", "feasible", "dA", "dA'", "dB", "dB'", "units", "checks", "time s", "status", "message")
    body = []
    for r in rows:
        msg = r.message if len(r.message) <= width else r.message[: width - 1] + "…"
        body.append((r.part, _yes(r.feasible), _num(r.d_A), _num(r.d_A_prime), _num(r.d_B), _num(r.d_B_prime),
                     r.units or "—", _yes(r.checks_ok), f"{r.time_s:.2f}", r.status, msg))
    cols = list(zip(head, *body, strict=True))  # every row has a cell per column
    w = [max(len(c) for c in col) for col in cols]
    fmt = lambda cells: "  ".join(c.ljust(n) for c, n in zip(cells, w, strict=True)).rstrip()  # noqa: E731
    return "\n".join([fmt(head), fmt(["-" * n for n in w])] + [fmt(b) for b in body])


def cmd_batch(args) -> int:
    try:
        files = part_files(args.folder)
        if not files:
            raise BatchError(f"no *.toml part files in {args.folder}")
        show = not args.quiet
        res = run_batch(files, args.output, jobs=args.jobs, dask=args.dask,
                        progress=progress_bar(sys.stderr) if show else None,
                        jaws=args.jaws, report=not args.no_report, robust=not args.no_robustness,
                        strict=args.strict, shared_fs=args.shared_fs)
    except (BatchError, ImportError) as exc:
        print(f"jawgen: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    for r in res.rows:
        if r.warnings and r.status != "bad input":
            print(f"jawgen: {r.file}: warning: {r.warnings}", file=sys.stderr)
        if r.exit_code >= EXIT_BAD_INPUT:
            print(f"jawgen: {r.file}: {r.status}: {r.message}", file=sys.stderr)
    if args.json:
        emit_json(res.to_dict())
    else:
        n_ok = sum(r.exit_code == 0 for r in res.rows)
        print(summary_table(res.rows))  # the result: printed even with -q
        log(args, f"{n_ok}/{len(res.rows)} parts ok in {res.total_s:.1f} s; wrote {res.summary_csv} "
                  f"(exit {res.exit_code})")
    return res.exit_code


def batch_arguments(b) -> None:
    b.add_argument("folder", help="folder holding the part files (*.toml)")
    b.add_argument(
        "-o", "--output", required=True, help="output folder (one sub-folder per part, summary.csv)"
    )
    b.add_argument("-j", "--jobs", type=_jobs, default=1,
                   help="worker processes (default 1; 0 = all cores; with --dask local the worker count)")
    b.add_argument(
        "--dask",
        metavar="ADDRESS",
        help="run on a Dask cluster at ADDRESS (tcp://host:8786), or 'local' for a new LocalCluster "
        "(pip install 'jawgen[dask]'); each part's folder comes back to this process, which "
        "writes OUTDIR",
    )
    b.add_argument(
        "--shared-fs",
        action="store_true",
        help="with --dask: the workers write OUTDIR themselves (it must be on a disk every worker sees "
        "under the same path)",
    )
    b.add_argument("--jaws", choices=("tips", "swept", "both", "none"), default="both",
                   help="jaw styles to build (default both)")
    b.add_argument("--no-report", action="store_true", help="skip report.html and grasp.gif")
    b.add_argument(
        "--no-robustness", action="store_true", help="skip the uncertainty analysis of each design"
    )
    b.add_argument("--json", action="store_true", help="print the batch result as JSON only")
    b.add_argument("--strict", action="store_true",
                   help="a part file with an unknown key (a likely typo) is a bad-input row, not designed")
