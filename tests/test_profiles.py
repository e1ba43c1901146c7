"""Tests for jawgen.cad.profiles: jaw profiles (tips and swept styles), their inputs and synthetic motions."""

import dataclasses
import math

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from shapely import affinity
from shapely.geometry import Point, Polygon, box

from jawgen.cad.profiles import (
    QUAD_SEGS,
    GripperSpec,
    JawInputs,
    Tip,
    disc,
    effective_teeth,
    grasp_pose,
    gripper_spec,
    machinable_air,
    mirror_inputs,
    mirror_profile,
    mirror_x,
    opening,
    segment_bulges,
    signed_distance,
    swept_profile,
    synthetic_inputs,
    tip_distances,
    tips_profile,
    tooth_zone_radius,
)

TOL = 1e-3
SQUARE = [[0, 0], [20, 0], [20, 20], [0, 20]]
SQUARE_TD = math.radians(30)
LEVER = np.array([[0, 0], [4.1, 0], [5.61, 2.24], [3.6, 3.75], [1.02, 3.49], [-1.02, 0.77]]) * 10.0
LEVER_TD = math.radians(37)


def square_inputs(side, **kw):
    if side == "right":
        tips = [("A", 18.0, 1.0, 0.0), ("B", 14.0, 1.0, SQUARE_TD)]
    else:
        tips = [("A_prime", 3.0, 1.0, 0.0), ("B_prime", 15.0, 1.0, SQUARE_TD)]
    return synthetic_inputs(SQUARE, SQUARE_TD, tips, side=side, n_poses=91, **kw)


def lever_inputs(side, radius=1.0):
    if side == "right":
        tips = [("A", 20.0, radius, 0.0), ("B", 27.0, radius, LEVER_TD)]
    else:
        tips = [("A_prime", 9.0, radius, 0.0), ("B_prime", 30.0, radius, LEVER_TD)]
    return synthetic_inputs(LEVER, LEVER_TD, tips, side=side, n_poses=91)


@pytest.fixture(scope="module")
def square():
    return {side: square_inputs(side) for side in ("right", "left")}


@pytest.fixture(scope="module")
def square_profiles(square):
    return {(side, f.__name__): f(inp) for side, inp in square.items() for f in (tips_profile, swept_profile)}


def sample_points(geom, n, seed=0):
    """n uniform random points inside geom (rejection sampling), independent of the code under test."""
    rng = np.random.default_rng(seed)
    x0, z0, x1, z1 = geom.bounds
    out = []
    while sum(len(o) for o in out) < n:
        pts = rng.uniform([x0, z0], [x1, z1], size=(4 * n, 2))
        out.append(pts[shapely.contains_xy(geom, pts[:, 0], pts[:, 1])])
    return np.vstack(out)[:n]


def boundary_points(polygon, step=0.05):
    ring = polygon.exterior
    return np.array([ring.interpolate(d).coords[0] for d in np.arange(0, ring.length, step)])


# --------------------------------------------------------------------------------------------- inputs
def test_tip_validation_names_the_field():
    with pytest.raises(ValueError, match="centre"):
        Tip("A", [1.0], 1.0, [0, 0])
    with pytest.raises(ValueError, match="radius"):
        Tip("A", [1, 2], -1.0, [0, 0])
    with pytest.raises(ValueError, match="contact"):
        Tip("A", [1, 2], 1.0, [np.nan, 0])
    tip = Tip("A", [1, 2], 1, (0, 2))
    assert tip.centre.dtype == np.float64 and not tip.centre.flags.writeable


def test_gripper_spec_defaults_and_validation():
    spec = gripper_spec(None)
    assert spec.mount_bolt == 3.4 and spec.mount_cbore_dia == 6.5 and spec.mount_cbore_depth == 3.3
    assert spec.mount_spacing == 12.0 and spec.stroke is None
    # any object: missing attributes fall back to defaults
    obj = type("G", (), {"clearance": 0.2, "stroke": 30})()
    spec = gripper_spec(obj)
    assert spec.clearance == 0.2 and spec.stroke == 30.0 and spec.tool_radius == 0.5
    assert gripper_spec({"tool_radius": 0.8}).tool_radius == 0.8
    with pytest.raises(ValueError, match="tool_radius"):
        GripperSpec(tool_radius=0)
    with pytest.raises(ValueError, match="clearance"):
        GripperSpec(clearance=True)
    with pytest.raises(ValueError, match="mount_cbore_dia"):
        GripperSpec(mount_cbore_dia=3.0)


