"""Batch runs (issue 5, item 3): `jawgen batch` and `jawgen.batch.run_batch` against separate single runs.

Which shipped parts currently design and pass their checks is not hard-coded: every row of a batch is compared
with the same part run on its own through `jawgen.pipeline.run` (exit code, feasibility, tips, checks and the
design.json bytes). Hard-coded are only the planted broken file (bad input, exit 2) and
parts/no-grasp-plate.toml (infeasible by design, exit 1).
"""
from __future__ import annotations

import csv
import json
import os
import shutil
import sys
from pathlib import Path

import pytest

from jawgen import batch, cli, pipeline
from jawgen.part import PartError, load_part

try:
    from .conftest import PARTS, run_cli
except ImportError:  # pragma: no cover
    from conftest import PARTS, run_cli

SHIPPED = sorted(p.name for p in PARTS.glob("*.toml"))
BROKEN = "zz-broken.toml"
PLATE = "no-grasp-plate.toml"
# valid TOML, but a number written as a string: bad input naming the field
BROKEN_TEXT = (
    'name = "broken"\nunits = "mm"\nthickness = 5\noutline = [[0, 0], [20, 0], [20, 10], [0, 10]]\n'
    'com = [10, 5]\nmu_table = 0.2\nmu_tip = 0.1\ntarget_angle = "37"\n'
)
#: the run options of every batch here (and of the reference runs): one jaw style and no robustness analysis
#: keep the three full batches of the shipped parts affordable; the batch machinery is the same for every
#: option
OPTS = {"report": False, "jaws": "tips", "robust": False}
CLI_OPTS = ("--no-report", "--jaws", "tips", "--no-robustness")


def _read_csv(path: Path) -> list[dict]:
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _without_time(rows: list[dict]) -> list[dict]:
    return [{k: v for k, v in r.items() if k != "time_s"} for r in rows]


@pytest.fixture(scope="module")
def parts_dir(tmp_path_factory) -> Path:
    """The shipped parts (with their meshes/ folder) plus one planted broken part file."""
    d = tmp_path_factory.mktemp("batch-in") / "parts"
    shutil.copytree(PARTS, d, ignore=shutil.ignore_patterns("*.py", "__pycache__"))
    (d / BROKEN).write_text(BROKEN_TEXT, encoding="utf-8")
    return d


@pytest.fixture(scope="module")
def reference(parts_dir, tmp_path_factory) -> dict:
    """Each shipped part on its own through pipeline.run (same options): {file: (exit code, design.json
    text)}; an internal error is (3, None)."""
    out = tmp_path_factory.mktemp("batch-ref")
    ref = {}
    for name in SHIPPED:
        part = load_part(parts_dir / name)
        try:
            res = pipeline.run(part, out / part.name, **OPTS)
        except Exception:
            ref[name] = (3, None)
            continue
        ref[name] = (res.exit_code, (out / part.name / "design.json").read_text(encoding="utf-8"))
    return ref


@pytest.fixture(scope="module")
def cli_batch(parts_dir, tmp_path_factory):
    """`jawgen batch DIR -o OUT --no-report -j 2` as a user runs it."""
    out = tmp_path_factory.mktemp("batch-out") / "out"
    proc = run_cli("batch", parts_dir, "-o", out, *CLI_OPTS, "-j", "2", timeout=600)
    return proc, out


