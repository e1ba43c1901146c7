"""Nothing lost (jawgen issue 8, item 4): output is written into a temporary folder and moved into place
(jawgen/pipeline.py `atomic_output`), so

  * a `jawgen design` killed with SIGKILL at any point leaves the earlier complete output in DIR intact (the
    same files, byte for byte) and never a half-written DIR;
  * a run that fails part-way (an exception while writing) leaves DIR as it was and no temporary folder
    behind;
  * runs on different parts into the same output root, at the same time, do not interfere;
  * identical input gives byte-identical files (design.json always; STL, DXF, 3MF, checks.json, ... whenever
    both runs wrote them), also across processes with different hash seeds.

The subprocess runs are `python -m jawgen design PART -o DIR` as a user would type it.  The full pipeline
(jaws and report) is tried first; while it cannot finish (exit 3: the jaw code is being completed) those
variants skip, and the same checks run on `--jaws none --no-report`, which always works.
"""
from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

import jawgen
from jawgen import pipeline

try:  # tests/ may or may not be a package
    from . import fuzz_cases as F
except ImportError:  # pragma: no cover - depends on pytest's import mode
    import fuzz_cases as F

ROOT = Path(__file__).resolve().parents[1]
LEVER = "parts/videotape-lever.toml"
PLATE = "parts/no-grasp-plate.toml"
VARIANTS = {"full": [], "minimal": ["--jaws", "none", "--no-report"]}


def known_bug(bug_id: str):
    return pytest.mark.xfail(bug_id in F.OPEN_BUGS, reason=f"open bug {bug_id} (docs/errors.md)", strict=True)


def design_cmd(part, out, variant):
    return [sys.executable, "-m", "jawgen", "design", str(part), "-o", str(out), "-q", *VARIANTS[variant]]


def run_design(part, out, variant, *, seed="0", timeout=300):
    env = dict(os.environ, PYTHONHASHSEED=seed)
    return subprocess.run(design_cmd(part, out, variant), cwd=ROOT, capture_output=True, text=True, env=env,
                          timeout=timeout)


def snapshot(folder: Path) -> dict:
    """{relative path: sha256} of every file under `folder`."""
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def baseline(tmp_path_factory):
    """baseline(variant) -> (folder, snapshot, seconds the run took): a complete earlier output of the lever,
    made once per variant; skips the test when that variant cannot finish yet."""
    root = tmp_path_factory.mktemp("baseline")
    cache = {}

    def get(variant):
        if variant not in cache:
            dest = root / variant
            t0 = time.monotonic()
            res = run_design(LEVER, dest, variant)
            took = time.monotonic() - t0
            if res.returncode in (0, 1) and (dest / "design.json").is_file():
                cache[variant] = (dest, snapshot(dest), took)
            else:
                cache[variant] = (f"`jawgen design {LEVER}` ({variant}) exits {res.returncode}: "
                                  f"{res.stderr.strip()[-300:]}")
        got = cache[variant]
        if isinstance(got, str):
            assert variant != "minimal", got  # the minimal pipeline must always work
            pytest.skip(f"no complete output to protect yet: {got}")
        return got

    return get


def _leftovers(root: Path, name: str) -> list:
    return sorted(p.name for p in root.iterdir() if p.name.startswith(f".{name}.tmp-") or
                  p.name.startswith(f".{name}.old-"))


# ------------------------------------------------------------------------------------------------------------
# killed runs

def _kill_when(proc, root: Path, name: str, when, timeout=120.0) -> bool:
    """Wait until `when` (seconds, or a predicate on the output root) then SIGKILL the process; True if it was
    still running when killed (the kill hit it mid-run)."""
    t0 = time.monotonic()
    while proc.poll() is None and time.monotonic() - t0 < timeout:
        if (when(root, name) if callable(when) else time.monotonic() - t0 >= when):
            break
        time.sleep(0.002)
    alive = proc.poll() is None
    if alive:
        proc.kill()  # SIGKILL: no cleanup of any kind runs
    proc.wait(timeout=60)
    return alive


def temp_folder_exists(root, name):
    return any(p.name.startswith(f".{name}.tmp-") for p in root.iterdir())