def test_jaw_inputs_validation(square):
    good = square["right"]
    with pytest.raises(ValueError, match="side"):
        dataclasses.replace(good, side="middle")
    with pytest.raises(ValueError, match="tips"):
        dataclasses.replace(good, tips=())
    with pytest.raises(ValueError, match="distinct"):
        dataclasses.replace(good, tips=(good.tips[0], good.tips[0]))
    with pytest.raises(ValueError, match="sweep"):
        dataclasses.replace(good, sweep=Polygon())
    with pytest.raises(ValueError, match="thickness"):
        dataclasses.replace(good, thickness=0.0)
    with pytest.raises(ValueError, match="inputs"):
        tips_profile("not inputs")


# ------------------------------------------------------------------------------------ synthetic motion
def test_synthetic_first_tip_rides_the_part(square):
    for side, inputs in square.items():
        first = inputs.tips[0]
        thetas = np.array([t for t, _ in inputs.poses])
        polys = [p for _, p in inputs.poses]
        topple = [(t, p) for t, p in zip(thetas, polys, strict=True)][3:-3]  # without approach and release
        dist = tip_distances(first.centre, first.radius, [p for _, p in topple])
        assert np.all(np.abs(dist) < 1e-9)
        # x = 0 is where the first tip touches the part at theta = 0
        p0 = topple[0][1]
        contact = shapely.ops.nearest_points(p0, Point(*first.centre))[0]
        assert abs(contact.x) < 1e-9
        assert abs(first.centre[0]) == pytest.approx(first.radius, abs=1e-9)
        # the right jaw's part lies to -x of its first tip, the left jaw's to +x
        s = 1 if side == "right" else -1
        assert s * (p0.centroid.x - first.centre[0]) < 0


def test_synthetic_sweep_is_conservative(square):
    # intermediate poses (between the samples) lie inside the sweep
    inputs = square["right"]
    dense = synthetic_inputs(SQUARE, SQUARE_TD, [("A", 18.0, 1.0, 0.0)], side="right", n_poses=451)
    pts = np.vstack([np.asarray(p.exterior.coords) for _, p in dense.poses])
    assert np.all(shapely.distance(shapely.points(pts), inputs.sweep) < 1e-12)


# ------------------------------------------------------------------------------------------- geometry
def test_signed_distance_and_tip_distance():
    sq = box(0, 0, 2, 2)
    d = signed_distance([[3, 1], [1, 1], [1.5, 1]], sq)
    np.testing.assert_allclose(d, [1.0, -1.0, -0.5])
    np.testing.assert_allclose(tip_distances([3, 1], 0.5, [sq, box(4, 0, 5, 1)]), [0.5, 0.5])


def test_machinable_air_covers_and_is_union_of_tool_discs():
    sweep = Polygon([(0, 0), (10, 0), (10, 1), (3, 6), (0, 6)])  # sharp corners, concave nowhere
    sweep = sweep.union(box(-5, 4, 0, 5))  # a concave corner too
    for c, r in ((0.3, 0.5), (0.5, 0.3), (0.1, 1.0)):
        air = machinable_air(sweep, c, r)
        # contains the exact dilation: every point within c of the sweep (sampled on its offset curve)
        offset = boundary_points(sweep.buffer(c, quad_segs=256), step=0.05)
        assert np.all(shapely.contains_xy(air.buffer(1e-9), offset[:, 0], offset[:, 1]))
        # a union of tool discs: opening by the tool radius changes (almost) nothing
        cut = opening(air, r)
        residue = air.difference(cut)
        sagitta = r * (1 - math.cos(math.pi / (4 * QUAD_SEGS)))  # buffer chords
        assert residue.area < (2 * sagitta + 1e-4) * air.exterior.length
        if not residue.is_empty:
            depth = shapely.distance(shapely.points(shapely.get_coordinates(residue)), cut.boundary)
            assert np.max(depth) < 5e-3
        # and it stays close: no point of air beyond max(c, r) of the sweep (plus chords)
        far = boundary_points(air, step=0.05)
        # (the circumscribed radius r / cos(π / 4 QUAD_SEGS) of the chords)
        assert np.max(shapely.distance(shapely.points(far), sweep)) <= max(c, r) / math.cos(
            math.pi / (4 * QUAD_SEGS)) * 1.0001 + 1e-6


