"""`jawgen poses`'s grasp column (issue 16, item 5): the pose list printed before any grasp is computed, the
progress on standard error, the parallel filling equal to the serial one, the per-transition budget and the
overall budget reported, and a column that does not grow with the tessellation of a curved part."""
from __future__ import annotations

import io
import json
import subprocess
import sys
import time
from pathlib import Path

import pytest
import trimesh

from jawgen.mesh import mesh_input, pose_groups
from jawgen.poses import CLUSTER_DEG, ProgressBar, fill_grasps, transition_task, transitions

ROOT = Path(__file__).resolve().parents[1]
LEVER_STL = ROOT / "parts" / "meshes" / "boss-lever.stl"
FRICTIONS = ("--mu-table", "0.2", "--mu-tip", "0.1")


def run_cli(*args, merge=False):
    """jawgen in a subprocess (stdout a pipe, block-buffered unless flushed); merge: stderr into stdout, so
    the output holds both streams in the order they were written."""
    return subprocess.run([sys.executable, "-m", "jawgen", *map(str, args)], cwd=ROOT, timeout=600, text=True,
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT if merge else subprocess.PIPE)


@pytest.fixture(scope="module")
def box_stl(tmp_path_factory) -> Path:
    """A 30 x 20 x 10 mm box: 6 stable poses, 24 transitions, each landing design about a second."""
    path = tmp_path_factory.mktemp("box") / "box.stl"
    trimesh.creation.box((30, 20, 10)).export(path)
    return path


def _without_seconds(rows):
    for r in rows:
        for t in r["transitions"]:
            t.pop("seconds", None)
    return rows


@pytest.mark.slow   # three pose tables through the CLI (~40 s of CPU)
def test_pose_list_first_progress_on_stderr_budget_cut_reported_parallel_equals_serial(box_stl):
    # one stream, in write order: the pose list comes before the first grasp result (the progress line of
    # transition 1); without the flush it would reach a pipe only at exit, after every progress line
    r = run_cli("poses", box_stl, *FRICTIONS, "--budget", "0", "-j", "1", merge=True)
    assert r.returncode == 0, r.stdout
    lines = r.stdout.splitlines()
    header = next(k for k, line in enumerate(lines) if line.strip().startswith("pose") and "prob" in line)
    progress = [k for k, line in enumerate(lines) if line.startswith("  grasps: ")]
    table = next(k for k, line in enumerate(lines) if line.startswith("  transitions"))
    assert header + 6 < progress[0], r.stdout            # the 6 pose lines, then the first grasp
    assert progress[-1] < table and "24/24 transitions" in lines[progress[-1]]
    # the budget cut is reported: on each transition, and counted in the table's heading
    assert "24 cut short by the 0 s budget" in lines[table]
    rows = [line for line in lines[table + 1:] if "→" in line]
    assert len(rows) == 24 and all("cut short after" in line and "(--budget)" in line for line in rows)

    # the progress is on standard error only: stdout (JSON) parses; -q silences it
    serial = run_cli("poses", box_stl, *FRICTIONS, "--budget", "0", "-j", "1", "--json")
    assert serial.returncode == 0 and "grasps: 24/24 transitions" in serial.stderr, serial.stderr
    parallel = run_cli("poses", box_stl, *FRICTIONS, "--budget", "0", "-j", "2", "--json", "-q")
    assert parallel.returncode == 0 and "grasps:" not in parallel.stderr, parallel.stderr
    # the parallel filling gives the serial one's results (but for the seconds each took)
    a, b = _without_seconds(json.loads(serial.stdout)), _without_seconds(json.loads(parallel.stdout))
    assert sum(len(r["transitions"]) for r in a) == 24 and a == b


def test_the_progress_bar_redraws_in_place_on_a_terminal(monkeypatch):
    class Tty(io.StringIO):
        def isatty(self):
            return True

    err = Tty()
    monkeypatch.setattr(sys, "stderr", err)
    bar = ProgressBar(True)
    for k in range(1, 5):
        bar(k, 4)
    text = err.getvalue()
    assert text.count("\r  grasps [") == 4 and "] 4/4 (" in text and text.endswith("\n")
    assert "#" * 30 in text and "\n" not in text[:-1]      # one line, redrawn
    err = io.StringIO()                                     # not a terminal: a line per tenth
    monkeypatch.setattr(sys, "stderr", err)
    ProgressBar(True)(4, 4)
    assert err.getvalue().startswith("  grasps: 4/4 transitions (")
    err = io.StringIO()
    monkeypatch.setattr(sys, "stderr", err)
    ProgressBar(False)(4, 4)                                # -q
    assert err.getvalue() == ""


