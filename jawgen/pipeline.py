"""One design run: part → design → jaws → checks → report → out/<part>/ (what `jawgen design` and `jawgen
batch` call).

Output is written into a temporary folder beside the destination and moved into place only when complete, so
an interrupted run leaves the earlier output intact (the previous folder is swapped out in one rename and then
removed). Files are deterministic for identical input (sorted keys, fixed float rounding, no timestamps).
"""
from __future__ import annotations

import ctypes
import dataclasses
import hashlib
import json
import os
import re
import shutil
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from .drawing import design_id, write_drawings
from .grasp.search import design as search
from .jaws import build_and_check
from .mechanics.robust import robustness_report
from .part import Part, PartError
from .report import write_report
from .sim import MujocoNotInstalledError
from .verify import verify_design

__all__ = ["RunResult", "run", "write_json", "atomic_output", "file_hashes"]


def write_json(path: Path, obj) -> None:
    """Deterministic JSON (2-space indent, no NaN) with a trailing newline."""
    Path(path).write_text(json.dumps(obj, indent=2, allow_nan=False) + "\n", encoding="utf-8")


def file_hashes(folder, names) -> dict:
    """{name: SHA-256 hex digest} of the named files in `folder` (the record design.json keeps of its
    folder)."""
    return {name: hashlib.sha256((Path(folder) / name).read_bytes()).hexdigest()
            for name in sorted(set(names))}


def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap two paths (Linux renameat2 RENAME_EXCHANGE); False where the system cannot."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    AT_FDCWD, RENAME_EXCHANGE = -100, 2
    return fn(AT_FDCWD, os.fsencode(a), AT_FDCWD, os.fsencode(b), RENAME_EXCHANGE) == 0


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class atomic_output:
    """Context manager: yields a temporary folder next to `dest`; on success it replaces `dest` atomically.

    The temporary folder's name carries the writer's pid, so leftovers of killed runs are removed by the next
    run. Where the system supports it the old and new folders are exchanged in one step (no moment without
    `dest`).
    """

    def __init__(self, dest):
        self.dest = Path(dest)

    def __enter__(self) -> Path:
        self.dest.parent.mkdir(parents=True, exist_ok=True)
        for stale in self.dest.parent.glob(f".{self.dest.name}.*-p*-*"):
            m = re.search(r"-p(\d+)-", stale.name)
            if m and not _alive(int(m.group(1))):
                shutil.rmtree(stale, ignore_errors=True)
        self.tmp = Path(tempfile.mkdtemp(prefix=f".{self.dest.name}.tmp-p{os.getpid()}-",
                                         dir=self.dest.parent))
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(self.tmp, 0o777 & ~umask)                      # as a plain mkdir would make it
        return self.tmp

    def __exit__(self, exc_type, exc, tb):
        if exc_type is not None:
            shutil.rmtree(self.tmp, ignore_errors=True)
            return False
        if self.dest.exists() and _exchange(self.tmp, self.dest):
            shutil.rmtree(self.tmp, ignore_errors=True)         # now holds the old output
            return False
        old = None
        if self.dest.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{self.dest.name}.old-p{os.getpid()}-",
                                        dir=self.dest.parent))
            os.rmdir(old)
            os.replace(self.dest, old)
        os.replace(self.tmp, self.dest)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        return False


def _clear(folder: Path) -> None:
    """Remove the files a previous jaw build left in the (temporary) output folder."""
    for f in folder.iterdir():
        if f.is_file():
            f.unlink()


def _record_ranks(doc: dict, design, ranked: tuple) -> None:
    """Give design.json's design and each of its alternatives its `rank`: its index in the search's ranked
    list (0 the best-scored), the K that `run(..., alternative=K)` and `jawgen design --alternative K`
    build."""
    rank_of = {id(t): k for k, t in enumerate(ranked)}
    doc["rank"] = rank_of.get(id(design.best))
    for entry, tip in zip(doc.get("alternatives", []), design.alternatives, strict=True):
        entry["rank"] = rank_of.get(id(tip))


def _with_best(design, cand):
    """The design with `cand` as its best and the others, in rank order, as its alternatives."""
    return dataclasses.replace(design, best=cand, alternatives=tuple(
        t for t in (design.best,) + tuple(design.alternatives) if t is not cand))