def test_machinable_air_follows_a_finely_sampled_curve():
    # a 256-gon: every vertex is a convex corner of 1.4°; none is sharp enough to need a tool-radius bump, so
    # the air keeps the clearance all round (before AIR_EPS, each vertex kept a sliver and the air stood up to
    # r off)
    sweep = Point(0, 0).buffer(5.0, quad_segs=64)
    c, r = 0.3, 1.0
    air = machinable_air(sweep, c, r)
    far = shapely.distance(shapely.points(boundary_points(air, step=0.05)), sweep)
    assert far.min() >= c - 1e-6
    assert far.max() <= c + 0.01
    # a real corner still gets the tool radius: the square's corners stand r / cos(π / 4 QUAD_SEGS) off
    sq_air = machinable_air(box(0, 0, 4, 4), c, r)
    corner = shapely.distance(shapely.points(boundary_points(sq_air, step=0.05)), box(0, 0, 4, 4)).max()
    assert corner > 0.9 * r


def test_effective_teeth_nose_for_point_tips():
    inputs = lever_inputs("right", radius=0.0)
    teeth = effective_teeth(inputs)
    _, _, final = grasp_pose(inputs)
    for tip, tooth in zip(inputs.tips, teeth, strict=True):
        # the nose a tool can cut, with a core under the minimum-wall erosion (issue 15, item 3)
        assert (
            tooth.radius
            == max(inputs.spec.tool_radius, 0.75 * inputs.spec.wall_min)
            > inputs.spec.wall_min / 2
        )
        # tangent to the final pose at the design contact point
        assert abs(tip_distances(tooth.centre, tooth.radius, [final])[0]) < 1e-9
        assert np.linalg.norm(tooth.centre - tip.contact) == pytest.approx(tooth.radius)


# ------------------------------------------------------------------------------------------- profiles
@pytest.mark.parametrize("key", [("right", "tips_profile"), ("right", "swept_profile"),
                                 ("left", "tips_profile"), ("left", "swept_profile")])
def test_profile_is_one_valid_ccw_polygon_above_table(square, square_profiles, key):
    inputs, prof = square[key[0]], square_profiles[key]
    poly = prof.polygon
    assert isinstance(poly, Polygon) and poly.is_valid and poly.exterior.is_ccw
    assert prof.side == key[0] and prof.style == key[1].split("_")[0]
    assert poly.bounds[1] >= inputs.spec.table_gap - 1e-12
    assert prof.bbox == pytest.approx(poly.bounds)
    # the body lies on the jaw's side of its tips: right jaw to +x, left to -x
    s = 1 if key[0] == "right" else -1
    assert s * (poly.centroid.x - np.mean([t.centre[0] for t in inputs.tips])) > 0
    # mount holes: inside the material with a wall around the counterbore, away from the part and above the
    # tips, at the default spacing
    assert len(prof.holes) == 2
    assert np.linalg.norm(prof.holes[0].centre - prof.holes[1].centre) == pytest.approx(12.0)
    for hole in prof.holes:
        ring = disc(hole.centre, hole.cbore_diameter / 2 + inputs.spec.wall_min - TOL)
        assert poly.contains(ring)
        assert ring.distance(inputs.sweep) >= inputs.spec.clearance
        assert hole.centre[1] > max(t.centre[1] + t.radius for t in prof.teeth)


@pytest.mark.parametrize("side", ["right", "left"])
@pytest.mark.parametrize("make", [tips_profile, swept_profile])
def test_profile_clear_of_part_except_teeth(square, side, make):
    """Independent of checks.py: sample the jaw boundary outside the tooth zones; every sample keeps the
    clearance from every pose. Near the teeth, no sample is inside any pose."""
    inputs = square[side]
    prof = make(inputs)
    spec = inputs.spec
    parts = shapely.union_all([p for _, p in inputs.poses])
    pts = boundary_points(prof.polygon, step=0.02)
    zone = np.zeros(len(pts), bool)
    for tooth in prof.teeth:
        zone |= np.hypot(*(pts - tooth.centre).T) < tooth_zone_radius(tooth, spec)
    dist = shapely.distance(shapely.points(pts), parts)
    assert np.min(dist[~zone]) >= spec.clearance - TOL
    assert np.min(dist[zone]) >= -TOL


