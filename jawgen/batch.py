"""Batch runs: many part files through `jawgen.pipeline.run`, in parallel worker processes or on a Dask
cluster.

    from jawgen.batch import run_batch
    res = run_batch("parts/", "out/batch", jobs=2, report=False)     # or a list of part files
    res.exit_code, res.rows[0].status, res.summary_csv

Each part is designed into `out_root/<part name>/` exactly as `jawgen design PART -o out_root/<part name>`
would, and one row per part file is collected into a `BatchResult` and `out_root/summary.csv`. One part's
failure (a bad part file, no design, a failed check, an internal error, even a worker process that dies) is
recorded in its row and does not stop the others. The batch's exit code is the worst row's: 0 ok, 1 no design
/ failed check, 2 bad input, 3 internal error.

The part files are loaded (and validated) in the calling process first: bad input never reaches a worker, and
two files that name the same part (one output folder) are caught before anything is written. Workers receive
the loaded
`Part` and are long-lived: a `ProcessPoolExecutor`'s processes (or a Dask cluster's workers) import jawgen
once and run part after part, so the per-part cost is the design itself, not a Python start-up and imports.
"""
from __future__ import annotations

import csv
import hashlib
import importlib
import io
import json
import os
import shutil
import tempfile
import time
import uuid
from dataclasses import asdict, dataclass
from pathlib import Path

from . import pipeline
from .part import PartError, load_part

__all__ = ["BatchRow", "BatchResult", "BatchError", "DaskNotInstalledError", "SUMMARY_COLUMNS", "part_files",
           "run_one", "run_one_returning", "land_folder", "folder_problem", "run_batch", "summary_csv_text",
           "resolve_jobs"]

EXIT_OK, EXIT_NO_DESIGN, EXIT_BAD_INPUT, EXIT_INTERNAL = 0, 1, 2, 3

#: The columns of summary.csv, in this order (a contract: add columns at the end, rename none).
SUMMARY_COLUMNS = ("file", "part", "feasible", "d_A", "d_A_prime", "d_B", "d_B_prime", "units", "checks_ok",
                   "time_s", "exit_code", "status", "message", "x_AB", "x_A_prime_B_prime", "robust",
                   "tolerance",
                   "warnings")

_DASK_MISSING = "the Dask mode needs dask.distributed, an optional extra: pip install 'jawgen[dask]'"
_TIPS = ("d_A", "d_A_prime", "d_B", "d_B_prime")


class BatchError(ValueError):
    """The batch as a whole cannot run (no part files, a bad option, an unreachable Dask scheduler): bad
    input."""


class DaskNotInstalledError(ImportError):
    """The Dask mode was asked for but `dask.distributed` is not installed."""


@dataclass(frozen=True)
class BatchRow:
    """One part file's outcome (a row of summary.csv).

    `status` is one of "ok", "no design", "check failed", "failed" (e.g. physics verification), "bad input",
    "error" (an internal error or a worker that died); `exit_code` is what `jawgen design` would have returned
    for that file (0, 1, 2 or 3). Tip heights are in the part's `units` (None when there is no design);
    `checks_ok` is None when no jaws were built. `time_s` is the wall time spent on this part (loading +
    pipeline). x_AB,
    x_A_prime_B_prime: design.json's tip offsets (part units); robust: design.json's `robust` (None without
    the uncertainty analysis); tolerance: design.json's `tolerance` where the design records one (part units).
    `warnings`: the part file's PartWarnings (unknown keys), joined with "; "."""

    file: str
    part: str
    feasible: bool | None = None
    d_A: float | None = None
    d_A_prime: float | None = None
    d_B: float | None = None
    d_B_prime: float | None = None
    units: str = ""
    checks_ok: bool | None = None
    time_s: float = 0.0
    exit_code: int = EXIT_INTERNAL
    status: str = "error"
    message: str = ""
    x_AB: float | None = None
    x_A_prime_B_prime: float | None = None
    robust: bool | None = None
    tolerance: float | None = None
    warnings: str = ""

    def to_dict(self) -> dict:
        """The row as plain JSON-able values, keys in SUMMARY_COLUMNS order."""
        return asdict(self)