def temp_design_written(root, name):
    return any((p / "design.json").exists() for p in root.iterdir() if p.name.startswith(f".{name}.tmp-"))


def temp_jaws_written(root, name):
    return any(len(list(p.glob("*.stl"))) >= 2 for p in root.iterdir() if p.name.startswith(f".{name}.tmp-"))


#: seconds after the start (0.05: importing), a share of the run's own duration ("40%": searching, building —
#: the run is timed once, so the kills stay mid-run however fast it gets), or a moment seen in the output root
#: (the temporary folder exists; it holds jaws; it holds design.json, i.e. just before the swap)
KILL_POINTS = {"minimal": [0.05, "30%", "60%", temp_folder_exists, temp_design_written],
               "full": [0.05, "50%", temp_folder_exists, temp_jaws_written, temp_design_written]}
SLOW_FULL = pytest.param("full", marks=pytest.mark.slow)


@pytest.mark.slow
@pytest.mark.parametrize("variant", ["minimal", SLOW_FULL])
def test_killed_run_keeps_earlier_output(variant, baseline, tmp_path):
    """SIGKILL `jawgen design` at several points: DIR always holds a complete output identical to the earlier
    one (the old one survived, or the new one — same input, same bytes — was moved in whole)."""
    src, want, took = baseline(variant)
    root = tmp_path / "root"
    root.mkdir()
    dest = root / "lever"
    mid_run, swap_window = 0, []
    for when in KILL_POINTS[variant]:
        shutil.rmtree(dest, ignore_errors=True)
        shutil.copytree(src, dest)
        (dest / "earlier-run.marker").write_text("from the earlier run\n")
        before = set(_leftovers(root, "lever"))
        proc = subprocess.Popen(design_cmd(LEVER, dest, variant), cwd=ROOT, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        alive = _kill_when(
            proc, root, "lever", float(when[:-1]) / 100 * took if isinstance(when, str) else when
        )
        mid_run += alive
        label = when if not callable(when) else when.__name__
        if not dest.exists():
            # killed between the two renames of atomic_output (DIR -> .DIR.old-*, then tmp -> DIR): the
            # earlier output must at least be whole in the .old folder
            old = [root / n for n in set(_leftovers(root, "lever")) - before if ".old-" in n]
            assert old, f"killed at {label}: {dest} is gone and no .old folder holds the earlier output"
            got = snapshot(old[0])
            got.pop("earlier-run.marker", None)
            assert got == want, f"killed at {label}: DIR is gone and {old[0].name} is not the earlier output"
            swap_window.append(label)
            continue
        assert dest.is_dir(), f"killed at {label}: {dest} is not a folder"
        got = snapshot(dest)
        survived = got.pop("earlier-run.marker", None) is not None
        assert got == want, (
            f"killed at {label} (old output survived: {survived}): DIR differs from a complete run"
        )
        if not alive:
            assert not survived, f"the run finished before the kill at {label}, but DIR was not replaced"
    assert mid_run >= 3, f"only {mid_run} of {len(KILL_POINTS[variant])} kills hit a running process: vacuous"
    if swap_window:
        msg = f"a kill at {swap_window} left no DIR (only .DIR.old-*): the swap is two renames"
        if "atomic-swap-window" in F.OPEN_BUGS:
            pytest.xfail(f"open bug atomic-swap-window: {msg}")
        pytest.fail(msg)


def test_death_between_the_renames_keeps_dir(tmp_path, monkeypatch):
    """The swap window: atomic_output exchanges the old and new DIR in one step (renameat2), so a process
    dying where the two-rename fallback would have moved DIR aside cannot leave no DIR.  os.replace is made to
    kill the
    process: the exchange must not need it."""
    if not pipeline._exchange(tmp_path / "nope-a", tmp_path / "nope-b") and not hasattr(os, "uname"):
        pytest.skip("no atomic exchange on this system")
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    if not pipeline._exchange(a, b):
        pytest.skip("renameat2(RENAME_EXCHANGE) is not available here: the two-rename fallback is used")
    dest = tmp_path / "out"
    dest.mkdir()
    (dest / "design.json").write_text("old\n")

    class Died(BaseException):
        pass

    def dying_replace(a, b):
        raise Died()

    monkeypatch.setattr(pipeline.os, "replace", dying_replace)
    with pipeline.atomic_output(dest) as tmp:
        (tmp / "design.json").write_text("new\n")
    monkeypatch.undo()
    assert dest.is_dir() and (dest / "design.json").read_text() == "new\n"
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out.")]


def test_next_run_clears_what_a_killed_run_left(tmp_path):
    """A SIGKILLed run leaves its hidden .DIR.tmp-p<pid>-* folder beside DIR; the next run into DIR removes
    the leftovers of dead processes (and only those)."""
    root = tmp_path / "root"
    root.mkdir()
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                          text=True).stdout.strip()
    stale = root / f".plate.tmp-p{dead}-abc123"
    stale.mkdir()
    (stale / "design.json").write_text("half")
    alive = root / f".plate.tmp-p{os.getpid()}-def456"       # a live writer's folder is left alone
    alive.mkdir()
    dest = root / "plate"
    res = run_design(PLATE, dest, "minimal")
    assert res.returncode == 1, res.stderr
    assert not stale.exists() and alive.exists()