@pytest.mark.slow
def test_cli_batch_matches_single_runs(cli_batch, reference, parts_dir):
    proc, out = cli_batch
    rows = _read_csv(out / "summary.csv")
    assert [r["file"] for r in rows] == sorted(SHIPPED + [BROKEN])
    assert list(rows[0]) == list(batch.SUMMARY_COLUMNS)
    by_file = {r["file"]: r for r in rows}

    bad = by_file[BROKEN]
    assert (bad["status"], bad["exit_code"], bad["part"]) == ("bad input", "2", "zz-broken")
    assert "target_angle" in bad["message"] and bad["feasible"] == ""
    assert not (out / "broken").exists() and not (out / "zz-broken").exists()

    plate = by_file[PLATE]
    assert (plate["status"], plate["exit_code"], plate["feasible"]) == ("no design", "1", "false")
    assert plate["message"] and plate["d_A"] == ""

    for name in SHIPPED:
        row, (code, doc_text) = by_file[name], reference[name]
        assert int(row["exit_code"]) == code, (name, row)
        part = load_part(parts_dir / name)
        if doc_text is None:  # the single run raised: the batch reports an internal error and writes nothing
            assert row["status"] == "error" and row["message"].startswith("internal error")
            continue
        doc = json.loads(doc_text)
        written = (out / part.name / "design.json").read_text(encoding="utf-8")
        assert written == doc_text, f"{name}: batch design.json differs from a single run's"
        assert row["part"] == part.name and row["units"] == part.units
        assert row["feasible"] == ("true" if doc["feasible"] else "false")
        assert row["checks_ok"] == {None: "", True: "true", False: "false"}[doc.get("checks_ok")]
        for key in ("d_A", "d_A_prime", "d_B", "d_B_prime"):
            want = doc["tips"][key] if doc["tips"] else None
            assert (float(row[key]) if row[key] else None) == want, (name, key)
        want = ("ok" if code == 0 else "no design" if not doc["feasible"] else
                "check failed" if doc.get("checks_ok") is False else "failed")
        assert row["status"] == want, (name, row)
        assert bool(row["message"]) == (code != 0), (name, row)
        assert float(row["time_s"]) > 0

    # the worst row decides: bad input (2) unless some part raised an internal error (3)
    assert proc.returncode == max([2] + [c for c, _ in reference.values()]), proc.stderr
    # progress bar on stderr (not a terminal: one line per part), the broken file reported, the table on
    # stdout
    total = len(SHIPPED) + 1
    assert f"] {total}/{total}" in proc.stderr and "[" + "#" * 24 + "]" in proc.stderr
    assert f"{BROKEN}: bad input: target_angle" in proc.stderr
    for r in rows:
        assert r["part"] in proc.stdout


#: the files of the Dask run: one of each row kind (bad input, no design, a mesh part read from meshes/, a
#: design with jaws). Dask only submits and gathers batch.run_one per file, the same call the process pool
#: makes, so the other shipped parts (~20 s of CPU, a third of this module) would repeat the CLI batch's work
#: without testing anything Dask-specific; the CLI batch above still runs every shipped part.
DASK_FILES = sorted([BROKEN, PLATE, "l-bracket.toml", "videotape-lever.toml"])


@pytest.mark.slow
def test_dask_local_cluster_same_summary(cli_batch, parts_dir, tmp_path):
    """A batch through a Dask LocalCluster (in-process, one worker): the same rows and files as the CLI
    batch's for the same part files (DASK_FILES)."""
    distributed = pytest.importorskip("dask.distributed")
    proc, out = cli_batch
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        res = batch.run_batch([parts_dir / f for f in DASK_FILES], tmp_path / "dask", dask=client, **OPTS)
    cli_rows = [r for r in _read_csv(out / "summary.csv") if r["file"] in DASK_FILES]
    assert [r["file"] for r in cli_rows] == DASK_FILES
    assert res.exit_code == max(int(r["exit_code"]) for r in cli_rows)
    assert _without_time(_read_csv(res.summary_csv)) == _without_time(cli_rows)
    assert {r.status for r in res.rows} >= {"bad input", "no design", "ok"}
    for r in res.rows:
        if r.feasible is not None:
            assert (tmp_path / "dask" / r.part / "design.json").read_bytes() == \
                   (out / r.part / "design.json").read_bytes()


def test_only_infeasible_part_exits_1(tmp_path):
    """A folder holding only the infeasible plate: exit 1; -q hides the progress bar but not the table."""
    (tmp_path / "in").mkdir()
    shutil.copy(PARTS / PLATE, tmp_path / "in" / PLATE)
    proc = run_cli("batch", tmp_path / "in", "-o", tmp_path / "out", "--no-report", "-q")
    assert proc.returncode == 1, proc.stderr
    assert "[" not in proc.stderr and "no-grasp-plate" in proc.stdout and "no design" in proc.stdout
    rows = _read_csv(tmp_path / "out" / "summary.csv")
    assert [(r["part"], r["exit_code"], r["status"]) for r in rows] == [("no-grasp-plate", "1", "no design")]
    assert json.loads((tmp_path / "out" / "no-grasp-plate" / "design.json").read_text())["feasible"] is False


