"""`jawgen poses` and `jawgen design --from-pose/--to-pose` on bare meshes and mesh part files, and the traits
of real CAD exports (issue 16, items 2 and 5), reproduced with generated meshes: fine tessellations of curved
faces, thousands of triangles, a pivot on a nearly flat turn, open edges, several bodies."""
from __future__ import annotations

import json
import os
import re
from pathlib import Path

import numpy as np
import pytest
import shapely
import trimesh
from conftest import run_cli

from jawgen.cad.export import write_3mf
from jawgen.mesh import (
    _outline_from_pivot,
    load_mesh,
    load_mesh_repaired,
    mass_properties,
    mesh_input,
    planar_problem,
    pose_groups,
    repair_mesh,
    stable_poses,
)
from jawgen.part import PartError, load_part, part_from_dict
from jawgen.poses import grasp_for_transition, grasp_text, partial_angles, transition_task, transitions

ROOT = Path(__file__).resolve().parents[1]
LEVER_STL = ROOT / "parts" / "meshes" / "boss-lever.stl"


def stadium(
    segments: int, length: float = 40.0, radius: float = 10.0, depth: float = 12.0
) -> trimesh.Trimesh:
    """A slot profile (two half circles of `segments` each) extruded by `depth`: 8 * segments + 4 triangles,
    a finely tessellated curved face whose strips meet the flat faces at 180/segments degrees."""
    a = np.linspace(-np.pi / 2, np.pi / 2, segments + 1)
    right = np.column_stack([length / 2 + radius * np.cos(a), radius * np.sin(a)])
    left = np.column_stack([-length / 2 - radius * np.cos(a), -radius * np.sin(a)])
    return trimesh.creation.extrude_polygon(shapely.Polygon(np.vstack([right, left])), depth)


# ------------------------------------------------------------------------------------------------------------
# curved parts: thousands of triangles, nearly collinear hull vertices

# 3,004 and 7,004 triangles
@pytest.mark.parametrize("segments", [375, pytest.param(875, marks=pytest.mark.slow)])
def test_fine_curved_tessellation_gives_poses_and_every_planar_problem(segments):
    mesh = stadium(segments)
    com = mass_properties(mesh).com
    poses = stable_poses(mesh, com)   # 7,004 triangles: "too degenerate to pair facets" before
    assert sum(p.stable for p in poses) == 6   # two flat sides, two end faces, the two caps
    assert sum(p.probability for p in poses) == pytest.approx(1.0)
    for pose in poses[:6]:
        for other in sorted(set(pose.neighbours.tolist()))[:: max(1, segments // 40)]:
            pp = planar_problem(mesh, com, pose.index, target_pose=other, poses=poses)
            assert np.array_equal(pp.outline[0], [0.0, 0.0]) and pp.outline[1][1] == 0.0 < pp.outline[1][0]
            assert pp.target_angle == pytest.approx(
                np.arccos(np.clip(pose.normal @ poses[other].normal, -1, 1))
            )


def test_the_pivot_stays_a_corner_however_flat_the_turn():
    # the facet across the pivot rises at 1e-7 rad: the collinear test (tol 1e-5) dropped C, an internal error
    tol = 1e-5
    xz = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [-10.0, 10.0], [-10.0, 1e-6], [5.0, 3e-6]])
    outline = _outline_from_pivot(xz, tol)
    assert np.array_equal(outline[0], [0, 0]) and np.array_equal(outline[1], [10, 0])
    assert len(outline) == 5


def test_nearly_coplanar_resting_faces_are_grouped_with_probabilities_summed():
    box = trimesh.creation.box((30, 20, 10)).subdivide().subdivide()
    rng = np.random.default_rng(3)
    bottom = np.isclose(box.vertices[:, 2], -5)
    box.vertices[bottom, 2] += rng.uniform(0, 2e-3, bottom.sum())   # a face flat to 2 µm, not to 1e-6
    poses = stable_poses(box, mass_properties(box).com)
    groups = pose_groups(poses, 2.0)
    down = [g for g in groups if poses[g["index"]].normal[2] < -0.999]
    assert len(down) == 1 and down[0]["spread_deg"] < 2.0
    assert down[0]["probability"] == pytest.approx(sum(poses[m].probability for m in down[0]["members"]))
    assert [g["probability"] for g in groups] == sorted((g["probability"] for g in groups), reverse=True)
    assert sum(g["probability"] for g in groups) == pytest.approx(1.0)


# ------------------------------------------------------------------------------------------------------------
# open meshes and several bodies: repair with pymeshfix