@dataclass(frozen=True)
class BatchResult:
    """A batch's rows (sorted by file name), its exit code (the worst row's), wall time (s), output folder and
    the summary.csv written (None when `summary=False`)."""

    rows: tuple
    exit_code: int
    total_s: float
    out_root: Path
    summary_csv: Path | None = None

    def to_dict(self) -> dict:
        """What `jawgen batch --json` prints."""
        return {"exit_code": self.exit_code, "total_s": round(self.total_s, 3),
                "out_root": str(self.out_root),
                "summary_csv": None if self.summary_csv is None else str(self.summary_csv),
                "rows": [r.to_dict() for r in self.rows]}


# ---- inputs ------------------------------------------------------------------------------------------------

def _sort_key(path: Path):
    return (path.name, str(path))


def part_files(folder) -> list[Path]:
    """The `*.toml` part files directly inside `folder`, sorted by file name (not recursive)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise BatchError(f"{folder} is not a folder; give the folder that holds the *.toml part files")
    return sorted((p for p in folder.glob("*.toml") if p.is_file()), key=_sort_key)


def _expand(paths) -> list[Path]:
    if isinstance(paths, (str, os.PathLike)):
        paths = [paths]
    out = []
    for p in map(Path, paths):
        out += part_files(p) if p.is_dir() else [p]
    return sorted(dict.fromkeys(out), key=_sort_key)


def resolve_jobs(jobs: int) -> int:
    """Worker count: `jobs` itself when > 0; 0 means every core this process may use."""
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 0:
        raise BatchError(f"jobs must be an integer >= 0 (0 = all cores), got {jobs!r}")
    if jobs > 0:
        return jobs
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover (not Linux)
        return max(1, os.cpu_count() or 1)


def _bad_input_row(path: Path, part: str, message: str, t0: float) -> BatchRow:
    return BatchRow(file=path.name, part=part, time_s=time.perf_counter() - t0, exit_code=EXIT_BAD_INPUT,
                    status="bad input", message=message)


def _error_row(path: Path, part: str, exc: BaseException, time_s: float = 0.0) -> BatchRow:
    return BatchRow(file=path.name, part=part, time_s=time_s, exit_code=EXIT_INTERNAL, status="error",
                    message=f"internal error: {type(exc).__name__}: {exc}")


def _warnings_text(part) -> str:
    return "; ".join(str(w) for w in part.warnings)


def _load_all(paths: list[Path], strict: bool = False) -> tuple[list, list[BatchRow]]:
    """Load every part file here: (tasks [(path, part, load_s)], bad-input rows).  A later file (in sorted
    order) whose part name another file already uses is bad input: both would write the same output folder;
    with `strict`, so is a part file with warnings (unknown keys)."""
    tasks, bad, owner = [], [], {}
    for path in paths:
        t0 = time.perf_counter()
        try:
            part = load_part(path, confine_mesh=True)  # a folder of part files may come from anyone
        except (ValueError, OSError) as exc:  # PartError is a ValueError (so is a mesh the loader rejects)
            bad.append(_bad_input_row(path, path.stem, str(exc), t0))
            continue
        except Exception as exc:
            bad.append(_error_row(path, path.stem, exc, time.perf_counter() - t0))
            continue
        key = part.name.casefold()
        if strict and part.warnings:
            bad.append(BatchRow(file=path.name, part=part.name, units=part.units,
                                time_s=time.perf_counter() - t0,
                                exit_code=EXIT_BAD_INPUT, status="bad input",
                                message=f"--strict refuses unknown part-file keys: {_warnings_text(part)}",
                                warnings=_warnings_text(part)))
        elif key == "summary.csv":
            bad.append(_bad_input_row(path, part.name, "name: 'summary.csv' is the batch summary's file "
                                                       "name; give the part another name", t0))
        elif key in owner:
            bad.append(_bad_input_row(path, part.name, f"name: {part.name!r} is also the name of "
                                                       f"{owner[key]} and each part in a batch needs its own "
                                                       f"output folder; give this part a unique name", t0))
        else:
            owner[key] = path.name
            tasks.append((path, part, time.perf_counter() - t0))
    return tasks, bad


# ---- one part (runs in a worker) ---------------------------------------------------------------------------

def _init_worker() -> None:
    """Worker start-up: a non-interactive plotting backend (the pipeline's modules are imported once, up
    front, with this module)."""
    os.environ.setdefault("MPLBACKEND", "Agg")


def _tip(tips: dict | None, key: str):
    if not tips or tips.get(key) is None:
        return None
    return float(tips[key])


def _number(value):
    """A float from design.json, None when the key is absent (an older design or another branch's field)."""
    return None if value is None or isinstance(value, bool) else float(value)


def run_one(path, part, out_root, run_kwargs: dict | None = None, load_s: float = 0.0) -> BatchRow:
    """Run the pipeline for one loaded part into `out_root/<part.name>/` and describe the outcome as a row.

    Never raises for a part's failure: bad input, no design, failed checks and internal errors all become
    rows."""
    path, t0 = Path(path), time.perf_counter()
    out = Path(out_root) / part.name
    base = {"file": path.name, "part": part.name, "units": part.units, "warnings": _warnings_text(part)}
    try:
        res = pipeline.run(part, out, **(run_kwargs or {}))   # looked up here: tests replace it
        doc = json.loads((out / "design.json").read_text(encoding="utf-8"))
    except PartError as exc:
        return BatchRow(**base, time_s=load_s + time.perf_counter() - t0, exit_code=EXIT_BAD_INPUT,
                        status="bad input", message=str(exc))
    except Exception as exc:
        return _error_row(path, part.name, exc, load_s + time.perf_counter() - t0)
    feasible = bool(doc.get("feasible"))
    checks_ok = doc.get("checks_ok")
    code = int(res.exit_code)
    if code == EXIT_OK:
        status, message = "ok", ""
    elif not feasible:
        status, message = "no design", "; ".join(map(str, doc.get("reasons") or [])) or "no design"
    elif checks_ok is False:
        status, message = "check failed", "; ".join(map(str, res.messages)) or "a jaw check failed"
    else:
        status, message = "failed", "; ".join(map(str, res.messages)) or "failed"
    tips = doc.get("tips")
    return BatchRow(**base, feasible=feasible, **{k: _tip(tips, k) for k in _TIPS},
                    checks_ok=None if checks_ok is None else bool(checks_ok),
                    time_s=load_s + time.perf_counter() - t0, exit_code=code, status=status, message=message,
                    x_AB=_tip(tips, "x_AB"), x_A_prime_B_prime=_tip(tips, "x_A_prime_B_prime"),
                    robust=doc.get("robust"), tolerance=_number(doc.get("tolerance")))


# ---- part folders as data (Dask without a shared disk) -----------------------------------------------------

def run_one_returning(fn, path, part, out_root, run_kwargs: dict | None = None, load_s: float = 0.0) -> tuple:
    """On a worker that does not see the client's disk: `fn` (run_one) into a private temporary folder, and
    return (row, files), files the part's output folder as {relative path: bytes} (None when nothing was
    written).  The client lands them with `land_folder`; `out_root` (the client's) is not touched here."""
    with tempfile.TemporaryDirectory(prefix="jawgen-task-") as tmp:
        row = fn(path, part, tmp, run_kwargs, load_s)
        folder = Path(tmp) / part.name
        if not folder.is_dir():
            return row, None
        files = {p.relative_to(folder).as_posix(): p.read_bytes()
                 for p in sorted(folder.rglob("*")) if p.is_file()}
    return row, files


def land_folder(files: dict, dest) -> None:
    """Write a part folder received as {relative path: bytes} into `dest` atomically, as the pipeline writes
    its own (a temporary folder beside it, then moved into place): a reader never sees half a folder."""
    with pipeline.atomic_output(dest) as tmp:
        for rel, data in files.items():
            parts = Path(rel).parts
            if Path(rel).is_absolute() or not parts or ".." in parts:
                raise ValueError(f"refusing the file name {rel!r} sent by a worker")
            target = tmp.joinpath(*parts)
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(data)


def _listed_files(doc: dict) -> dict:
    """{file name: SHA-256 hex or None} of the files a design.json lists: `files` as a list of names, of
    {"name"/"file", "sha256"} objects, or a {name: sha256} table; a separate `sha256` table adds hashes."""
    listed = doc.get("files") or []
    out = {}
    if isinstance(listed, dict):
        for name, value in listed.items():
            out[name] = value.get("sha256") if isinstance(value, dict) else value
    else:
        for item in listed:
            if isinstance(item, str):
                out[item] = None
            elif isinstance(item, dict) and (item.get("name") or item.get("file")):
                out[item.get("name") or item.get("file")] = item.get("sha256")
    for name, digest in (doc.get("sha256") or {}).items() if isinstance(doc.get("sha256"), dict) else ():
        out[name] = digest
    return out


def folder_problem(folder) -> str | None:
    """Why a part's output folder is not whole (None when it is): no readable design.json, or a file it lists
    missing, or (when design.json gives SHA-256s) a file whose bytes differ."""
    folder = Path(folder)
    try:
        doc = json.loads((folder / "design.json").read_text(encoding="utf-8"))
    except FileNotFoundError:
        return f"{folder}/design.json did not arrive"
    except (OSError, ValueError) as exc:
        return f"{folder}/design.json is unreadable ({exc})"
    if not isinstance(doc, dict):
        return f"{folder}/design.json is not a JSON object"
    for name, digest in sorted(_listed_files(doc).items()):
        file = folder / name
        if not file.is_file():
            return f"{file} (listed in design.json) did not arrive"
        if isinstance(digest, str) and hashlib.sha256(file.read_bytes()).hexdigest() != digest.lower():
            return f"{file} differs from the SHA-256 design.json gives"
    return None


def _arrived(row: BatchRow, out_root) -> BatchRow:
    """The row, or an `error` row when the part ran (exit 0 or 1) but its folder is not whole in `out_root`: a
    part whose output did not reach OUTDIR is never reported ok."""
    if row.exit_code >= EXIT_BAD_INPUT:
        return row
    problem = folder_problem(Path(out_root) / row.part)
    if problem is None:
        return row
    return BatchRow(file=row.file, part=row.part, units=row.units, time_s=row.time_s, exit_code=EXIT_INTERNAL,
                    status="error", message="the part's output folder did not reach the output folder "
                                            f"whole: {problem}", warnings=row.warnings)


# ---- executors ---------------------------------------------------------------------------------------------

def _remove_leftovers(out_root, name: str) -> None:
    """The temporary folders a killed worker left behind for part `name` (pipeline.atomic_output's)."""
    for tmp in Path(out_root).glob(f".{name}.tmp-*"):
        shutil.rmtree(tmp, ignore_errors=True)


def _run_pool(tasks, workers: int, done, fn, run_kwargs: dict) -> None:
    """Run `fn(path, part, out_root...)` for every task in a process pool; `done(row)` as each finishes.

    A worker process that dies (a crash in native code, the OOM killer) breaks the whole pool: the tasks it
    took with it are then rerun one at a time in a fresh single-worker pool, so the part that kills its worker
    again is reported as an error and every other part still gets its result."""
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    lost = []
    ex = ProcessPoolExecutor(max_workers=max(1, min(workers, len(tasks))), initializer=_init_worker)
    try:
        futures = {ex.submit(fn, *t, run_kwargs, load_s): (t, load_s) for *t, load_s in tasks}
        for fut in as_completed(futures):
            (path, part, out_root), load_s = futures[fut]
            try:
                done(fut.result())
            except BrokenProcessPool:
                lost.append((path, part, out_root, load_s))
            except Exception as exc:  # e.g. the part or the row could not be pickled
                done(_error_row(path, part.name, exc, load_s))
    except BaseException:
        ex.shutdown(wait=False, cancel_futures=True)
        raise
    ex.shutdown(wait=True)
    lost.sort(key=lambda t: _sort_key(Path(t[0])))
    while lost:  # one at a time, so a crash names its part
        ex = ProcessPoolExecutor(max_workers=1, initializer=_init_worker)
        try:
            while lost:
                path, part, out_root, load_s = lost.pop(0)
                _remove_leftovers(out_root, part.name)
                try:
                    done(ex.submit(fn, path, part, out_root, run_kwargs, load_s).result())
                except BrokenProcessPool as exc:
                    _remove_leftovers(out_root, part.name)
                    done(_error_row(path, part.name, RuntimeError("the worker process died while designing "
                                                                  f"this part ({exc})"), load_s))
                    break  # this pool is dead; the rest go to a new one
                except Exception as exc:
                    done(_error_row(path, part.name, exc, load_s))
        finally:
            ex.shutdown(wait=False, cancel_futures=True)


class _RestoredEnviron:
    """Closing it puts `os.environ` back as it was when it was made.  A LocalCluster's nannies set variables
    for their workers (OMP_NUM_THREADS, MKL_NUM_THREADS, OPENBLAS_NUM_THREADS, MALLOC_TRIM_THRESHOLD_,
    PYTHONHASHSEED, __DASK_PARENT_PID: distributed's `Nanny`, its `pre-spawn-environ`) in this process's
    environment and leave them there, where every process a notebook or a caller starts afterwards would
    inherit them; the cluster's own workers need them only while it runs."""

    def __init__(self):
        self.saved = dict(os.environ)

    def close(self) -> None:
        for key in set(os.environ) - set(self.saved):
            del os.environ[key]
        for key, value in self.saved.items():
            if os.environ.get(key) != value:
                os.environ[key] = value


def _dask_client(dask, workers: int):
    """(client, things to close): an existing Client as is, "local" a new LocalCluster, otherwise an
    address."""
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError as exc:
        raise DaskNotInstalledError(_DASK_MISSING) from exc
    if not isinstance(dask, str):
        return dask, []
    if dask == "local":
        environ = _RestoredEnviron()
        try:
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            client = Client(cluster)
        except BaseException:
            environ.close()
            raise
        return client, [client, cluster, environ]
    try:
        client = Client(dask, timeout="20s")
    except (OSError, TimeoutError) as exc:
        raise BatchError(f"cannot connect to the Dask scheduler at {dask!r} ({exc}); check the address "
                         f"(e.g. tcp://host:8786) or use --dask local") from exc
    return client, [client]


def _run_dask(tasks, dask, workers: int, done, fn, run_kwargs: dict, shared_fs: bool = False) -> None:
    """The same tasks on a Dask cluster, one task per part.  By default each task designs its part into a
    folder of its worker's own (`run_one_returning`) and sends the folder back, which is landed in `out_root`
    here; with `shared_fs` the workers write `out_root` themselves (it must be on a disk they all see)."""
    from dask.distributed import as_completed

    client, owned = _dask_client(dask, workers)
    try:
        tag = uuid.uuid4().hex[:8]
        futures = {}
        for path, part, out_root, load_s in tasks:
            key = f"jawgen-batch-{tag}-{Path(path).name}"
            if shared_fs:
                fut = client.submit(fn, path, part, out_root, run_kwargs, load_s, pure=False, key=key)
            else:
                fut = client.submit(run_one_returning, fn, path, part, out_root, run_kwargs, load_s,
                                    pure=False,
                                    key=key)
            futures[fut.key] = (fut, path, part, out_root, load_s)
        for fut in as_completed([f for f, *_ in futures.values()]):
            _, path, part, out_root, load_s = futures[fut.key]
            try:
                result = fut.result()
                if shared_fs:
                    done(result)
                    continue
                row, files = result
                fut.release()                                   # the folder's bytes: not kept on the cluster
                if files is not None:
                    land_folder(files, Path(out_root) / part.name)
                done(row)
            except Exception as exc:  # KilledWorker, a lost connection, a folder that cannot be written, …
                done(_error_row(path, part.name, exc, load_s))
    finally:
        for thing in owned:
            thing.close()


# ---- the batch ---------------------------------------------------------------------------------------------

def _csv_value(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return json.dumps(value)
    return str(value)


def summary_csv_text(rows) -> str:
    """summary.csv: a header of SUMMARY_COLUMNS, then one line per row in the given order (booleans
    true/false, missing values empty, numbers as in design.json, time_s to the millisecond)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(SUMMARY_COLUMNS)
    for r in rows:
        d = r.to_dict()
        d["time_s"] = f"{r.time_s:.3f}"
        w.writerow([_csv_value(d[c]) for c in SUMMARY_COLUMNS])
    return buf.getvalue()


def run_batch(paths, out_root, jobs: int = 1, dask=None, *, summary: bool = True, progress=None,
              strict: bool = False, shared_fs: bool = False, _task=None, **run_kwargs) -> BatchResult:
    """Run every part file of `paths` (files, or folders whose `*.toml` files are taken) into
    `out_root/<name>/`.

    `jobs` worker processes (0 = all cores; with `dask="local"` the LocalCluster's worker count). `dask`: None
    for a local process pool, "local" for a new `dask.distributed.LocalCluster`, a scheduler address
    ("tcp://host:8786"), or a `dask.distributed.Client`; each Dask task returns its part's folder to be
    written here, unless `shared_fs` (the workers write `out_root` themselves). Every part that ran is checked
    to have its folder whole in
    `out_root` (design.json and the files it lists, their SHA-256s when it gives them) before its row is
    taken; one that is not becomes an `error` row. `run_kwargs` go to `jawgen.pipeline.run` (jaws, report,
    verify, sweep, …).
    `progress(done, total, row)` is called once with row None before the first part and after each part.
    Writes `out_root/summary.csv` unless `summary=False`. Each row records its part file's warnings (unknown
    keys); with `strict=True` a part file with warnings is a bad-input row and is not designed. Raises
    BatchError when there is nothing to run (or a Dask scheduler is unreachable) and DaskNotInstalledError
    when Dask is asked for but missing."""
    t0 = time.perf_counter()
    workers = resolve_jobs(jobs)
    if "log" in run_kwargs:
        raise BatchError("a log callback cannot be sent to worker processes; use progress= instead")
    files = _expand(paths)
    if not files:
        where = paths if isinstance(paths, (str, os.PathLike)) else ", ".join(map(str,
                                                                                  paths)) or "an empty list"
        raise BatchError(f"no *.toml part files in {where}")
    out_root = Path(out_root).resolve()
    if out_root.exists() and not out_root.is_dir():
        raise BatchError(f"output {out_root} exists and is not a folder; choose another -o")
    if dask is not None and isinstance(dask, str):  # a missing extra fails before any work is done
        try:
            importlib.import_module("dask.distributed")
        except ImportError as exc:
            raise DaskNotInstalledError(_DASK_MISSING) from exc
    out_root.mkdir(parents=True, exist_ok=True)

    rows = []
    total = len(files)

    def done(row: BatchRow):
        if _task is None:  # a stand-in task (tests) writes no folder
            row = _arrived(row, out_root)
        rows.append(row)
        if progress is not None:
            progress(len(rows), total, row)

    if progress is not None:
        progress(0, total, None)
    loaded, bad = _load_all(files, strict)
    for row in bad:
        done(row)
    tasks = [(path, part, out_root, load_s) for path, part, load_s in loaded]
    fn = _task or run_one
    if tasks:
        if dask is None:
            _run_pool(tasks, workers, done, fn, run_kwargs)
        else:
            _run_dask(tasks, dask, workers, done, fn, run_kwargs, shared_fs)
    rows.sort(key=lambda r: (r.file, r.part))
    code = max((r.exit_code for r in rows), default=EXIT_OK)
    csv_path = None
    if summary:
        csv_path = out_root / "summary.csv"
        tmp = csv_path.with_name(f".summary.csv.tmp-{os.getpid()}")
        tmp.write_text(summary_csv_text(rows), encoding="utf-8")
        tmp.replace(csv_path)
    return BatchResult(rows=tuple(rows), exit_code=code, total_s=time.perf_counter() - t0, out_root=out_root,
                       summary_csv=csv_path)