def prefer_robust(part: Part, design, tries: int = 3):
    """(design, robustness report): the best-scored of the first `tries` designs that holds over the whole
    uncertainty set (friction ranges, vertices within ε, the COM disc; mechanics.robust), else the best one
    with its report (robust = false, failures listed).  The report's "_for" entry holds the TipDesign it
    describes.

    Candidates are screened with `first_failure=True` (a failing design is dropped at its first failure); for
    a robust design that screen is the full report."""
    memo = {}            # candidates often share dA, dA' (only B, B' differ): their verdict is computed once
    for cand in ((design.best,) + tuple(design.alternatives))[:tries]:
        trial = _with_best(design, cand)
        rep = robustness_report(part, trial, first_failure=True, memo=memo)
        if rep["robust"]:
            rep["_for"] = cand
            return trial, rep
    rep = robustness_report(part, design, memo=memo)
    rep["_for"] = design.best
    return design, rep


@dataclass
class RunResult:
    """What a run produced: exit code (0 design + jaws ok, 1 no design or a failed check), the design, the
    check report (or None), the files written (names inside the output folder), timings (s)."""

    exit_code: int
    design: object
    checks: object = None
    files: list = field(default_factory=list)
    timings: dict = field(default_factory=dict)
    out_dir: Path | None = None
    messages: list = field(default_factory=list)
    notes: list = field(default_factory=list)      # said once, no failure (e.g. STEP skipped without OCP)
    jaws: dict | None = None                       # {(side, style): JawProfile} of the jaws built, if any


def _labelled(progress, prefix: str):
    """The progress callback with `prefix` before its labels (None stays None)."""
    if progress is None:
        return None
    return lambda done, total, label: progress(done, total, f"{prefix}: {label}")


def part_mesh_record(vertices, faces) -> dict:
    """design.json's `part_mesh`: the part's mesh in its planar frame (vertices (n, 3) mm as float64 reprs,
    faces (m, 3) vertex indices), the mesh a `--sweep 3d` design cut its swept jaws from (`jawgen check`
    rebuilds them)."""
    return {"frame": "planar", "units": "mm", "vertices": [[float(c) for c in v] for v in vertices],
            "faces": [[int(i) for i in f] for f in faces]}


def run(part: Part, out_dir, *, jaws: str = "both", report: bool = True, verify: bool = False,
        sweep: str = "2d", simulate_with: str = "capsules", max_tries: int = 6, robust: bool = True,
        robust_tries: int = 3, d_A: float | None = None, d_A_prime: float | None = None,
        alternative: int | None = None, progress=None) -> RunResult:
    """Design `part` and write everything into `out_dir` (design.json, jaws, checks.json, report).

    d_A, d_A_prime (part units): pin the toppling / constraining tip heights (`grasp.search.design`).
    alternative: take the K-th of the ranked designs (0 the best) as it is, instead of the best whose jaws
    pass (and, with robust, the first robust one); a K beyond the list is bad input (PartError "alternative").
    progress: optional `progress(done, total, label)` callback for the slow 3D-sweep jaws (sweep="3d"), called
    by `build_and_check` for each design tried."""
    t0 = time.perf_counter()
    timings = {}
    d = search(part, d_A=d_A, d_A_prime=d_A_prime)
    # the search's order: `alternative` indexes it
    ranked = (d.best,) + tuple(d.alternatives) if d.feasible else ()
    timings["design"] = time.perf_counter() - t0
    robustness = None
    if alternative is not None and d.feasible:
        d = _with_best(d, _chosen_alternative(ranked, alternative))
        max_tries, robust_tries = 1, 1                  # the user's choice is built and reported as it is
    if robust and d.feasible:
        t = time.perf_counter()
        d, robustness = prefer_robust(part, d, robust_tries)
        timings["robustness"] = time.perf_counter() - t
    result = RunResult(1, d, timings=timings, out_dir=Path(out_dir))
    with atomic_output(out_dir) as tmp:
        if d.feasible and jaws != "none":
            t = time.perf_counter()
            styles = ("tips", "swept") if jaws == "both" else (jaws,)
            d, doc = _build_jaws(d, tmp, result, styles, sweep, max_tries, progress)   # the chosen design's
            timings["jaws"] = time.perf_counter() - t
        else:
            doc = d.to_dict()
        if robustness is not None:
            _record_robustness(doc, part, d, robustness)
        if d.feasible:
            _record_ranks(doc, d, ranked)
            doc["design_id"] = design_id(doc)
        drawings = []
        if d.feasible and result.checks is not None and result.checks.ok and result.jaws:
            t = time.perf_counter()
            drawings = write_drawings(d, tmp, result.jaws, doc, result.checks)   # the shop's PDFs, listed too
            result.files += drawings
            doc["files"] = sorted(doc["files"] + drawings)
            timings["drawings"] = time.perf_counter() - t
        missing_sim = None
        if verify and d.feasible:
            t = time.perf_counter()
            missing_sim = _verify_into(d, tmp, result, simulate_with)
            timings["verify"] = time.perf_counter() - t
        if report:
            t = time.perf_counter()
            result.files += write_report(d, tmp, checks=result.checks, jaws=result.jaws, drawings=drawings)
            timings["report"] = time.perf_counter() - t
        # design.json is written last: it records every other file with its SHA-256 (`jawgen check` compares
        # them)
        doc["sha256"] = file_hashes(tmp, [f for f in result.files if f != "design.json"])
        write_json(tmp / "design.json", doc)
        result.files.append("design.json")
    ok = d.feasible and (result.checks is None or result.checks.ok) and not result.messages
    result.exit_code = 2 if missing_sim else 0 if ok else 1
    timings["total"] = time.perf_counter() - t0
    return result


