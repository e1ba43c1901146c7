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
    inputs = synthetic_inputs(
        SQUARE, TD, [("A", 14.0, 1.0, 0.0), ("B", 18.0, 1.0, TD)], side="right", n_poses=61
    )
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
    # the stroke is the total opening: with the symmetric drive one jaw has half of it
    assert not result.ok and result.limit == pytest.approx((inputs.travel - 1.0) / 2)
    assert "gripper.stroke" in result.message and "short by" in result.message and result.where["by"] > 0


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


# ------------------------------------------------------------------------------ fast paths = plain
# computation
def plain_min(geom, polys):
    dist = shapely.distance(geom, np.asarray(polys, dtype=object))
    k = int(np.argmin(dist))
    return k, float(dist[k])


def body_of(prof, inputs):
    from jawgen.cad.profiles import tooth_zone_radius

    zones = shapely.union_all([disc(t.centre, tooth_zone_radius(t, inputs.spec)) for t in prof.teeth])
    return prof.polygon.difference(zones)


def pose_array(inputs):
    return np.array([p for _, p in inputs.poses], dtype=object)


@pytest.fixture
def distance_calls(monkeypatch):
    """How many geometries shapely.distance measured (it is the expensive call the fast paths save)."""
    count = [0]
    plain = shapely.distance

    def counting(a, b, **kw):
        count[0] += max(np.size(a), np.size(b))
        return plain(a, b, **kw)

    monkeypatch.setattr(shapely, "distance", counting)
    return count


def test_min_pose_distance_equals_full_on_jaws(square, right_swept):
    prof, inputs = right_swept
    cases = []
    for side in ("right", "left"):
        for make in (tips_profile, swept_profile):
            p = make(square[side])
            cases.append((body_of(p, square[side]), pose_array(square[side])))
    for radius in (1.0, 0.0):
        lever = synthetic_inputs(LEVER, LEVER_TD, [("A", 20.0, radius, 0.0), ("B", 27.0, radius, LEVER_TD)],
                                 side="right", n_poses=61)
        cases.append((body_of(swept_profile(lever), lever), pose_array(lever)))
    # failing bodies: a bump into the clearance, and the jaw pushed into the part (distance 0 at many poses:
    # the first of the tied poses must win)
    good = checks.check_body_clearance(prof, inputs)
    jaw_pt, part_pt = np.array(good.where["point"]), np.array(good.where["part_point"])
    toward = (part_pt - jaw_pt) / np.linalg.norm(part_pt - jaw_pt)
    bumped = prof.polygon.union(disc(jaw_pt + 0.15 * toward, 0.3))
    cases.append((body_of(dataclasses.replace(prof, polygon=bumped), inputs), pose_array(inputs)))
    for dx in (-0.25, -1.0, -3.0):
        moved = dataclasses.replace(prof, polygon=affinity.translate(prof.polygon, dx, 0.0))
        cases.append((body_of(moved, inputs), pose_array(inputs)))
    zeros = 0
    for geom, polys in cases:
        k, d = checks._min_pose_distance(geom, polys)
        assert (k, d) == plain_min(geom, polys)
        zeros += d == 0.0
    assert zeros >= 2  # the overlapping cases were among them


def test_min_pose_distance_sharp_minimum_ties_and_fallback(distance_calls):
    # squares sliding past a small obstacle: a sharp minimum between the sampled poses, then a tie with an
    # identical later pose (the first must win), then poses that overlap it (distance 0, the first of them
    # wins)
    obstacle = shapely.Polygon([(50.37, 2.5), (51.0, 4.0), (49.7, 4.0)])   # a tip pointing down
    xs = np.r_[np.linspace(0.0, 100.0, 137), [50.37]]
    squares = [shapely.Polygon([(x, 0.0), (x + 1.0, 1.0), (x, 2.0), (x - 1.0, 1.0)]) for x in xs]  # diamonds
    k, d = checks._min_pose_distance(obstacle, squares)
    assert distance_calls[0] < len(squares) / 4  # most poses were bounded away, not measured
    assert (k, d) == plain_min(obstacle, squares) and k == len(squares) - 1
    tied = squares + [squares[k]]
    assert checks._min_pose_distance(obstacle, tied) == plain_min(obstacle, tied) == (k, d)
    low = [affinity.translate(s, 0.0, 1.0) for s in squares]  # now overlapping the obstacle near x = 50
    k0, d0 = checks._min_pose_distance(obstacle, low)
    assert d0 == 0.0 and (k0, d0) == plain_min(obstacle, low)
    # polygons without corresponding vertices: the plain computation
    mixed = squares[:40] + [Point(50.0, 1.0).buffer(1.0)] + squares[40:]
    assert checks._min_pose_distance(obstacle, mixed) == plain_min(obstacle, mixed)