@pytest.mark.parametrize("side", ["right", "left"])
def test_swept_profile_contains_no_point_of_sweep_and_touches_at_contacts(square, square_profiles, side):
    inputs, prof = square[side], square_profiles[(side, "swept_profile")]
    # The tooth discs touch the true envelope of the poses, which a hull-of-consecutive-poses sweep exceeds by
    # up to ~ edge length x step / 4 where the part slides past a tip, so the discs are left to the pose
    # checks.
    inner = inputs.sweep.buffer(-TOL)
    pts = sample_points(inner, 20000, seed=1)
    body = prof.polygon.difference(shapely.union_all([disc(t.centre, t.radius + 1e-6) for t in prof.teeth]))
    assert not np.any(shapely.contains_xy(body, pts[:, 0], pts[:, 1]))
    parts = [p for _, p in inputs.poses]
    for tooth in prof.teeth:
        assert np.min(tip_distances(tooth.centre, tooth.radius, parts)) > -1e-9
    # it does reach into the band: material within clearance + tool radius of the sweep exists (guides)
    assert prof.polygon.distance(inputs.sweep) < 1e-6
    # the teeth touch the final pose at their contact points
    _, _, final = grasp_pose(inputs)
    for tip in inputs.tips:
        assert prof.polygon.distance(Point(*tip.contact)) < TOL
        assert abs(tip_distances(tip.centre, tip.radius, [final])[0]) < 1e-9
    # the swept jaw wraps the part more than the tips jaw does (it is the complement of the sweep)
    tips = square_profiles[(side, "tips_profile")]
    band = inputs.sweep.buffer(inputs.spec.clearance + 2 * inputs.spec.tool_radius).difference(inputs.sweep)
    assert prof.polygon.intersection(band).area > tips.polygon.intersection(band).area


@pytest.mark.parametrize("side", ["right", "left"])
def test_tips_profile_teeth_are_discs_with_necks(square_profiles, side):
    prof = square_profiles[(side, "tips_profile")]
    for tooth in prof.teeth:
        # the whole tooth disc is material (up to chords of 3e-4 r)
        assert disc(tooth.centre, tooth.radius).difference(prof.polygon).area < 1e-3 * tooth.radius**2
    # the block's front face passes through the deepest tooth centre
    s = 1 if side == "right" else -1
    deepest = max(s * t.centre[0] for t in prof.teeth)
    assert s * prof.dimensions["x_front"] == pytest.approx(deepest)


def test_left_jaw_is_mirror_of_right(square):
    left = square["left"]
    as_right = mirror_inputs(left)
    assert as_right.side == "right"
    for make in (tips_profile, swept_profile):
        a = make(left).polygon
        b = mirror_x(make(as_right).polygon)
        assert a.symmetric_difference(b).area < 1e-9


def test_mirror_profile_swaps_side_and_round_trips(square_profiles):
    prof = square_profiles[("right", "swept_profile")]
    left = mirror_profile(prof)
    assert left.side == "left" and left.style == prof.style
    assert left.polygon.symmetric_difference(mirror_x(prof.polygon)).area < 1e-12
    assert len(left.arcs) == len(prof.arcs)
    back = mirror_profile(left)
    assert back.side == "right" and back.polygon.symmetric_difference(prof.polygon).area < 1e-12
    np.testing.assert_allclose(back.holes[0].centre, prof.holes[0].centre)
    assert back.dimensions["x_front"] == pytest.approx(prof.dimensions["x_front"])
    assert back.dimensions["tips"] == prof.dimensions["tips"]


def test_tip_arcs_follow_tooth_circles(square_profiles):
    for prof in square_profiles.values():
        names = {a.tip for a in prof.arcs}
        assert names == {t.name for t in prof.teeth}
        for arc in prof.arcs:
            assert 0 < arc.end - arc.start <= 2 * np.pi + 1e-12
        bulges = segment_bulges(prof.polygon, prof.arcs)
        ring = np.asarray(prof.polygon.exterior.coords)[:-1]
        nxt = np.roll(ring, -1, axis=0)
        hit = bulges != 0
        assert hit.sum() > 20
        # the arc through each bulged chord has the tooth radius: r = c / (2 sin(2 atan b))
        chord = np.hypot(*(nxt[hit] - ring[hit]).T)
        radius = chord / (2 * np.sin(2 * np.arctan(bulges[hit])))
        radii = {t.radius for t in prof.teeth}
        assert all(min(abs(r - q) for q in radii) < 1e-6 for r in radius)


def test_lever_profiles_build_for_both_sides():
    for side in ("right", "left"):
        inputs = lever_inputs(side)
        for make in (tips_profile, swept_profile):
            prof = make(inputs)
            assert prof.polygon.is_valid and prof.polygon.area > 100
            assert len(prof.arcs) >= 2


def test_tip_below_table_gap_is_an_error(square):
    inputs = square["right"]
    low = dataclasses.replace(inputs.tips[1], contact=np.array([inputs.tips[1].contact[0], 0.2]))
    bad = dataclasses.replace(inputs, tips=(inputs.tips[0], low))
    with pytest.raises(ValueError, match="table_gap"):
        tips_profile(bad)


