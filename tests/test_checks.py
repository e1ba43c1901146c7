"""Tests for jawgen.checks: good jaws pass every check; planted faults are caught and located."""

import dataclasses
import json
import math

import numpy as np
import pytest
import shapely
import trimesh
from shapely import affinity
from shapely.geometry import Point, box

from jawgen import checks
from jawgen.cad.profiles import (
    GripperSpec,
    Tip,
    _touch_x,
    disc,
    swept_profile,
    synthetic_inputs,
    tips_profile,
)
from jawgen.cad.solids import jaw_solid

SQUARE = [[0, 0], [20, 0], [20, 20], [0, 20]]
TD = math.radians(30)
LEVER = np.array([[0, 0], [4.1, 0], [5.61, 2.24], [3.6, 3.75], [1.02, 3.49], [-1.02, 0.77]]) * 10.0
LEVER_TD = math.radians(37)


def square_inputs(side, **kw):
    tips = ([("A", 18.0, 1.0, 0.0), ("B", 14.0, 1.0, TD)] if side == "right"
            else [("A_prime", 3.0, 1.0, 0.0), ("B_prime", 15.0, 1.0, TD)])
    return synthetic_inputs(SQUARE, TD, tips, side=side, n_poses=61, **kw)


@pytest.fixture(scope="module")
def square():
    return {side: square_inputs(side) for side in ("right", "left")}


@pytest.fixture(scope="module")
def right_swept(square):
    return swept_profile(square["right"]), square["right"]


def by_name(report_or_checks):
    items = report_or_checks.checks if hasattr(report_or_checks, "checks") else report_or_checks
    return {c.name: c for c in items}


# ------------------------------------------------------------------------------------------- passing
@pytest.mark.parametrize("side", ["right", "left"])
@pytest.mark.parametrize("make", [tips_profile, swept_profile])
def test_square_jaws_pass_every_check(square, side, make):
    inputs = square[side]
    prof = make(inputs)
    report = checks.check_jaw(prof, inputs, jaw_solid(prof, inputs))
    assert report.ok, [c.message for c in report.failed()]
    names = set(by_name(report))
    assert {"body_clearance", "material_penetration", "tip_penetration", "tip_access", "tip_touch",
            "teeth_reach", "table_gap", "wall_min", "tool_radius", "stroke", "manifold_status", "watertight",
            "winding", "volume", "one_body", "stl_roundtrip"} <= names
    clearance = by_name(report)["body_clearance"]
    assert clearance.value >= inputs.spec.clearance - checks.TOL
    assert set(clearance.where) >= {"jaw", "style", "theta_deg", "point"}


@pytest.mark.parametrize("radius", [1.0, 0.0])
def test_lever_jaws_pass(radius):
    for side, tips in (("right", [("A", 20.0, radius, 0.0), ("B", 27.0, radius, LEVER_TD)]),
                       ("left", [("A_prime", 9.0, radius, 0.0), ("B_prime", 30.0, radius, LEVER_TD)])):
        inputs = synthetic_inputs(LEVER, LEVER_TD, tips, side=side, n_poses=61)
        for make in (tips_profile, swept_profile):
            prof = make(inputs)
            result = by_name(checks.check_profile(prof, inputs))
            assert all(c.ok for c in result.values()), [c.message for c in result.values() if not c.ok]
            if radius == 0:
                # point tips are machined as noses; the overlap with the point-tip poses is reported
                nose = result["nose_deviation"]
                assert 0 < nose.value < inputs.spec.clearance
            else:
                assert "nose_deviation" not in result


def test_pipeline_helpers(square):
    reports = []
    for side, inputs in square.items():
        prof = tips_profile(inputs)
        reports.append(checks.run_checks(prof, jaw_solid(prof, inputs), inputs, label=f"{side} jaw (tips)"))
    merged = checks.merge_reports(reports)
    assert merged.ok and len(merged.checks) == sum(len(r.checks) for r in reports)
    assert {c.where["label"] for c in merged.checks} == {"right jaw (tips)", "left jaw (tips)"}
    text = checks.report_json(merged)
    assert text == checks.report_json(merged) and json.loads(text)["ok"] is True