# ------------------------------------------------------------------------------------------------------------
# failed runs (in-process)

def test_atomic_output_unit(tmp_path):
    dest = tmp_path / "out"
    dest.mkdir()
    (dest / "design.json").write_text("old\n")
    with pytest.raises(RuntimeError):
        with pipeline.atomic_output(dest) as tmp:
            (tmp / "design.json").write_text("half")
            raise RuntimeError("boom")
    assert (dest / "design.json").read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    with pipeline.atomic_output(dest) as tmp:
        (tmp / "design.json").write_text("new\n")
        assert (dest / "design.json").read_text() == "old\n"  # untouched until the block completes
    assert (dest / "design.json").read_text() == "new\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_failing_run_keeps_earlier_output(tmp_path, monkeypatch):
    """An exception while the output is being written (here: the second JSON write) leaves DIR as it was."""
    part = jawgen.load_part(ROOT / "parts" / "no-grasp-plate.toml")
    dest = tmp_path / "plate"
    jawgen.run(part, dest, jaws="none", report=False)
    want = snapshot(dest)
    calls = []
    real = pipeline.write_json

    def flaky(path, obj):
        calls.append(path)
        real(path, obj)
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(pipeline, "write_json", flaky)
    with pytest.raises(OSError):
        jawgen.run(part, dest, jaws="none", report=False)
    assert calls, "the failure was never injected"
    assert snapshot(dest) == want
    assert _leftovers(tmp_path, "plate") == []


# ------------------------------------------------------------------------------------------------------------
# concurrency and determinism

