"""A small sample of bench/bench_jaws.py (issue 15): random convex parts whose tip designs must become jaws of
both styles that pass every check, and the pieces of the construction that make them (teeth at their contacts,
checks that do not fail on their own rounding, teeth carried by a web, jaws trimmed clear of each other)."""

import json
import math
import re
import sys
from pathlib import Path

import numpy as np
import pytest
import shapely
from conftest import run_cli

import jawgen
from jawgen import checks, pipeline
from jawgen.cad import profiles
from jawgen.folder_check import check_folder
from jawgen.grasp import search
from jawgen.grasp.sweep import swept_region

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "bench"))
import bench_jaws  # noqa: E402


def test_tooth_disc_has_a_vertex_at_its_contact():
    for radius in (0.5, 1.0, 2.5, 5.0):
        for angle in np.linspace(0.0, 2 * math.pi, 7):
            contact = np.array([3.0, 4.0]) + radius * np.array([math.cos(angle), math.sin(angle)])
            tooth = profiles.Tip("A", [3.0, 4.0], radius, contact)
            ring = np.asarray(profiles.tooth_disc(tooth).exterior.coords)
            assert np.min(np.hypot(*(ring - contact).T)) < 1e-12 * max(1.0, radius)
            assert np.allclose(np.hypot(*(ring - [3.0, 4.0]).T), radius)        # every vertex on the circle
            assert len(ring) - 1 == 4 * profiles.QUAD_SEGS


def test_limits_pass_values_equal_to_them_within_rel_tol():
    assert checks.at_most(1e-3 * (1 + 1e-12), 1e-3) and checks.at_least(0.3 * (1 - 1e-12), 0.3)
    assert not checks.at_most(1.001e-3, 1e-3) and not checks.at_least(0.2999, 0.3)
    assert checks.at_most(100.0 + 5e-8, 100.0) and not checks.at_most(100.0 + 2e-7, 100.0)  # relative to 100


def _part(tmp_path, i, radius):
    fields = bench_jaws.candidate_part(i)
    path = tmp_path / f"rand-{i:03d}.toml"
    path.write_text(bench_jaws.part_toml(f"rand-{i:03d}", fields, radius), encoding="utf-8")
    return path


@pytest.mark.slow
def test_rand015_keeps_its_teeth_on_the_body_and_jawgen_check_passes(tmp_path):
    """Bench part rand-015: its A' tooth was cut off its body in XZ (every ranked design failed `profile`
    before issue 15; then a web carried it). The cut came from the sweep at its pivot change, placed 17 mm off
    (the trajectory fix): now no tooth needs a web, and both styles pass every check, also in `jawgen
    check`."""
    res = pipeline.run(jawgen.load_part(_part(tmp_path, 15, None)), tmp_path / "out", report=False)
    assert res.exit_code == 0 and res.checks.ok, res.messages
    assert not any(p.carried for p in res.jaws.values())
    assert check_folder(tmp_path / "out").ok


def test_dxf_of_a_jaw_whose_tooth_a_web_carries(tmp_path):
    """A tooth the sweep cuts off (B in a pocket of the sweep): the DXF cuts its island from the same plate
    (PROFILE) and draws the web on its own layer WEB, its extents dimensioned."""
    import ezdxf
    from shapely.geometry import Point, box

    from jawgen.cad import export

    sweep = box(-30, 0, 12, 25).difference(Point(8, 15).buffer(1.0, quad_segs=64))
    tips = (
        profiles.Tip("A", [13, 10], 1.0, [12, 10]),
        profiles.Tip("B", [8, 15], 1.0, [9, 15], touches_from=0.5),
    )
    prof = profiles.tips_profile(
        profiles.JawInputs("right", tips, sweep, ((0.0, sweep), (0.5, sweep)), 0.5, 6.0, 20.0)
    )
    assert prof.carried and prof.web is not None
    path = export.write_dxf(tmp_path / "jaw.dxf", prof, export.jaw_layers(prof))
    kinds = [(e.dxftype(), e.dxf.layer) for e in ezdxf.readfile(path).modelspace()]
    assert ("LWPOLYLINE", "WEB") in kinds and kinds.count(("DIMENSION", "WEB")) == 2
    assert kinds.count(("LWPOLYLINE", "PROFILE")) == 1 + len(prof.carried)


@pytest.mark.slow
def test_3d_cut_jaw_with_a_web_reads_back_watertight_and_its_folder_checks(tmp_path):
    """Bench part rand-015 with --sweep 3d: the web added to the 3D-cut left swept jaw left two vertices 1e-8
    mm apart that float32 merged (`stl_roundtrip` failed, no files; `solids.WEB_INSET` fixed it, and since the
    trajectory fix that jaw needs no web). The design passes and `jawgen check` on the folder (the swept jaws
    rebuilt from the recorded mesh's 3D sweep) passes too."""
    out = tmp_path / "out"
    res = run_cli("design", _part(tmp_path, 15, None), "-o", out, "--no-report", "--sweep", "3d", "-q")
    assert res.returncode == 0, res.stdout + res.stderr
    checks_doc = json.loads((out / "checks.json").read_text())
    assert checks_doc["ok"] and any(c["name"] == "body_clearance_3d" for c in checks_doc["checks"])
    res = run_cli("check", out)
    assert res.returncode == 0, res.stdout + res.stderr