def test_min_pose_distance_non_rigid_non_convex():
    # the bound needs corresponding vertices only: a star deformed a little differently at every step
    rng = np.random.default_rng(7)
    angles = np.linspace(0.0, 2 * np.pi, 10, endpoint=False)
    star = np.c_[np.cos(angles), np.sin(angles)] * np.where(np.arange(10) % 2, 4.0, 9.0)[:, None]
    steps = np.cumsum(rng.normal(0.0, 0.15, size=(200, 10, 2)), axis=0)
    shift = np.c_[np.linspace(-20.0, 20.0, 200), np.zeros(200)][:, None, :]
    polys = [shapely.Polygon(star + s + t) for s, t in zip(steps, shift, strict=True)]
    obstacle = Point(0.0, 11.0).buffer(1.5)
    for geom in (obstacle, obstacle.buffer(2.0), box(-30, 12, 30, 14), box(-30, 6, 30, 14)):
        assert checks._min_pose_distance(geom, polys) == plain_min(geom, polys)


def plain_max(coords, lines):
    d = shapely.distance(shapely.points(coords), lines)
    i = int(np.argmax(d))
    return i, float(d[i])


@pytest.mark.slow
def test_max_line_distance_equals_full(distance_calls):
    ring = Point(0.0, 0.0).buffer(10.0, quad_segs=64)
    holed = ring.difference(box(-3, -3, 3, 3))
    lines = [ring.boundary, holed.boundary, shapely.LineString([(-12, 0), (0, 5), (12, 0)])]
    rng = np.random.default_rng(3)
    pts = rng.uniform(-11.0, 11.0, size=(500, 2))
    on = shapely.get_coordinates(ring.boundary)[:100]                 # on the line: distance 0
    for line in lines:
        for coords in (pts, np.vstack([on, pts]), np.vstack([pts, pts[::-1]]), on):
            assert checks._max_line_distance(coords, line) == plain_max(coords, line)
    distance_calls[0] = 0
    checks._max_line_distance(np.vstack([on, pts]), holed.boundary)
    assert distance_calls[0] < 20  # only a few of the 600 points were measured exactly


@pytest.mark.slow
def test_tool_radius_residue_depth_equals_full(right_swept):
    from jawgen.cad.profiles import QUAD_SEGS, opening

    prof, inputs = right_swept
    x0, z0, x1, z1 = prof.block
    for boss in (box(x1 - 1e-9, (z0 + z1) / 2, x1 + 2.0, (z0 + z1) / 2 + 2.0), None):
        poly = prof.polygon if boss is None else prof.polygon.union(boss)
        tool = inputs.spec.tool_radius
        bx0, bz0, bx1, bz1 = poly.bounds
        m = 4 * tool + 1.0
        air = box(bx0 - m, bz0 - m, bx1 + m, bz1 + m).difference(poly)
        cut = opening(air, tool)
        residue = air.difference(cut).intersection(poly.buffer(tool, quad_segs=QUAD_SEGS))
        pieces = [g for g in getattr(residue, "geoms", [residue]) if not g.is_empty and g.area > 0]
        coords = shapely.get_coordinates(np.array(pieces, dtype=object))
        i, d = plain_max(coords, cut.boundary)
        result = checks.check_tool_radius(dataclasses.replace(prof, polygon=poly), inputs)
        assert result.value == d and result.where["point"] == [float(v) for v in coords[i]]


def _merging_meshes():
    good = trimesh.creation.box()
    split_v = np.vstack([good.vertices, good.vertices[:1] + 1e-12])   # one vertex split, equal in float32
    faces = good.faces.copy()
    later = faces == 0
    later[:2] = False
    faces[later] = len(split_v) - 1
    far_v = np.vstack([good.vertices, good.vertices[:1] + 1e-3])        # split for real
    return {
        "box": good,
        "holey": trimesh.Trimesh(good.vertices, good.faces[1:], process=False),
        "split": trimesh.Trimesh(split_v, faces, process=False),
        "split_far": trimesh.Trimesh(far_v, faces, process=False),
        "unreferenced": trimesh.Trimesh(
            np.vstack([good.vertices, [[9.0, 9.0, 9.0]]]), good.faces, process=False
        ),
        "tiny": trimesh.Trimesh(good.vertices * 1e-9, good.faces, process=False),  # trimesh merges it all
    }