@pytest.mark.slow
def test_cli_dask_local_json(tmp_path):
    """`--dask local` starts its own LocalCluster (one worker process); --json prints the result only."""
    pytest.importorskip("dask.distributed")
    (tmp_path / "in").mkdir()
    shutil.copy(PARTS / PLATE, tmp_path / "in" / PLATE)
    proc = run_cli(
        "batch",
        tmp_path / "in",
        "-o",
        tmp_path / "out",
        "--no-report",
        "--dask",
        "local",
        "-j",
        "1",
        "--json",
    )
    assert proc.returncode == 1, proc.stderr
    doc = json.loads(proc.stdout)
    assert doc["exit_code"] == 1 and [r["status"] for r in doc["rows"]] == ["no design"]
    assert doc["rows"][0]["feasible"] is False and list(doc["rows"][0]) == list(batch.SUMMARY_COLUMNS)
    assert Path(doc["summary_csv"]) == (tmp_path / "out" / "summary.csv").resolve()


def test_missing_dask_extra_is_named(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "dask.distributed", None)  # makes `import dask.distributed` fail
    (tmp_path / "in").mkdir()
    shutil.copy(PARTS / PLATE, tmp_path / "in" / PLATE)
    with pytest.raises(batch.DaskNotInstalledError, match=r"pip install 'jawgen\[dask\]'"):
        batch.run_batch(tmp_path / "in", tmp_path / "out", dask="local")
    assert not (tmp_path / "out").exists()  # failed before any work
    assert cli.main(["batch", str(tmp_path / "in"), "-o", str(tmp_path / "out"), "--dask", "tcp://x:1"]) == 2
    assert "pip install 'jawgen[dask]'" in capsys.readouterr().err


# ---- the executor, with a stand-in for the pipeline (no design work) ---------------------------------------

def _plate_files(folder: Path, names) -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    text = (PARTS / PLATE).read_text(encoding="utf-8")
    out = []
    for n in names:
        p = folder / f"{n}.toml"
        p.write_text(f'name = "{n}"\n' + "\n".join(l for l in text.splitlines() if not l.startswith("name")),
                     encoding="utf-8")
        out.append(p)
    return out


def _fake_run(path, part, out_root, run_kwargs, load_s):
    """Stand-in for batch.run_one: "crash" kills its worker process; the row's message is the worker's pid."""
    if part.name == "crash":
        (Path(out_root) / ".crash.tmp-x").mkdir(exist_ok=True)  # as pipeline.atomic_output would leave it
        os._exit(17)
    return batch.BatchRow(file=Path(path).name, part=part.name, feasible=True, units=part.units, time_s=0.01,
                          exit_code=0, status="ok", message=str(os.getpid()))


def test_dead_worker_is_one_error_row(tmp_path):
    files = _plate_files(tmp_path / "in", ["a", "b", "crash", "d", "e"])
    seen = []
    res = batch.run_batch(
        files, tmp_path / "out", jobs=2, _task=_fake_run, progress=lambda *a: seen.append(a)
    )
    assert [r.part for r in res.rows] == ["a", "b", "crash", "d", "e"]
    status = {r.part: r.status for r in res.rows}
    assert status == {"a": "ok", "b": "ok", "crash": "error", "d": "ok", "e": "ok"}
    assert "worker process died" in res.rows[2].message and res.exit_code == 3
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["summary.csv"]  # no temporary leftovers
    assert [s[:2] for s in seen] == [(i, 5) for i in range(6)] and seen[0][2] is None


def test_workers_are_reused_and_names_must_be_unique(tmp_path):
    _plate_files(tmp_path / "in", ["p1", "p2", "p3"])
    (tmp_path / "in" / "p4.toml").write_text((tmp_path / "in" / "p2.toml").read_text())  # part name p2 again
    res = batch.run_batch(tmp_path / "in", tmp_path / "out", jobs=1, _task=_fake_run)
    rows = {r.file: r for r in res.rows}
    assert rows["p4.toml"].status == "bad input" and "p2.toml" in rows["p4.toml"].message
    pids = {rows[f"{n}.toml"].message for n in ("p1", "p2", "p3")}
    assert len(pids) == 1 and pids != {str(os.getpid())}  # one worker process ran them all, not this one
    assert res.exit_code == 2
    text = res.summary_csv.read_text()
    assert text == batch.summary_csv_text(res.rows) and text.splitlines()[0] == ",".join(
        batch.SUMMARY_COLUMNS
    )