@pytest.mark.slow
@pytest.mark.parametrize("i, radius", [(0, 2.5), (8, 5.0)])
def test_bench_sample_passes_through_the_cli(tmp_path, i, radius):
    """Two bench parts whose teeth were 2.4 and 5.4 µm short of their contacts before issue 15 (teeth_reach):
    now `jawgen design` writes both styles and `jawgen check` passes on the folder."""
    out = tmp_path / "out"
    res = run_cli("design", _part(tmp_path, i, radius), "-o", out, "--no-report", "-q")
    assert res.returncode == 0, res.stderr
    doc = json.loads((out / "checks.json").read_text())
    assert doc["ok"] and {f"jaw_{s}_{t}.stl" for s in ("right", "left") for t in ("tips", "swept")} <= {
        p.name for p in out.iterdir()}
    assert run_cli("check", out).returncode == 0


@pytest.mark.slow
def test_point_tip_designs_whose_noses_fail_are_dropped_by_the_search_with_a_reason(tmp_path):
    """Bench parts rand-044 and rand-104 with point tips: every ranked design built jaws that failed, the 0.75
    mm nose straying 0.37 mm into the point-tip poses (nose_deviation) and tip B entering the part by 0.047 mm
    before θd (tip_penetration). The search's jaw screen now drops those designs before any jaw is built: no
    design, exit 1, and the reason names the tip and the amount (through the CLI for rand-044)."""
    res = run_cli("design", _part(tmp_path, 44, 0.0), "-o", tmp_path / "out44", "--no-report", "-q")
    doc = json.loads((tmp_path / "out44" / "design.json").read_text())
    assert res.returncode == 1 and not doc["feasible"]
    assert "point tip A is machined as a nose of radius 0.75 mm" in doc["reasons"][0], doc["reasons"]
    d = search.design(jawgen.load_part(_part(tmp_path, 104, 0.0)))
    assert not d.feasible and re.search(r"tip B would enter the part by 0\.0\d+ mm", d.reasons[0]), d.reasons


def test_jaw_screen_passes_the_lever_and_finds_a_nose_the_sweep_cuts_off():
    """The screen keeps the lever's best design (whose jaws pass every check), and its cut-off estimate (the
    necks `cad.profiles` tries) tells a nose wrapped by poses above, below and behind it from a free one."""
    lever = jawgen.load_part(Path(__file__).resolve().parent.parent / "parts" / "videotape-lever.toml")
    best = search.design(lever).best
    assert search.jaw_screen(lever, best) is None
    grip = lever.gripper
    part = shapely.box(-10.0, 0.5, -1.0, 9.5)                          # the part in front of the nose (x < 0)
    free = np.array([part], dtype=object)
    # poses below, behind and above the nose too: it sits in a pocket of the sweep that no neck leaves
    wrapped = np.array([part, shapely.box(-0.5, 0.5, 4.0, 3.8), shapely.box(2.2, 3.8, 4.0, 6.2),
                        shapely.box(-3.0, 6.2, 8.0, 30.0)], dtype=object)
    centre = np.array([-0.25, 5.0])
    for polys, cut in ((free, False), (wrapped, True)):
        air, body = search.jaw_body(np.repeat(polys, 5), "right", float(centre[0]), grip)
        assert search.nose_cut_off(centre, 0.75, "right", float(centre[0]), air, body, grip) is cut


@pytest.mark.slow
def test_sweep_at_a_pivot_change_stays_with_the_poses(tmp_path):
    """Bench part rand-015 lands on a second vertex at 2.2° while it turns: the certified sweep of the
    rotation placed the first piece's last pose at the next pivot's offset, 17 mm off (the left jaw lost the
    material between, and with point tips its A' nose). Now every piece's offset is continuous up to its ends
    and the sweep hugs the sampled poses."""
    d = search.design(jawgen.load_part(_part(tmp_path, 15, None)))
    traj = d.best.traj
    assert len(traj.segments("left")) >= 2                                  # the pivot change is there
    for side in ("right", "left"):
        segs = traj.motion_segments(side)
        for seg in segs:
            inner = np.linspace(seg.theta0, seg.theta1, 9)[1:-1]
            ends = seg.offset(np.array([seg.theta0, seg.theta1]))
            near = seg.offset(np.array([seg.theta0 + 1e-7, seg.theta1 - 1e-7]))
            assert np.allclose(ends, near, atol=1e-4) and np.all(np.isfinite(seg.offset(inner)))
            assert seg.offset_accel_bound(seg.theta0, seg.theta1) < 1e4            # mm/rad²: was 3e8
        region = swept_region(traj.geometry.vertices, segs, [], tol=1e-3)
        th = np.linspace(0.0, traj.theta_d, 200)
        poses = shapely.union_all(shapely.polygons(traj.part_vertices(side, th)))
        assert np.allclose(region.polygon.bounds, poses.bounds, atol=0.05)