def test_stroke_does_not_change_geometry(square):
    a = swept_profile(square["right"]).polygon
    b = swept_profile(dataclasses.replace(square["right"], gripper=GripperSpec(stroke=100.0))).polygon
    assert a.symmetric_difference(b).area == 0


# ------------------------------------------------------------------------------------------- property
@st.composite
def convex_parts(draw):
    n = draw(st.integers(4, 6))
    angles = np.sort(np.array(draw(st.lists(st.floats(0, 2 * np.pi), min_size=n, max_size=n, unique=True))))
    radii = np.array(draw(st.lists(st.floats(8.0, 15.0), min_size=n, max_size=n)))
    pts = np.column_stack([radii * np.cos(angles), 0.8 * radii * np.sin(angles)])
    hull = shapely.convex_hull(shapely.multipoints(pts))
    assume(hull.area > 80)
    coords = np.asarray(shapely.geometry.polygon.orient(hull, 1.0).exterior.coords)[:-1]
    # rest on the lowest edge: rotate so that some edge is horizontal at the bottom, pivot at its left end
    best = None
    for i in range(len(coords)):
        e = coords[(i + 1) % len(coords)] - coords[i]
        phi = math.atan2(e[1], e[0])
        rot = affinity.rotate(Polygon(coords), -phi, origin=tuple(coords[i]), use_radians=True)
        if rot.bounds[1] >= coords[i][1] - 1e-9:
            best = affinity.translate(rot, -coords[i][0], -coords[i][1])
            break
    assume(best is not None)
    ring = np.asarray(best.exterior.coords)[:-1]
    # the interior angle at the pivot bounds how far the part may turn before its left edge lands
    others = ring[np.hypot(*ring.T) > 1e-9]
    lean = np.max(np.arctan2(others[:, 1], others[:, 0]))
    max_turn = math.pi - lean
    assume(max_turn > math.radians(8))
    theta = draw(st.floats(math.radians(5), min(math.radians(35), 0.8 * max_turn)))
    frac = draw(st.floats(0.25, 0.6))
    return ring, theta, frac


@pytest.mark.slow
@settings(
    max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much]
)
@given(convex_parts())
def test_property_random_convex_parts_keep_clearance(case):
    ring, theta, frac = case
    height = frac * min(Polygon(ring).bounds[3],
                        affinity.rotate(Polygon(ring), theta, origin=(0, 0), use_radians=True).bounds[3])
    assume(height > 2.0)
    try:
        inputs = synthetic_inputs(ring, theta, [("A", height, 1.0, 0.0)], side="right", n_poses=41)
    except ValueError:
        assume(False)
    spec = inputs.spec
    parts = shapely.union_all([p for _, p in inputs.poses])
    for make in (tips_profile, swept_profile):
        try:
            prof = make(inputs)
        except ValueError as err:  # a detached tooth is reported, never silently returned
            assert "detached" in str(err) or "cuts through" in str(err)
            continue
        pts = boundary_points(prof.polygon, step=0.05)
        tooth = prof.teeth[0]
        zone = np.hypot(*(pts - tooth.centre).T) < tooth_zone_radius(tooth, spec)
        dist = shapely.distance(shapely.points(pts), parts)
        assert np.min(dist[~zone]) >= spec.clearance - TOL
        assert np.min(dist) >= -TOL
        assert prof.polygon.bounds[1] >= spec.table_gap - 1e-12
        assert prof.polygon.distance(Point(*inputs.tips[0].contact)) < TOL


def test_tooth_the_sweep_cuts_off_is_carried_by_a_web():
    # B sits in a pocket of the sweep: its neck must cross the sweep, so no 2D neck reaches the body; the
    # tooth is an island of the slab and a web beside the slab (beyond the part's thickness) joins it to the
    # body
    sweep = box(-30, 0, 12, 25).difference(Point(8, 15).buffer(1.0, quad_segs=64))
    tips = (Tip("A", [13, 10], 1.0, [12, 10]), Tip("B", [8, 15], 1.0, [9, 15], touches_from=0.5))
    inputs = JawInputs("right", tips, sweep, ((0.0, sweep), (0.5, sweep)), 0.5, 6.0, 20.0)
    for inp in (inputs, mirror_inputs(inputs)):
        prof = tips_profile(inp)
        assert len(prof.carried) == 1 and prof.carried[0].contains(Point(*prof.teeth[1].centre))
        assert not prof.polygon.intersects(prof.carried[0])
        assert prof.web.intersects(prof.polygon) and prof.web.intersects(prof.carried[0])
        assert prof.web_thickness >= 2 * inp.spec.wall_min
        assert prof.material.area == pytest.approx(prof.polygon.area + prof.carried[0].area)