def test_options_and_inputs(tmp_path, monkeypatch):
    assert batch.resolve_jobs(3) == 3 and batch.resolve_jobs(0) == len(os.sched_getaffinity(0))
    with pytest.raises(batch.BatchError):
        batch.resolve_jobs(-1)
    (tmp_path / "empty").mkdir()
    with pytest.raises(batch.BatchError, match="no \\*.toml"):
        batch.run_batch(tmp_path / "empty", tmp_path / "out")
    assert run_cli("batch", tmp_path / "empty", "-o", tmp_path / "out").returncode == 2
    assert run_cli("batch", tmp_path / "empty", "-o", tmp_path / "out", "-j", "-1").returncode == 2
    assert [f.name for f in batch.part_files(PARTS)] == SHIPPED
    assert tuple(batch.BatchRow.__dataclass_fields__) == batch.SUMMARY_COLUMNS


@pytest.mark.parametrize("checks_ok, code, messages, status", [
    (True, 0, [], "ok"),
    (False, 1, ["clearance: jaw 0.1 mm inside the sweep"], "check failed"),
    (True, 1, ["physics verification failed: slipped"], "failed"),
])
def test_row_of_a_feasible_design(tmp_path, monkeypatch, checks_ok, code, messages, status):
    """run_one's row from what the pipeline wrote (a stand-in pipeline: the jaw code need not be finished)."""
    tips = {
        "d_A": 1.25,
        "d_A_prime": 0.5,
        "d_B": 2.75,
        "d_B_prime": 3.0,
        "x_AB": 0.1,
        "x_A_prime_B_prime": 0.0,
    }

    def fake_run(part, out_dir, **kw):
        assert kw == {"jaws": "tips", "report": False}
        Path(out_dir).mkdir(parents=True)
        pipeline.write_json(
            Path(out_dir) / "design.json",
            {
                "part": part.name,
                "feasible": True,
                "tips": tips,
                "checks_ok": checks_ok,
                "reasons": [],
                "robust": checks_ok,
                **({"tolerance": 0.05} if checks_ok else {}),
            },
        )
        return pipeline.RunResult(code, None, messages=list(messages))

    monkeypatch.setattr(pipeline, "run", fake_run)
    part = load_part(_plate_files(tmp_path / "in", ["plate"])[0])
    row = batch.run_one(
        tmp_path / "in" / "plate.toml", part, tmp_path / "out", {"jaws": "tips", "report": False}, load_s=0.5
    )
    assert (row.status, row.exit_code, row.feasible, row.checks_ok) == (status, code, True, checks_ok)
    assert (row.d_A, row.d_A_prime, row.d_B, row.d_B_prime, row.units) == (1.25, 0.5, 2.75, 3.0, "mm")
    assert row.message == "; ".join(messages) and row.time_s >= 0.5
    line = batch.summary_csv_text([row]).splitlines()[1]
    assert line.startswith(f"plate.toml,plate,true,1.25,0.5,2.75,3.0,mm,{'true' if checks_ok else 'false'},")
    # issue 16.4: x_AB, x_A'B', robust and (when design.json records it) tolerance, at the end
    # then the part file's warnings (none here: an empty last column)
    assert line.endswith(f",0.1,0.0,{'true' if checks_ok else 'false'},{'0.05' if checks_ok else ''},"), line


def test_internal_error_and_late_bad_input_rows(tmp_path, monkeypatch):
    part = load_part(_plate_files(tmp_path / "in", ["plate"])[0])

    def boom(part, out_dir, **kw):
        raise ZeroDivisionError("oops")

    monkeypatch.setattr(pipeline, "run", boom)
    row = batch.run_one("plate.toml", part, tmp_path / "out")
    assert (row.status, row.exit_code, row.feasible) == ("error", 3, None)
    assert row.message == "internal error: ZeroDivisionError: oops"

    def bad(part, out_dir, **kw):
        raise PartError("gripper.stroke", "must be > 0")

    monkeypatch.setattr(pipeline, "run", bad)
    row = batch.run_one("plate.toml", part, tmp_path / "out")
    assert (row.status, row.exit_code, row.message) == ("bad input", 2, "gripper.stroke: must be > 0")
