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



class _Solid:
    """A stand-in for a jaw solid: `check_finger_mass` reads only its volume (mm³)."""

    def __init__(self, volume):
        self._volume = volume

    def volume(self):
        return self._volume


def test_datasheet_limits_pass_a_value_equal_to_them_within_rel_tol():
    """finger_length, guide_moment and finger_mass (issue 21's limits) compare as every other check does
    (`checks.at_most`): a limit equal to the measured value but for 1e-12 relative rounding passes, one 1e-6
    below it fails. They compared with a plain <= before."""
    from jawgen.part import Gripper, jaw_density

    sweep = shapely.box(-30, 0, 12, 25)
    tips = (profiles.Tip("A", [13, 10], 1.0, [12, 10]),)
    inputs = profiles.JawInputs("right", tips, sweep, ((0.0, sweep),), 0.5, 6.0, 20.0)
    prof = profiles.tips_profile(inputs)
    solid = _Solid(1234.5)
    length = checks.finger_length(prof)
    offset = profiles.JawInputs("right", tips, sweep, ((0.0, sweep),), 0.5, 6.0, 20.0,
                                Gripper(guide_offset=7.0))
    moment = checks.guide_moment(prof, offset)
    mass = solid.volume() * jaw_density(inputs.spec) * 1e-6
    for rel, ok in ((1 - 1e-12, True), (1 - 1e-6, False)):
        grip = Gripper(max_finger_length=length * rel, guide_offset=7.0, max_moment=moment * rel,
                       max_finger_mass=mass * rel)
        at = profiles.JawInputs("right", tips, sweep, ((0.0, sweep),), 0.5, 6.0, 20.0, grip)
        found = {c.name: c for c in checks.limit_checks(prof, at, solid)}
        assert set(found) == {"finger_length", "guide_moment", "finger_mass"}
        assert all(c.ok is ok for c in found.values()), (rel, found)
        assert found["finger_length"].value == pytest.approx(length, rel=1e-15)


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


@pytest.mark.parametrize("make", [profiles.tips_profile, profiles.swept_profile])
def test_a_jaw_trimmed_clear_of_the_other_keeps_its_teeth_and_guiding_surfaces(make):
    """Item 2: a jaw whose material would meet the other jaw at θd (`other`, here a block under its tooth) is
    trimmed by construction (`profiles.trim_clear_of`, what `build.trimmed_pair` applies): at least the gap
    from the other jaw, the tooth and the material along the sweep away from the other jaw kept, every 2D
    check still passing; a trim that would take the mount raises (a `profile` failure naming it, not a
    collision)."""
    sweep = shapely.box(-30, 0, 12, 25)
    tips = (profiles.Tip("A", [13, 10], 1.0, [12, 10]),)
    inputs = profiles.JawInputs("right", tips, sweep, ((0.0, sweep), (0.5, sweep)), 0.5, 6.0, 20.0)
    prof = make(inputs)
    other, gap = shapely.box(11.0, 0.0, 16.0, 6.0), 0.15
    assert prof.material.distance(other) < gap                         # the two jaws would meet
    trimmed = profiles.trim_clear_of(prof, other, gap)
    assert checks.at_least(trimmed.material.distance(other), gap)
    assert trimmed.dimensions["trimmed_for_jaw_gap"] == gap
    tooth = profiles.tooth_disc(prof.teeth[0])          # kept (re-polygonised: µm² off; teeth_reach: mm²)
    assert tooth.difference(trimmed.material).area < 1e-4 and checks.check_teeth_reach(trimmed, inputs).ok
    away = prof.material.difference(other.buffer(3.0))                  # beyond cut + wall_min + tool radius
    assert away.difference(trimmed.material).area < 1e-4 * away.length     # kept, but for 16-gon fillets
    assert all(c.ok for c in checks.check_profile(trimmed, inputs)), [
        c.message for c in checks.check_profile(trimmed, inputs) if not c.ok]
    with pytest.raises(ValueError, match="cuts its mount"):
        profiles.trim_clear_of(prof, prof.material.envelope, gap)


