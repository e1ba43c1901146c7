"""A part file's `mesh` path (issue 16, item 5; docs/meshes.md "Mesh paths"): on the command line any path the
user gives (an absolute path to their own CAD export, outside the part file's folder) is read; where input is
not the user's own it stays confined to the part file's folder: `jawgen batch`, the web tool's jobs."""
from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
from conftest import run_cli

from jawgen.errors import PartError
from jawgen.web.jobs import JobSpec, load_job_part

ROOT = Path(__file__).resolve().parents[1]
LEVER_STL = ROOT / "parts" / "meshes" / "boss-lever.stl"


def _own_lever(folder: Path) -> Path:
    """parts/boss-lever.toml with its mesh named by an absolute path outside `folder`."""
    folder.mkdir(parents=True, exist_ok=True)
    text = (ROOT / "parts" / "boss-lever.toml").read_text()
    assert 'mesh = "meshes/boss-lever.stl"' in text
    path = folder / "lever.toml"
    path.write_text(text.replace('mesh = "meshes/boss-lever.stl"', f'mesh = "{LEVER_STL.as_posix()}"'))
    return path


def test_analyze_reads_an_absolute_mesh_path_outside_the_part_files_folder(tmp_path):
    part = _own_lever(tmp_path / "mine")
    r = run_cli("analyze", part, "--json")
    assert r.returncode == 0, r.stderr
    assert "points outside" not in r.stderr and json.loads(r.stdout)


@pytest.mark.slow   # a whole design through the CLI (~10 s of CPU)
def test_design_reads_an_absolute_mesh_path_outside_the_part_files_folder(tmp_path):
    part = _own_lever(tmp_path / "mine")
    out = tmp_path / "out"
    r = run_cli("design", part, "-o", out, "--no-report", "--jaws", "none", "--no-robustness", "-q")
    assert r.returncode == 0, r.stdout + r.stderr
    doc = json.loads((out / "design.json").read_text())
    assert doc["feasible"] and doc["part"] == "boss-lever" and doc["part_input"]["target_angle"] == 20.0


def test_batch_refuses_a_mesh_outside_the_part_files_folder(tmp_path):
    part = _own_lever(tmp_path / "theirs")
    r = run_cli("batch", part.parent, "-o", tmp_path / "out", "--no-report", "--jaws", "none")
    assert r.returncode == 2, r.stdout + r.stderr
    assert "lever.toml: bad input: mesh:" in r.stderr and "points outside the part file's folder" in r.stderr
    with open(tmp_path / "out" / "summary.csv", newline="") as f:
        (row,) = list(csv.DictReader(f))
    assert row["status"] == "bad input" and "points outside" in row["message"]
    assert not (tmp_path / "out" / "boss-lever").exists()       # nothing designed from it


def test_a_web_job_confines_its_mesh_to_the_job_folder(tmp_path):
    table = {"units": "mm", "density": 2.7, "mu_table": 0.2, "mu_tip": 0.1, "initial_pose": 4,
             "toppling_edge": 0, "target_angle": 20.0}
    # a mesh the server did not receive as an upload: the job's table names a path of the server's
    for escape in (LEVER_STL.as_posix(), "../boss-lever.stl"):
        spec = JobSpec(table={**table, "mesh": escape}, mesh_hash="", mesh_suffix="", jaws="none",
                       report=False)
        with pytest.raises(PartError, match="points outside the part file's folder"):
            load_job_part(spec, tmp_path)