def _chosen_alternative(ranked: tuple, alternative: int):
    """The `alternative`-th of the ranked TipDesigns (0 the best), or a PartError naming the choices."""
    if not 0 <= alternative < len(ranked):
        raise PartError("alternative", f"{alternative} is not one of the {len(ranked)} ranked designs; "
                                       f"choose 0 (the best) to {len(ranked) - 1}")
    return ranked[alternative]


def _build_jaws(d, tmp: Path, result: RunResult, styles: tuple, sweep: str, max_tries: int, progress):
    """Build and check the jaws of the best design whose jaws pass every check, trying the ranked alternatives
    in order (at most max_tries), into `tmp`; when none passes, every check of the best-scored design is
    reported.  Records the checks, jaws, files and failures in `result`.  Returns (the design chosen, its
    design.json dict with the jaw entries)."""
    tried = []
    for k, cand in enumerate((d.best,) + tuple(d.alternatives)[:max_tries - 1]):
        trial = _with_best(d, cand)
        _clear(tmp)
        # fail fast: a jaw gap or profile failure rejects a candidate before its solids are made
        built = build_and_check(trial, tmp, styles=styles, sweep=sweep, fail_fast=True,
                                progress=_labelled(progress, f"design {k + 1}"))
        tried.append(built)
        if built.checks.ok:
            break
    if built.checks.ok:
        d = result.design = trial
    else:  # none passes: report every check of the best-scored design
        _clear(tmp)
        built = build_and_check(d, tmp, styles=styles, sweep=sweep,
                                progress=_labelled(progress, "best design, every check"))
    doc = d.to_dict()
    if len(tried) > 1:
        doc["design_choice"] = (f"alternative {len(tried) - 1} of the ranked list: the better-scored "
                                f"designs failed their jaw checks" if built.checks.ok else
                                f"all {len(tried)} designs tried failed their jaw checks")
    result.checks = built.checks
    result.jaws = built.profiles
    result.files += built.files
    result.notes += built.notes
    doc["checks_ok"] = bool(built.checks.ok)
    if built.mesh_planar is not None:
        # the swept jaws were cut from the mesh's 3D sweep: `jawgen check` rebuilds them from this mesh
        doc["sweep"] = "3d"
        doc["part_mesh"] = part_mesh_record(*built.mesh_planar)
    doc["files"] = sorted(built.files)
    if not built.checks.ok:
        doc["reasons"] = doc.get("reasons", []) + [f"check failed: {m}" for m in built.failures]
        result.messages += built.failures
    return d, doc


def _record_robustness(doc: dict, part: Part, d, robustness: dict) -> None:
    """design.json's `robust` and `robustness` for the design `d` finally chosen (recomputed when the jaw
    checks chose another design than the one the report describes)."""
    if robustness.get("_for") is not d.best:           # the jaw checks chose another design
        robustness = robustness_report(part, d)
    robustness.pop("_for", None)
    doc["robust"] = bool(robustness["robust"])
    doc["robustness"] = robustness


def _verify_into(d, tmp: Path, result: RunResult, simulate_with: str) -> str | None:
    """Simulate the design (jawgen.verify) and write verify.json into `tmp`, noting a failed verification in
    `result`.  Returns the message when MuJoCo is missing (the design is written all the same; the CLI exits
    2), else None."""
    try:
        ver = verify_design(d, simulate_with=simulate_with, jaw_dir=tmp)
    except MujocoNotInstalledError as exc:
        result.messages.append(f"not verified: {exc}")
        return str(exc)
    write_json(tmp / "verify.json", ver)
    result.files.append("verify.json")
    if not ver.get("success"):
        result.messages.append("physics verification failed: " + "; ".join(ver.get("reasons", [])))
    return None