def _needs_pymeshfix():
    """Skip without pymeshfix (the [mesh] extra), except under CI (CI=true), whose test extra installs it."""
    if os.environ.get("CI") == "true":
        import pymeshfix  # noqa: F401  (a missing install step fails here)
    else:
        pytest.importorskip("pymeshfix")


def _open_two_bodies():
    box = trimesh.creation.box((10, 10, 10))
    other = box.copy()
    other.apply_translation((30, 0, 0))
    return trimesh.util.concatenate([trimesh.Trimesh(box.vertices, box.faces[1:], process=True), other])


def test_repair_closes_open_edges_body_by_body_and_reports_it(tmp_path):
    _needs_pymeshfix()
    mesh = _open_two_bodies()
    assert not mesh.is_watertight
    fixed, made = repair_mesh(mesh)
    assert fixed.is_watertight and made.open_edges_before == 3 and made.open_edges_after == 0
    assert made.bodies_before == 2 and made.bodies_dropped == 0
    assert made.volume_after == pytest.approx(2000.0) and made.volume_before == pytest.approx(
        2000.0, rel=0.05
    )
    path = tmp_path / "open.stl"
    mesh.export(path)
    with pytest.raises(ValueError, match="not watertight.*3 open edges.*repair"):
        load_mesh(path)
    loaded, made = load_mesh_repaired(path, repair=True)
    assert loaded.is_watertight and "closed 3 of 3 open edges" in made.describe()


def test_a_large_repair_is_refused_with_its_numbers():
    _needs_pymeshfix()
    sheet = trimesh.Trimesh([[50, 0, 0], [60, 0, 0], [60, 10, 0], [50, 10, 0]], [[0, 1, 2], [0, 2, 3]])
    mesh = trimesh.util.concatenate([trimesh.creation.box((10, 10, 10)), sheet])
    with pytest.raises(ValueError, match=r"too much to trust \(closed .* dropped 1 of 2 bodies.*volume"):
        repair_mesh(mesh)


# ------------------------------------------------------------------------------------------------------------
# the grasp column: partial targets, the time budget

def test_partial_angles_try_the_landing_then_every_5_degrees_down():
    assert partial_angles(45.0) == [45.0, 40.0, 35.0, 30.0, 25.0, 20.0, 15.0, 10.0, 5.0]
    assert partial_angles(12.5) == [12.5, 10.0, 5.0]
    assert partial_angles(3.0) == [3.0]


def _lever_task(to: int, budget: float):
    data = {
        "mesh": str(LEVER_STL),
        "units": "mm",
        "density": 2.7,
        "mu_table": 0.2,
        "mu_tip": 0.1,
        "epsilon": 0.2,
    }
    source = mesh_input(data, ROOT, confine=False)
    todo = [t for t in transitions(source) if t["from"] == 4 and t["to"] == to]
    return transition_task(source, data, "lever", todo[0], budget)


@pytest.mark.slow
def test_boss_lever_pose_4_to_7_has_a_partial_grasp():
    # the landing (45°) has none; the table said "no" for it although its own part file designs it at 20°
    result = grasp_for_transition(_lever_task(7, budget=120))
    assert result["grasp"] is True and result["partial"] and result["target_angle_deg"] < 45
    assert result["toppling_edge"] == 0 and result["tried_deg"][0] == 45.0
    # the "yes" in words: where, the part-file fields that design it, and the design's key numbers
    text, tips = grasp_text(result, "mm"), result["tips"]
    angle = result["target_angle_deg"]
    assert text.startswith(f"grasp: yes part-way, at {angle:.0f}° (toppling_edge = 0, "
                           f"target_angle = {angle:g})")
    assert f"dA = {tips['d_A']:.4g}, dA' = {tips['d_A_prime']:.4g}, xAB = {tips['x_AB']:.4g} mm" in text


def test_a_spent_budget_cuts_a_transition_short_and_says_so():
    result = grasp_for_transition(_lever_task(7, budget=0.0))
    assert (
        result["grasp"] is False
        and result["cut_short"]
        and result["tried_deg"] == [45.0]
        and result["reason"]
    )
    # the "no" in words: its reason, and that the budget cut it short
    assert grasp_text(result, "mm") == f"grasp: no: {result['reason']}; cut short after " \
                                      f"{result['seconds']:.1f} s (--budget)"


# ------------------------------------------------------------------------------------------------------------
# the command line

def test_poses_on_a_bare_mesh_lists_poses_without_frictions(tmp_path):
    mesh = stadium(375)
    path = tmp_path / "slot.stl"
    mesh.export(path)
    r = run_cli("poses", path)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert "6 stable poses" in lines[0] and "units: mm" in r.stdout and "uniform" in r.stdout
    assert "grasp: — (needs --mu-table and --mu-tip)" in r.stdout
    assert "internal error" not in r.stderr