def test_report_to_dict_is_json(right_swept):
    prof, inputs = right_swept
    report = checks.check_jaw(prof, inputs)
    data = json.loads(json.dumps(report.to_dict()))
    assert data["ok"] is True and len(data["checks"]) == len(report.checks)
    assert {"name", "ok", "value", "limit", "where", "message"} == set(data["checks"][0])
    bad = checks.CheckReport.of(report.checks + (checks.Check("x", False, 1.0, 0.0, None, "planted"),))
    assert not bad.ok and [c.name for c in bad.failed()] == ["x"]


# ------------------------------------------------------------------------------------- planted faults
def test_bump_into_the_sweep_fails_clearance_and_is_located(right_swept):
    prof, inputs = right_swept
    good = checks.check_body_clearance(prof, inputs)
    jaw_pt, part_pt = np.array(good.where["point"]), np.array(good.where["part_point"])
    toward = (part_pt - jaw_pt) / np.linalg.norm(part_pt - jaw_pt)
    bump = disc(jaw_pt + 0.15 * toward, 0.3)  # grows the jaw by 0.15 mm into the clearance band
    bad = dataclasses.replace(prof, polygon=prof.polygon.union(bump))
    result = checks.check_body_clearance(bad, inputs)
    assert not result.ok
    assert result.value < inputs.spec.clearance - 0.1
    assert np.linalg.norm(np.array(result.where["point"]) - jaw_pt) < 0.5
    assert "right jaw" in result.message and "deg" in result.message
    # a bump that reaches the part is also a collision
    deep = dataclasses.replace(prof, polygon=prof.polygon.union(disc(jaw_pt + 0.6 * toward, 0.4)))
    collision = checks.check_material_penetration(deep, inputs)
    assert not collision.ok and collision.value < -0.05


def test_b_tip_that_touches_before_theta_d_fails_access():
    # B above A on the square's right side: the leaning edge was further out earlier, so B is hit early
    inputs = synthetic_inputs(SQUARE, TD, [("A", 14.0, 1.0, 0.0), ("B", 18.0, 1.0, TD)], side="right", n_poses=61)
    result = by_name(checks.check_tips(inputs))
    access = result["tip_access"]
    assert not access.ok and access.where["tip"] == "B"
    assert access.where["theta_deg"] < math.degrees(TD) - 0.5
    assert access.where["first_touch_deg"] <= access.where["theta_deg"]
    assert "not accessible" in access.message


def test_b_tip_moved_to_an_earlier_pose_fails(square):
    inputs = square["right"]
    a, b = inputs.tips
    theta, pose = next((t, p) for t, p in inputs.poses if t >= math.radians(15))
    x = _touch_x(pose, b.centre[1], b.radius, +1.0)
    moved = Tip("B", [x, b.centre[1]], b.radius, b.contact, b.touches_from)
    result = by_name(checks.check_tips(dataclasses.replace(inputs, tips=(a, moved))))
    assert not result["tip_access"].ok
    assert result["tip_access"].where["first_touch_deg"] <= math.degrees(theta) + 1e-9
    assert not result["tip_penetration"].ok or not result["tip_touch"].ok


def test_tip_off_contact_fails_touch(square):
    inputs = square["right"]
    a, b = inputs.tips
    normal = (b.centre - b.contact) / np.linalg.norm(b.centre - b.contact)
    off = Tip("B", b.centre + 0.01 * normal, b.radius, b.contact, b.touches_from)
    touch = by_name(checks.check_tips(dataclasses.replace(inputs, tips=(a, off))))["tip_touch"]
    assert not touch.ok and touch.where["tip"] == "B" and touch.value == pytest.approx(0.01, abs=1e-4)


def test_cut_tooth_fails_reach(right_swept):
    prof, inputs = right_swept
    tooth = prof.teeth[1]
    cut = dataclasses.replace(prof, polygon=prof.polygon.difference(disc(tooth.contact, 0.2)))
    result = checks.check_teeth_reach(cut, inputs)
    assert not result.ok and result.where["tip"] == tooth.name