@pytest.mark.slow
def test_a_candidate_failing_a_cheap_check_is_rejected_before_its_solids(tmp_path):
    """Item 6: with fail_fast (how the pipeline tries its ranked candidates) a candidate whose jaws fail a
    cheap 2D check (here tooth_stress: a grip force no tooth stands) gets no solids and no mesh or slow
    checks; without it every jaw is built and checked in full (the same failure among them)."""
    import dataclasses

    from jawgen import jaws

    lever = jawgen.load_part(Path(__file__).resolve().parent.parent / "parts" / "videotape-lever.toml")
    lever = dataclasses.replace(lever, gripper=dataclasses.replace(lever.gripper, grip_force=1e6))
    design = search.design(lever)
    (tmp_path / "fast").mkdir()
    (tmp_path / "full").mkdir()
    fast = jaws.build_and_check(design, tmp_path / "fast", styles=("tips",), fail_fast=True)
    assert not fast.checks.ok and not fast.solids
    names = {c.name for c in fast.checks.checks}
    assert "tooth_stress" in {c.name for c in fast.checks.failed()}
    assert not names & {"watertight", "body_clearance", "tool_radius", "material_penetration"}, names
    full = jaws.build_and_check(design, tmp_path / "full", styles=("tips",))
    assert set(full.solids) == {("right", "tips"), ("left", "tips")}
    assert {"watertight", "body_clearance", "tooth_stress"} <= {c.name for c in full.checks.checks}
    assert "tooth_stress" in {c.name for c in full.checks.failed()}


def test_drawing_figure_draws_the_web_and_its_carried_island():
    """Item 1: the drawing (report and shop PDF) follows the construction: the island of a tooth the sweep
    cuts off is drawn with the section, the web dash-dotted, and a note gives its size, thickness and face."""
    from jawgen import plots

    sweep = shapely.box(-30, 0, 12, 25).difference(shapely.Point(8, 15).buffer(1.0, quad_segs=64))
    tips = (profiles.Tip("A", [13, 10], 1.0, [12, 10]),
            profiles.Tip("B", [8, 15], 1.0, [9, 15], touches_from=0.5))
    inputs = profiles.JawInputs("right", tips, sweep, ((0.0, sweep), (0.5, sweep)), 0.5, 6.0, 20.0)
    prof = profiles.tips_profile(inputs)
    assert prof.carried and prof.web is not None
    fig = plots.jaw_drawing_figure(prof, scale=1.0, units="mm")
    ax = fig.axes[0]
    webs = [ln for ln in ax.get_lines() if ln.get_label() == "web"]
    assert len(webs) == 1 and webs[0].get_linestyle() == "-."
    assert np.allclose(np.asarray(webs[0].get_xydata()).min(axis=0), prof.web.bounds[:2], atol=1e-9)
    notes = "\n".join(t.get_text() for t in fig.texts)
    assert f"{prof.web_thickness:.2f} thick" in notes and "−Y face" in notes
    assert "1 cut-off tooth island" in notes
    grey = [p for p in ax.artists + ax.patches
            if p.get_facecolor()[:3] == pytest.approx((0.902,) * 3, abs=1e-3)]
    assert len(grey) == 1 + len(prof.carried)                          # the section and each island
    import matplotlib.pyplot as plt

    plt.close(fig)


@pytest.mark.slow
def test_tips_closer_than_the_tool_diameter_are_screened_when_the_cusp_fill_would_enter_the_part(
        tmp_path, monkeypatch):
    """Bench part rand-073 with 5 mm tips: the best design put tips A and B 0.27 mm apart, the part's corner
    between them; the tool-radius closing fills that cusp and the fill entered the part by 0.016 mm at θd
    (material_penetration failed on every ranked design). The jaw screen now drops such designs with that
    reason, and the next design's jaws pass every check."""
    part = jawgen.load_part(_part(tmp_path, 73, 5.0))
    with monkeypatch.context() as m:
        m.setattr(search, "_cusp_reason", lambda *args: None)          # the screen as it was
        old = search.design(part).best
    why = search.jaw_screen(part, old)
    assert why is not None, old
    assert re.search(r"tips A and B are 0\.2\d+ mm apart, less than the tool's diameter 1 mm", why), why
    assert re.search(r"would enter the part by 0\.01\d+ mm", why), why
    new = search.design(part)
    assert new.feasible and search.jaw_screen(part, new.best) is None
    res = pipeline.run(part, tmp_path / "out", report=False, robust=False)
    assert res.exit_code == 0 and res.checks.ok, res.messages