@pytest.mark.slow
def test_concurrent_runs_into_one_root(tmp_path):
    """Three parts (an outline part, a mesh part, one from another folder) designed at the same time into one
    output root: each folder holds exactly what that run writes alone."""
    box = tmp_path / "parts" / "box.toml"
    box.parent.mkdir()
    box.write_bytes(F._doc(F.bases()["box"].data))
    parts = [PLATE, "parts/l-bracket.toml", box]
    solo = {}
    for part in parts:
        name = Path(part).stem
        res = run_design(part, tmp_path / "solo" / name, "minimal")
        assert res.returncode in (0, 1), res.stderr
        solo[name] = snapshot(tmp_path / "solo" / name)
    root = tmp_path / "shared"
    procs = {Path(p).stem: subprocess.Popen(design_cmd(p, root / Path(p).stem, "minimal"), cwd=ROOT,
                                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
             for p in parts}
    for name, proc in procs.items():
        _, err = proc.communicate(timeout=300)
        assert proc.returncode in (0, 1), f"{name}: exit {proc.returncode}: {err}"
    for name in procs:
        assert snapshot(root / name) == solo[name], name
    assert sorted(p.name for p in root.iterdir()) == sorted(procs), (
        "temporary folders left in the shared root"
    )


@pytest.mark.parametrize("variant", [pytest.param("minimal", marks=pytest.mark.slow),  # two whole runs: ~5 s
                                     pytest.param("full", marks=[pytest.mark.slow,
                                                                            known_bug("dxf-hash-seed")])])
def test_identical_input_identical_bytes(variant, baseline, tmp_path):
    """Two runs (different processes, different hash seeds) write the same files with the same bytes."""
    src, first, _ = baseline(variant)
    res = run_design(LEVER, tmp_path / "again", variant, seed="12345")
    assert res.returncode in (0, 1), res.stderr
    second = snapshot(tmp_path / "again")
    assert "design.json" in first and "design.json" in second
    assert sorted(first) == sorted(second), "the runs wrote different files"
    differ = [f for f in first if first[f] != second[f]]
    assert not differ, f"files differ between identical runs: {differ}"


def test_identical_input_identical_bytes_in_process(tmp_path):
    """Also within one process (no state carried between runs): the same part, twice."""
    part = jawgen.load_part(ROOT / PLATE)
    jawgen.run(part, tmp_path / "a", jaws="none", report=False)
    jawgen.run(jawgen.load_part(ROOT / PLATE), tmp_path / "b", jaws="none", report=False)
    assert snapshot(tmp_path / "a") == snapshot(tmp_path / "b")


# ------------------------------------------------------------------------------------------------------------
# where the output goes: nothing of the user's may be lost

def _cli(*argv):
    return F.run_cli(list(argv))


@known_bug("output-replaces-foreign-dir")
def test_output_folder_with_other_files_is_not_wiped(tmp_path):
    """`jawgen design work/part.toml -o work` must not delete work/ (today the folder, part file included, is
    swapped out and removed): refuse with exit 2, or write beside the user's files."""
    work = tmp_path / "work"
    work.mkdir()
    (work / "thesis.txt").write_text("precious\n")
    (work / "part.toml").write_bytes((ROOT / "parts" / "no-grasp-plate.toml").read_bytes())
    rc, out, err, _ = _cli("design", work / "part.toml", "-o", work, "--no-report", "--jaws", "none", "-q")
    assert (work / "thesis.txt").read_text() == "precious\n"
    assert (work / "part.toml").is_file()
    assert rc in (1, 2), err


@known_bug("output-replaces-foreign-dir")
def test_output_path_that_is_a_file_is_not_replaced(tmp_path):
    """-o naming an existing file: exit 2 naming the option, and the file stays (today it becomes a folder and
    the file is left as a hidden .NAME.old-* beside it)."""
    target = tmp_path / "notes.txt"
    target.write_text("precious\n")
    rc, out, err, _ = _cli("design", ROOT / "parts" / "no-grasp-plate.toml", "-o", target, "--no-report",
                           "--jaws", "none", "-q")
    assert rc == 2, err
    assert target.is_file() and target.read_text() == "precious\n"


@known_bug("output-path-oserror")
@pytest.mark.parametrize("where", ["under-a-file", "too-long"])
def test_unwritable_output_path_is_bad_input(tmp_path, where):
    """-o that cannot be created is the user's input: exit 2 with one line, not 3 ("internal error, report
    it")."""
    (tmp_path / "afile").write_text("x")
    out = tmp_path / "afile" / "x" if where == "under-a-file" else tmp_path / ("x" * 300)
    rc, _, err, _ = _cli("design", ROOT / "parts" / "no-grasp-plate.toml", "-o", out, "--no-report", "--jaws",
                         "none", "-q")
    assert rc == 2, err
    assert len(err.strip().splitlines()) == 1 and err.startswith("jawgen: error: "), err


@known_bug("output-folder-mode")
def test_output_folder_permissions_follow_umask(tmp_path):
    """The output folder is created by tempfile.mkdtemp (mode 0700) and renamed: other users cannot read it.
    It should get the mode a plain mkdir gives (0777 & ~umask)."""
    umask = os.umask(0)
    os.umask(umask)
    jawgen.run(
        jawgen.load_part(ROOT / "parts" / "no-grasp-plate.toml"), tmp_path / "o", jaws="none", report=False
    )
    assert (tmp_path / "o").stat().st_mode & 0o777 == 0o777 & ~umask