def test_sharp_corner_fails_tool_radius(right_swept):
    prof, inputs = right_swept
    x0, z0, x1, z1 = prof.block
    # a square boss on the back face: two 90-degree inside corners
    boss = box(x1 - 1e-9 - 0.0, (z0 + z1) / 2, x1 + 2.0, (z0 + z1) / 2 + 2.0)
    bad = dataclasses.replace(prof, polygon=prof.polygon.union(boss))
    result = checks.check_tool_radius(bad, inputs)
    assert not result.ok
    corner = np.array(result.where["point"])
    corners = np.array([[x1, (z0 + z1) / 2], [x1, (z0 + z1) / 2 + 2.0]])
    assert np.min(np.hypot(*(corners - corner).T)) < 0.5
    assert result.value > 0.1  # R (sqrt(2) - 1) = 0.21 mm uncut for a 90-degree corner


def test_material_below_table_gap_fails(right_swept):
    prof, inputs = right_swept
    low = dataclasses.replace(prof, polygon=affinity.translate(prof.polygon, 0.0, -0.4))
    result = checks.check_table_gap(low, inputs)
    assert not result.ok and result.value == pytest.approx(inputs.spec.table_gap - 0.4)


def test_thin_wall_fails(right_swept):
    prof, inputs = right_swept
    x0, z0, x1, z1 = prof.block
    # a slot right across the jaw, below the mount strip, leaving a 0.5 mm web at the back (wall_min is 1 mm)
    zs = prof.mount[1] - 3.0
    thin = prof.polygon.difference(box(x0 - 50.0, zs, x1 - 0.5, zs + 1.0))
    assert thin.geom_type == "Polygon"
    result = checks.check_wall(dataclasses.replace(prof, polygon=thin), inputs)
    assert not result.ok
    assert "thinner" in result.message and result.where["point"] is not None


def test_stroke_limit(square):
    inputs = square["right"]
    assert checks.check_stroke(inputs).ok
    short = dataclasses.replace(inputs, gripper=GripperSpec(stroke=inputs.travel - 1.0))
    result = checks.check_stroke(short)
    assert not result.ok and result.limit == pytest.approx(inputs.travel - 1.0)


def test_mesh_faults():
    good = trimesh.creation.box()
    assert all(c.ok for c in checks.check_mesh(good))
    holey = trimesh.Trimesh(good.vertices, good.faces[1:], process=False)
    result = by_name(checks.check_mesh(holey))
    assert not result["watertight"].ok and not result["stl_roundtrip"].ok
    two = trimesh.util.concatenate([good, good.copy().apply_translation([5, 0, 0])])
    assert not by_name(checks.check_mesh(two))["one_body"].ok
    flipped = good.copy()
    flipped.invert()
    assert not by_name(checks.check_mesh(flipped))["volume"].ok


def test_stl_file_check(right_swept, tmp_path):
    from jawgen.cad.export import write_stl

    prof, inputs = right_swept
    path = write_stl(tmp_path / "j.stl", jaw_solid(prof, inputs))
    assert checks.check_stl_file(path, jaw="right").ok


def test_side_mismatch_is_an_error(square):
    prof = tips_profile(square["right"])
    with pytest.raises(ValueError, match="side"):
        checks.check_profile(prof, square["left"])


def test_material_depth():
    a, b = box(0, 0, 2, 2), box(1.5, 0, 4, 2)
    assert checks.material_depth(a, b) == pytest.approx(0.5, abs=2e-4)
    lens = checks.material_depth(Point(0, 1).buffer(1, quad_segs=64), box(-5, -5, 5, 0.1))
    assert lens == pytest.approx(0.1, rel=1e-2)
    assert checks.material_depth(box(0, 0, 1, 1), box(1, 0, 2, 1)) == 0.0
    assert checks.material_depth(Point(0, 0).buffer(1), box(5, 5, 6, 6)) == 0.0
    assert shapely.is_valid(a)