def test_mesh_stl_roundtrip_equals_trimesh_load(right_swept, monkeypatch):
    from jawgen.cad.export import stl_bytes
    from jawgen.cad.solids import to_trimesh

    prof, inputs = right_swept
    meshes = _merging_meshes()
    meshes["jaw"] = to_trimesh(jaw_solid(prof, inputs))
    expected = {name: checks.check_stl_roundtrip(stl_bytes(m), jaw="j") for name, m in meshes.items()}
    assert [expected[n].ok for n in ("box", "holey", "split", "split_far", "tiny", "jaw")] == [
        True, False, True, False, False, True]
    assert not meshes["split"].is_watertight  # watertight only once trimesh merges the split vertex
    # the fast path never parses the file: make trimesh.load unusable
    monkeypatch.setattr(trimesh, "load", lambda *a, **k: pytest.fail("trimesh.load was called"))
    for name, mesh in meshes.items():
        got = checks._mesh_stl_roundtrip(mesh, stl_bytes(mesh), jaw="j")
        assert got == expected[name], name


def test_mesh_stl_roundtrip_falls_back_on_other_bytes():
    from jawgen.cad.export import stl_bytes

    good = trimesh.creation.box()
    other = trimesh.Trimesh(good.vertices, good.faces[1:], process=False)
    data = stl_bytes(other)
    assert checks._mesh_stl_roundtrip(good, data) == checks.check_stl_roundtrip(data)
    assert not checks._mesh_stl_roundtrip(good, data).ok


# ------------------------------------------------------------------------------------ tooth strength (issue
# 15)
def _pocket_jaw():
    """A jaw whose tooth B the sweep cuts off (it sits in a pocket): B is carried by the web."""
    from shapely.geometry import Point as P
    from shapely.geometry import box as bx

    from jawgen.cad.profiles import JawInputs, Tip, tips_profile

    sweep = bx(-30, 0, 12, 25).difference(P(8, 15).buffer(1.0, quad_segs=64))
    tips = (Tip("A", [13, 10], 1.0, [12, 10]), Tip("B", [8, 15], 1.0, [9, 15], touches_from=0.5))
    inputs = JawInputs("right", tips, sweep, ((0.0, sweep), (0.5, sweep)), 0.5, 6.0, 20.0)
    return tips_profile(inputs), inputs


def test_web_tooth_is_a_cantilever_of_its_island_section():
    import dataclasses as dc

    from jawgen.cad.profiles import tooth_disc

    prof, inputs = _pocket_jaw()
    b = prof.teeth[1]
    # only the disc, a regular 64-gon of circumradius 1
    island = tooth_disc(b)
    prof = dc.replace(prof, carried=(island,))
    beam = {x["tip"]: x for x in checks.tooth_beams(prof, inputs)}["B"]
    e, _ = inputs.spec.elastic
    n = 64
    inertia = n * math.sin(2 * math.pi / n) * (2 + math.cos(2 * math.pi / n)) / 24  # its I (π / 4 as n → ∞)
    arm, force = prof.width / 2, inputs.spec.grip_force
    assert beam["kind"] == "web"
    assert beam["deflection"] == pytest.approx(force * arm ** 3 / (3 * e * inertia), rel=1e-9)
    # a vertex on the force line
    assert beam["stress"] == pytest.approx(force * arm * 1.0 / inertia, rel=1e-9)
    # aluminium is three times as soft: the deflection triples, the stress stays
    alu = dc.replace(inputs, gripper=dc.replace(inputs.spec, material="aluminium-6061-t6"))
    beam_al = {x["tip"]: x for x in checks.tooth_beams(prof, alu)}["B"]
    assert beam_al["deflection"] == pytest.approx(beam["deflection"] * 210 / 69, rel=1e-9)
    assert beam_al["stress"] == pytest.approx(beam["stress"], rel=1e-9)


def test_strength_checks_fail_for_a_weak_material_and_name_it():
    import dataclasses as dc

    prof, inputs = _pocket_jaw()
    ok = {c.name: c for c in checks.check_tooth_strength(prof, inputs)}
    assert ok["tooth_deflection"].limit == pytest.approx(0.1 * inputs.spec.clearance)
    soft = dc.replace(inputs, gripper=dc.replace(inputs.spec, material="custom", youngs_modulus=0.5,
                                                 yield_strength=0.1))
    bad = {c.name: c for c in checks.check_tooth_strength(prof, soft)}
    assert not bad["tooth_deflection"].ok and not bad["tooth_stress"].ok
    assert "custom" in bad["tooth_stress"].message and bad["tooth_stress"].limit == 0.1
    assert bad["tooth_deflection"].value > ok["tooth_deflection"].value