def test_poses_json_of_a_part_file_without_target_and_a_mesh_outside_its_folder(tmp_path):
    part = tmp_path / "lever.toml"
    part.write_text(f'units = "mm"\nmesh = "{LEVER_STL}"\ndensity = 2.7\n')
    r = run_cli("poses", part, "--json", "--no-grasps")
    assert r.returncode == 0, r.stderr
    rows = json.loads(r.stdout)
    assert all({"normal", "stable", "probability", "group", "transitions"} <= set(p) for p in rows)
    assert rows[4]["stable"] and [t["to"] for t in rows[4]["transitions"]] == [0, 1, 5, 7]
    with pytest.raises(PartError, match="outside the part file's folder"):   # a batch keeps confinement
        part_from_dict({"units": "mm", "mesh": str(LEVER_STL), "density": 2.7, "mu_table": 0.2, "mu_tip": 0.1,
                        "toppling_edge": 0, "target_angle": 20}, base=tmp_path)


def test_poses_warns_of_a_mistyped_key_and_strict_makes_it_bad_input(tmp_path):
    """As `jawgen design`: an unknown part-file key is a warning naming the closest known key; --strict: exit
    2."""
    part = tmp_path / "lever.toml"
    part.write_text(f'units = "mm"\nmesh = "{LEVER_STL}"\ndensty = 2.7\nx_note = "mine"\n'
                    f'[gripper]\ntip_radus = 3\n')
    r = run_cli("poses", part, "--json", "--no-grasps")
    assert r.returncode == 0, r.stderr
    assert "did you mean density?" in r.stderr and "did you mean tip_radius?" in r.stderr
    assert "x_note" not in r.stderr                          # other tools' keys pass through silently
    r = run_cli("poses", part, "--json", "--no-grasps", "--strict")
    assert r.returncode == 2 and "--strict refuses" in r.stderr and "densty" in r.stderr, r.stderr
    assert r.stdout == ""
    part.write_text(f'units = "mm"\nmesh = "{LEVER_STL}"\ndensity = 2.7\n')
    assert run_cli("poses", part, "--json", "--no-grasps", "--strict").returncode == 0


@pytest.mark.slow   # a whole design (or pose table) through the CLI: quick selection stays quick
def test_poses_pictures_draw_each_pose_group(tmp_path):
    pytest.importorskip("matplotlib")
    r = run_cli("poses", "parts/l-bracket.toml", "--no-grasps", "--pictures", tmp_path / "pics")
    assert r.returncode == 0, r.stderr
    pictures = sorted(p.name for p in (tmp_path / "pics").iterdir())
    assert pictures == ["pose_0.png", "pose_1.png", "pose_2.png", "pose_3.png", "pose_4.png"]


def test_target_angle_contradicting_target_pose_is_an_error(tmp_path):
    part = tmp_path / "lever.toml"
    part.write_text(f'units = "mm"\nmesh = "{LEVER_STL}"\ndensity = 2.7\nmu_table = 0.2\nmu_tip = 0.1\n'
                    'initial_pose = 4\ntarget_pose = 7\ntarget_angle = 30\n')
    r = run_cli("design", part, "-o", tmp_path / "o")
    assert r.returncode == 2
    assert "target_angle" in r.stderr and "contradicts target_pose = 7" in r.stderr and "45.000" in r.stderr
    part.write_text(part.read_text().replace("target_angle = 30", "target_angle = 45"))
    assert load_part(part).target_angle == 45


@pytest.mark.slow   # a whole design (or pose table) through the CLI: quick selection stays quick
def test_design_from_pose_to_pose_on_a_bare_mesh(tmp_path):
    r = run_cli("design", LEVER_STL, "--from-pose", "4", "--to-pose", "7", "-o", tmp_path / "o")
    assert r.returncode == 2 and "--mu-table and --mu-tip" in r.stderr
    r = run_cli("design", LEVER_STL, "--from-pose", "4", "--to-pose", "7", "--target-angle", "20",
                "--mu-table", "0.2", "--mu-tip", "0.1", "--density", "2.7", "-o", tmp_path / "o",
                "--no-report", "--jaws", "none", "--no-robustness")
    assert r.returncode == 0, r.stdout + r.stderr
    doc = json.loads((tmp_path / "o" / "design.json").read_text())
    assert doc["feasible"] and doc["target_angle_deg"] == pytest.approx(20.0)
    assert not list(tmp_path.glob("*.toml"))   # no part file written