@pytest.mark.slow   # a pose table through the CLI (~10 s of CPU)
def test_the_overall_budget_stops_the_column_and_says_how_many_it_left(box_stl):
    r = run_cli("poses", box_stl, *FRICTIONS, "--budget", "0", "-j", "1", "--total-budget", "2")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    left = [line for line in lines if "grasp: — (not computed: the overall budget of 2 s ran out" in line]
    done = [line for line in lines if "grasp: no:" in line]
    assert left and done and len(left) + len(done) == 24, r.stdout   # 24 transitions take ~15 s
    assert f"note: {len(left)} of 24 transitions not computed: the overall budget of 2 s ran out" in r.stdout


def test_the_overall_budget_stops_running_workers():
    """The lever's 4 -> 7 tries its landing and seven partial targets (tens of seconds): two workers are
    stopped at the overall budget, not waited for."""
    data = {"mesh": str(LEVER_STL), "units": "mm", "density": 2.7, "mu_table": 0.2, "mu_tip": 0.1,
            "epsilon": 0.2}
    source = mesh_input(data, ROOT, confine=False)
    t = next(t for t in transitions(source) if t["from"] == 4 and t["to"] == 7)
    task = transition_task(source, data, "lever", t, 120.0)
    start = time.monotonic()
    results = fill_grasps([task, task], 2, lambda done, total: None, total_budget_s=1.0)
    assert time.monotonic() - start < 15.0
    assert all(r["grasp"] is None and r["over_budget"] and "overall budget of 1 s" in r["reason"]
               for r in results)


def test_a_fine_cylinder_has_as_many_transitions_as_a_coarse_one(tmp_path):
    """Per pose group, not per facet: a cylinder's strips (0.7° and 0.14° apart at 500 and 2,500 sections)
    are stable poses a user cannot tell apart; rolling from one strip to the next is no transition, and the
    strips a cap borders are one transition per pose group. Before, 1,770 and 7,770 transitions (each a
    design search on a 500- or 2,500-gon), so the column grew with the tessellation."""
    counts = []
    for sections in (500, 2500):          # 2,000 and 10,000 triangles
        path = tmp_path / f"cylinder{sections}.stl"
        trimesh.creation.cylinder(radius=10, height=30, sections=sections).export(path)
        source = mesh_input({"mesh": str(path), "units": "mm"}, tmp_path, confine=False)
        groups = pose_groups(source.poses, CLUSTER_DEG)
        first = {g["index"] for g in groups}
        group_of = {m: g["index"] for g in groups for m in g["members"]}
        todo = transitions(source)
        assert {t["from"] for t in todo} <= first
        for t in todo:
            normal_from, normal_to = source.poses[t["from"]].normal, source.poses[t["to"]].normal
            assert normal_from @ normal_to < 0.999 and group_of[t["to"]] != group_of[t["from"]]
            assert t["to"] in source.poses[t["from"]].neighbours          # a real roll across a hull edge
        pairs = [(group_of[t["from"]], group_of[t["to"]]) for t in todo]
        assert len(pairs) == len(set(pairs))                               # each group pair once
        counts.append(len(todo))
    assert counts[0] == counts[1] < 600, counts


def test_the_hull_and_poses_are_computed_once_for_every_transition(monkeypatch):
    """Before, planar_problem recomputed stable_poses for each transition (88 of 243 s on a 3,290-triangle
    part): the pose table computes them once and hands them to every transition."""
    import jawgen.mesh

    calls = []
    original = jawgen.mesh.stable_poses
    monkeypatch.setattr(jawgen.mesh, "stable_poses", lambda *a, **k: calls.append(1) or original(*a, **k))
    data = {"mesh": str(LEVER_STL), "units": "mm", "mu_table": 0.2, "mu_tip": 0.1}
    source = mesh_input(data, ROOT, confine=False)
    todo = transitions(source)
    tasks = [transition_task(source, data, "lever", t, 0.0) for t in todo]
    assert len(tasks) == len(todo) > 20 and len(calls) == 1