def test_flatness_merges_a_face_tessellated_flat_only_to_its_chordal_error(tmp_path):
    box = trimesh.creation.box((30, 20, 10)).subdivide().subdivide()
    rng = np.random.default_rng(3)
    bottom = np.isclose(box.vertices[:, 2], -5)
    box.vertices[bottom, 2] += rng.uniform(0, 2e-3, bottom.sum())
    com = mass_properties(box).com
    exact, merged = stable_poses(box, com), stable_poses(box, com, flatness_deg=0.25)
    down = [p for p in merged if p.normal[2] < -0.999]
    assert len([p for p in exact if p.normal[2] < -0.999]) > 1 and len(down) == 1
    assert down[0].stable and 0 < down[0].depth <= 2e-3 and len(down[0].facet_vertices) == 4
    assert len(merged) == 6 and all(p.stable for p in merged)
    pp = planar_problem(box, com, down[0].index, target_pose=int(down[0].neighbours[0]), poses=merged)
    assert np.array_equal(pp.outline[0], [0, 0]) and pp.outline[1][1] == 0 and pp.outline[1][0] > 0
    assert pp.target_angle == pytest.approx(np.pi / 2, abs=1e-3)
    path = tmp_path / "noisy.stl"
    box.export(path)
    r = run_cli("poses", path, "--no-grasps", "--flatness", "0.25", "--json")
    assert r.returncode == 0, r.stderr
    assert len(json.loads(r.stdout)) == 6
    with pytest.raises(PartError, match="flatness"):
        mesh_input({"mesh": str(path), "units": "mm", "flatness": -1}, tmp_path, confine=False)


# ------------------------------------------------------------------------------------------------------------
# a full roll (target_pose, no target_angle) and targets at θn (audit of issue 16)

LEVER_3_TO_5 = 36.162957701958966   # boss-lever's landing from pose 3 onto pose 5 (θn); 6 decimals round up


def _design_json(r, folder):
    assert r.returncode in (0, 1), r.stdout + r.stderr   # designed, or "no compensatory grasp" with reasons
    return json.loads((folder / "design.json").read_text())


def test_target_pose_without_target_angle_designs_the_full_roll(tmp_path):
    # "target_angle: missing" before, though docs/meshes.md and the contradiction error say to omit it
    part = tmp_path / "lever.toml"
    part.write_text(f'units = "mm"\nmesh = "{LEVER_STL}"\ndensity = 2.7\nmu_table = 0.2\nmu_tip = 0.1\n'
                    'initial_pose = 3\ntarget_pose = 5\n')
    fast = ("--no-report", "--jaws", "none", "--no-robustness")
    doc = _design_json(run_cli("design", part, "-o", tmp_path / "a", *fast), tmp_path / "a")
    assert doc["target_angle_deg"] == pytest.approx(LEVER_3_TO_5, abs=1e-9)
    # the 3-decimal landing the contradiction error prints is the same full roll, not "beyond θn"
    part.write_text(part.read_text() + "target_angle = 36.163\n")
    doc = _design_json(run_cli("design", part, "-o", tmp_path / "b", *fast), tmp_path / "b")
    assert doc["target_angle_deg"] == pytest.approx(LEVER_3_TO_5, abs=1e-9)
    r = run_cli("design", LEVER_STL, "--from-pose", "4", "--to-pose", "7", "--mu-table", ".2",
                "--mu-tip", ".1", "-o", tmp_path / "c", *fast)
    assert "missing" not in r.stderr
    assert _design_json(r, tmp_path / "c")["target_angle_deg"] == pytest.approx(45.0, abs=1e-9)


def test_partial_angles_never_round_past_the_landing():
    assert partial_angles(LEVER_3_TO_5)[0] == LEVER_3_TO_5          # round(…, 6) gave 36.162958 > θn
    assert all(a <= LEVER_3_TO_5 for a in partial_angles(LEVER_3_TO_5))


BEYOND = r"([\d.]+)° is beyond .* θn = ([\d.]+)°.*<= ([\d.]+)"


def test_a_target_a_rounding_beyond_theta_n_is_theta_n_and_a_refusal_prints_different_numbers(tmp_path):
    base = ("design", "parts/boss-lever.toml", "--from-pose", "3", "--to-pose", "5", "--no-report", "--jaws",
            "none", "--no-robustness")
    # 36.162958 (θn to 6 decimals, as `poses --json` prints it): θn, within tol.target_snap_deg = 1e-6°
    doc = _design_json(run_cli(*base, "--target-angle", "36.162958", "-o", tmp_path / "a"), tmp_path / "a")
    assert doc["target_angle_deg"] == pytest.approx(LEVER_3_TO_5, abs=1e-9)
    r = run_cli(*base, "--target-angle", "36.162959", "-o", tmp_path / "b")       # 1.3e-6° beyond θn
    assert r.returncode == 2 and "beyond the next stable orientation" in r.stderr, r.stderr
    given, theta_n, bound = re.search(BEYOND, r.stderr).groups()
    assert given == "36.162959" and theta_n == bound == "36.162958"   # not "36.163° is beyond θn = 36.163°"
    r = run_cli(*base, "--target-angle", "37", "-o", tmp_path / "c")
    given, theta_n, bound = re.search(BEYOND, r.stderr).groups()
    assert given != theta_n and float(bound) <= LEVER_3_TO_5 + 1e-6   # the bound it prints is accepted


@pytest.mark.slow   # the grasp column of all 31 transitions (each its landing only: --budget 0)
def test_the_grasp_column_tries_the_landing_design_runs_for_target_pose(tmp_path):
    # 9 of boss-lever's 32 landings were refused: "36.163° is beyond ... θn = 36.163°" (2->6, 5->3, ...);
    # 31 since a roll of less than 2° onto a neighbour (0 -> 15 at 0.49°) is no transition a user can tell
    r = run_cli("poses", LEVER_STL, "--mu-table", ".2", "--mu-tip", ".1", "--json", "--budget", "0",
                "-j", "1")
    assert r.returncode == 0, r.stderr
    rows = json.loads(r.stdout)
    column = {(p["index"], t["to"]): t for p in rows for t in p["transitions"]}
    assert len(column) == 31 and (0, 15) not in column
    assert not [k for k, t in column.items() if "beyond" in t["reason"]]
    t = column[(3, 5)]
    assert t["tried_deg"] == [LEVER_3_TO_5]
    doc = _design_json(run_cli("design", LEVER_STL, "--from-pose", "3", "--to-pose", "5", "--mu-table", ".2",
                               "--mu-tip", ".1", "-o", tmp_path / "o", "--no-report", "--jaws", "none",
                               "--no-robustness"), tmp_path / "o")
    assert doc["target_angle_deg"] == pytest.approx(t["tried_deg"][0], abs=1e-9)
    # the same design, the same words
    assert doc["feasible"] == t["grasp"] and doc["reasons"][0] == t["reason"]


# ------------------------------------------------------------------------------------------------------------
# the pose list's options and inputs: --com, --units, 3MF

def _box_stl(tmp_path) -> Path:
    path = tmp_path / "box.stl"
    trimesh.creation.box((30, 20, 10)).export(path)        # centred: z from -5 to 5
    return path


def test_poses_com_and_units_are_the_file_units(tmp_path):
    path = _box_stl(tmp_path)
    rows = json.loads(run_cli("poses", path, "--no-grasps", "--json").stdout)
    down = next(r for r in rows if r["normal"][2] < -0.999)
    assert down["height"] == pytest.approx(5.0) and down["area"] == pytest.approx(600.0)
    # a COM 1 unit above the bottom face: that pose is 1 high; the file's units are cm, said in the output
    r = run_cli("poses", path, "--no-grasps", "--com", "0", "0", "-4", "--units", "cm")
    assert r.returncode == 0, r.stderr
    assert "units cm" in r.stdout.splitlines()[0]
    assert "units: mm" not in r.stdout and "uniform" not in r.stdout
    rows = json.loads(run_cli("poses", path, "--no-grasps", "--json", "--com", "0", "0", "-4", "--units",
                              "cm").stdout)
    down = next(r for r in rows if r["normal"][2] < -0.999)
    assert down["height"] == pytest.approx(1.0) and down["area"] == pytest.approx(600.0)   # cm and cm²
    up = next(r for r in rows if r["normal"][2] > 0.999)
    assert up["height"] == pytest.approx(9.0)
    assert down["probability"] > up["probability"]    # the heavy side down is the likelier landing


def test_poses_reads_a_3mf_or_names_the_package_it_needs(tmp_path):
    # jawgen's own writer (trimesh cannot write a 3MF without lxml either)
    path = tmp_path / "box.3mf"
    write_3mf(path, trimesh.creation.box((30, 20, 10)))
    r = run_cli("poses", path, "--no-grasps", "--json")
    try:
        import lxml  # noqa: F401
    except ModuleNotFoundError:
        # as docs/errors.md promises
        assert r.returncode == 2 and "needs the Python package 'lxml'" in r.stderr, r.stderr
        assert "No module named" not in r.stderr
    else:
        assert r.returncode == 0, r.stderr
        assert sum(p["stable"] for p in json.loads(r.stdout)) == 6
