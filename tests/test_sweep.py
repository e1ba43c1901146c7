"""Tests for jawgen.grasp.sweep: the certified 2D swept region."""

import math

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from jawgen.grasp.sweep import (
    MotionSegment,
    SweptRegion,
    Translation,
    distance_to_sweep,
    pose_points,
    step_bound,
    sweep_angles,
    swept_region,
)

LEVER = np.array([[0, 0], [4.1, 0], [5.61, 2.24], [3.6, 3.75], [1.02, 3.49], [-1.02, 0.77]]) * 10.0  # mm
THETA_D = math.radians(37.0)


# --- motions with a known |X''| bound -----------------------------------------------------------------------
def contact_motion(outline=LEVER, v=1, w=2, height=20.0, theta1=THETA_D):
    """Tip A fixed on the jaw at `height`, sliding on the line of edge v→w: X(θ) = x_A(0) − x_A(θ), with
    x_A(θ) = Xv + (h − Zv) cot(ψ + θ) (the bench's kinematics). The accel bound is the dense-sampled maximum
    of the closed-form X'' times 1.1 (sampling error is < 1e-3 of it at this density) on the whole segment,
    which bounds every sub-interval."""
    pivot = outline[0]
    rel = outline[v] - pivot
    d = outline[w] - outline[v]
    psi = math.atan2(d[1], d[0])

    def xa(t):
        t = np.asarray(t, dtype=float)
        xv = rel[0] * np.cos(t) - rel[1] * np.sin(t)
        zv = rel[0] * np.sin(t) + rel[1] * np.cos(t)
        return xv + (height - zv) / np.tan(psi + t)

    def xpp(t):
        xv = rel[0] * np.cos(t) - rel[1] * np.sin(t)
        zv = rel[0] * np.sin(t) + rel[1] * np.cos(t)
        c = 1.0 / np.tan(psi + t)
        return -(xv * (1 + 2 * c * c) + c * (2 * height - zv) + 2 * (height - zv) * c**3)

    x0 = float(xa(0.0))
    bound = 1.1 * float(np.abs(xpp(np.linspace(0.0, theta1, 20001))).max())
    segment = MotionSegment(0.0, theta1, pivot, lambda t: x0 - xa(t), lambda a, b: bound)
    tip = np.array([x0 + 0.0, height])  # the tip point in the jaw frame (X(0) = 0)
    return segment, tip, xpp


def wavy_motion(pivot, theta0, theta1, a, b, c, k, phase=0.0):
    """X = a + bθ + c·sin(kθ + phase), with the exact global bound |X''| ≤ |c|k² on every interval."""

    def accel(lo, hi):
        return abs(c) * k * k

    return MotionSegment(
        theta0, theta1, pivot, lambda t: a + b * np.asarray(t) + c * np.sin(k * np.asarray(t) + phase), accel
    )


def dense_reference_points(outline, segment, factor=20, spacing=0.5, tol=None):
    """Vertices and edge points (every `spacing` mm) of the part at `factor`× the adaptive pose count."""
    angles, _ = sweep_angles(outline, segment, tol)
    theta = np.linspace(segment.theta0, segment.theta1, factor * (len(angles) - 1) + 1)
    poses = pose_points(outline, segment.pivot, theta, segment.offset(theta))
    rings = shapely.segmentize(shapely.polygons(poses), spacing)
    return shapely.get_coordinates(rings)


def overshoot(region, outline, segment, spacing=0.25, samples=1500):
    """Largest distance (mm) from the region's boundary to the exact swept set (the Hausdorff distance, since
    the region contains the sweep)."""
    pts = shapely.get_coordinates(shapely.segmentize(region.polygon.exterior, spacing))
    return float(distance_to_sweep(pts, outline, segment, samples=samples).max())


def random_convex(rng, n):
    angles = np.sort(rng.uniform(0, 2 * np.pi, n))
    radii = rng.uniform(8, 30, 2)
    pts = np.stack([radii[0] * np.cos(angles), radii[1] * np.sin(angles)], axis=-1)
    hull = shapely.convex_hull(shapely.multipoints(pts))
    hull = shapely.orient_polygons(hull)
    return np.asarray(hull.exterior.coords)[:-1]


# --- step_bound ---------------------------------------------------------------------------------------------
def test_step_bound_formula_and_vectorisation():
    assert step_bound(60.0, 100.0, 0.01) == pytest.approx(
        60 * (1 - math.cos(0.005)) + 100 * 1e-4 / 8, rel=1e-12
    )
    assert isinstance(step_bound(1.0, 0.0, 0.1), float)
    out = step_bound(np.array([1.0, 2.0]), 0.0, np.array([0.2, 0.2]))
    assert out.shape == (2,) and out[1] == pytest.approx(2 * out[0])
    assert step_bound(0.0, 0.0, 0.3) == 0.0


@pytest.mark.parametrize("kwargs", [dict(r_max=-1, accel_bound=0, dtheta=0.1),
                                    dict(r_max=1, accel_bound=-1, dtheta=0.1),
                                    dict(r_max=1, accel_bound=0, dtheta=4.0),
                                    dict(r_max=np.nan, accel_bound=0, dtheta=0.1)])
def test_step_bound_rejects_bad_input(kwargs):
    with pytest.raises(ValueError):
        step_bound(**kwargs)


def test_rotation_chord_inequality_up_to_pi():
    """|R(ψ)e − chord(λ linear in angle)| ≤ 1 − cos δ on |ψ| ≤ δ (docs/sweep.md), checked on a grid to δ =
    π/2."""
    worst = -np.inf
    for delta in np.linspace(1e-3, math.pi / 2, 200):
        psi = np.linspace(-delta, delta, 401)
        err = np.hypot(np.cos(psi) - np.cos(delta), np.sin(psi) - psi / delta * np.sin(delta))
        worst = max(worst, float((err - (1 - np.cos(delta))).max()))
    assert worst <= 1e-15


@settings(max_examples=60, deadline=None)
@given(rho=st.floats(0.0, 80.0), angle=st.floats(-np.pi, np.pi), theta_a=st.floats(-1.0, 1.0),
       dtheta=st.floats(1e-4, math.pi), frac=st.floats(0.0, 1.0), b=st.floats(-50, 50), c=st.floats(-30, 30),
       k=st.floats(0.1, 6.0))
def test_step_bound_holds_for_each_material_point(rho, angle, theta_a, dtheta, frac, b, c, k):
    """A material point at distance ρ from the pivot, at any intermediate angle, is within step_bound of the
    straight segment between its two end positions (so within the hull of the two end poses)."""
    q = rho * np.array([math.cos(angle), math.sin(angle)])
    X = lambda t: b * t + c * np.sin(k * t)  # noqa: E731
    ends = [pose_points(q[None], [0.0, 0.0], t, X(t))[0, 0] for t in (theta_a, theta_a + dtheta)]
    mid = pose_points(q[None], [0.0, 0.0], theta_a + frac * dtheta, X(theta_a + frac * dtheta))[0, 0]
    segment = shapely.LineString(ends) if np.linalg.norm(ends[1] - ends[0]) > 0 else shapely.Point(ends[0])
    distance = shapely.distance(segment, shapely.Point(mid))
    assert distance <= step_bound(rho, abs(c) * k * k, dtheta) * (1 + 1e-9) + 1e-9


# --- pose_points --------------------------------------------------------------------------------------------
def test_pose_points_shapes_and_values():
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    poses = pose_points(square, [0, 0], [0.0, math.pi / 2], [0.0, 2.0])
    assert poses.shape == (2, 4, 2)
    np.testing.assert_allclose(poses[0], square)
    np.testing.assert_allclose(poses[1], [[2, 0], [2, 1], [1, 1], [1, 0]], atol=1e-12)
    assert pose_points(square, [1, 0], 0.3, 5.0).shape == (1, 4, 2)
    # pivot lands at (X, 0)
    np.testing.assert_allclose(pose_points(square, [1, 0], 0.3, 5.0)[0, 1], [5.0, 0.0])
    with pytest.raises(ValueError):
        pose_points(square[:, :1], [0, 0], 0.0, 0.0)
    with pytest.raises(ValueError):
        pose_points(square, [0, 0, 0], 0.0, 0.0)


# --- the region ---------------------------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("tol", [1e-3, 1e-2])
def test_lever_contact_region_contains_dense_reference_and_is_tight(tol):
    segment, tip, _ = contact_motion()
    region = swept_region(LEVER, [segment], tol=tol)
    assert isinstance(region, SweptRegion)
    assert region.polygon.is_valid and len(region.polygon.interiors) == 0
    assert 0 < region.certified_error <= tol
    ref = dense_reference_points(LEVER, segment, factor=20, tol=tol)
    inside = shapely.contains_xy(region.polygon, ref[:, 0], ref[:, 1])
    assert inside.all(), f"{(~inside).sum()} reference points outside"
    # raw misses swept points by at most the certified error
    assert shapely.distance(region.raw, shapely.points(ref)).max() <= region.certified_error
    # not grossly bigger: Hausdorff distance to the exact sweep within a few tol
    assert overshoot(region, LEVER, segment) <= 3 * tol


def test_region_does_not_cut_into_the_tip():
    """Tip A is a reflex corner of the sweep (every pose's edge passes through it). Whole-pose hulls bridge it
    to first order in the step; the region must stay within a few tol of the tip."""
    tol = 1e-3
    segment, tip, _ = contact_motion()
    region = swept_region(LEVER, [segment], tol=tol)
    # the jaw side of the tip: the wedge between the edge directions at θ = 0 and θ = θd, opening to +x
    d = LEVER[2] - LEVER[1]
    psi = math.atan2(d[1], d[0])
    bisector = psi + THETA_D / 2 - math.pi / 2  # points away from the part, into the jaw
    probe = tip + 3 * tol * np.array([math.cos(bisector), math.sin(bisector)])
    assert region.polygon.covers(shapely.Point(tip))
    assert not region.polygon.covers(shapely.Point(probe))


def test_hausdorff_to_dense_reference_union():
    """The brief's check: Hausdorff distance to the union of hulls of consecutive reference poses (20×
    denser)."""
    tol = 1e-2
    segment, _, _ = contact_motion()
    region = swept_region(LEVER, [segment], tol=tol)
    angles, _ = sweep_angles(LEVER, segment, tol)
    theta = np.linspace(0, THETA_D, 20 * (len(angles) - 1) + 1)
    poses = pose_points(LEVER, LEVER[0], theta, segment.offset(theta))
    reference = shapely.union_all(
        shapely.convex_hull(shapely.multipoints(np.concatenate([poses[:-1], poses[1:]], axis=1)))
    )
    assert shapely.hausdorff_distance(region.polygon, reference, densify=0.05) <= 3 * tol


def test_square_about_corner_matches_sector_area():
    """Pure rotation of a square (side s) about a corner by Θ ≤ π/2 sweeps s²(1 + Θ): two half squares plus a
    sector of radius s√2 and angle Θ."""
    s, big_theta, tol = 10.0, 1.0, 1e-3
    square = np.array([[0, 0], [s, 0], [s, s], [0, s]], float)
    segment = MotionSegment(0.0, big_theta, [0, 0], lambda t: np.zeros_like(t), lambda a, b: 0.0)
    region = swept_region(square, [segment], tol=tol)
    exact = s * s * (1 + big_theta)
    perimeter = 2 * s + 2 * s * math.sqrt(2) + s * math.sqrt(2) * big_theta
    assert exact <= region.polygon.area <= exact + 3 * tol * perimeter
    assert exact - perimeter * region.certified_error <= region.raw.area <= exact + 1e-6


def test_translation_corridor_is_the_hull_of_its_end_poses():
    corridor = Translation(theta=0.3, pivot=LEVER[0], x_from=-20.0, x_to=15.0)
    region = swept_region(LEVER, [], [corridor], tol=1e-3)
    ends = pose_points(LEVER, LEVER[0], [0.3, 0.3], [-20.0, 15.0]).reshape(-1, 2)
    hull = shapely.convex_hull(shapely.multipoints(ends))
    assert region.raw.symmetric_difference(hull).area <= 1e-6
    assert region.polygon.covers(hull)
    assert region.polygon.within(hull.buffer(2e-3))
    assert region.certified_error == 0.0 and region.n_poses == 2


def test_segments_and_corridors_combine():
    """Approach corridor, 0→37° about v1, then 37→50° about v6 (pose continuous), then release: all
    contained."""
    segment, _, _ = contact_motion()
    x_end = float(segment.offset(np.array([THETA_D]))[0])
    # continue about v6: v6 lands at 37°, its table position is v1's + Rot(θd)(v6 − v1)
    v6_x = x_end + (np.cos(THETA_D) * LEVER[5, 0] - np.sin(THETA_D) * LEVER[5, 1])
    second = wavy_motion(LEVER[5], THETA_D, math.radians(50), v6_x - 0.4 * THETA_D, 0.4, 0.0, 1.0)
    approach = Translation(0.0, LEVER[0], -15.0, 0.0)
    release = Translation(
        math.radians(50), LEVER[5], float(second.offset(np.array([math.radians(50)]))[0]), 30.0
    )
    region = swept_region(LEVER, [segment, second], [approach, release], tol=2e-3)
    refs = [dense_reference_points(LEVER, seg, factor=10, tol=2e-3) for seg in (segment, second)]
    for corridor in (approach, release):
        poses = pose_points(
            LEVER, corridor.pivot, corridor.theta, np.linspace(corridor.x_from, corridor.x_to, 50)
        )
        refs.append(poses.reshape(-1, 2))
    ref = np.concatenate(refs)
    assert shapely.contains_xy(region.polygon, ref[:, 0], ref[:, 1]).all()
    assert region.polygon.is_valid and not region.polygon.interiors


def test_simplify_keeps_containment():
    segment, _, _ = contact_motion()
    plain = swept_region(LEVER, [segment], tol=1e-3)
    simple = swept_region(LEVER, [segment], tol=1e-3, simplify=4e-4)
    assert simple.certified_error <= 1e-3
    ref = dense_reference_points(LEVER, segment, factor=20, tol=6e-4)
    assert shapely.contains_xy(simple.polygon, ref[:, 0], ref[:, 1]).all()
    # the simplified region is still within a few tol of the plain one (it is not a different shape)
    assert shapely.hausdorff_distance(simple.polygon, plain.polygon, densify=0.1) <= 3e-3


@pytest.mark.parametrize("steps_per_piece", [1, 3])
def test_steps_per_piece_keeps_containment(steps_per_piece):
    segment, _, _ = contact_motion()
    region = swept_region(LEVER, [segment], tol=2e-3, steps_per_piece=steps_per_piece)
    ref = dense_reference_points(LEVER, segment, factor=20, tol=2e-3)
    assert shapely.contains_xy(region.polygon, ref[:, 0], ref[:, 1]).all()
    assert overshoot(region, LEVER, segment) <= (2.5 if steps_per_piece == 1 else 4) * 2e-3


def test_sweep_angles_adapt_and_certify():
    """Steps are finer where |X''| is large: X'' = 400 on [0, 0.5) and 1 after (X is C¹), and the bound says
    so."""
    pivot = np.zeros(2)
    square = np.array([[0, 0], [5, 0], [5, 5], [0, 5]], float)

    def accel(a, b):
        return 400.0 if a < 0.5 else 1.0  # valid: X below has |X''| ≤ 400 on [0, 0.5] and ≤ 1 after

    X = lambda t: np.where(t < 0.5, 400 * (t - 0.5) ** 2 / 2, 0.5 * (t - 0.5) ** 2)  # noqa: E731
    segment = MotionSegment(0.0, 1.0, pivot, X, accel)
    angles, bounds = sweep_angles(square, segment, 1e-3)
    assert angles[0] == 0.0 and angles[-1] == 1.0 and np.all(np.diff(angles) > 0)
    assert bounds.max() <= 1e-3
    steps = np.diff(angles)
    assert steps[angles[:-1] < 0.4].mean() < 0.5 * steps[angles[:-1] > 0.6].mean()


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 10_000),
    n=st.integers(3, 14),
    span=st.floats(0.05, 1.2),
    theta0=st.floats(-0.5, 0.5),
    b=st.floats(-40, 40),
    c=st.floats(-15, 15),
    k=st.floats(0.5, 5),
    tol=st.sampled_from([2e-3, 1e-2]),
)
def test_random_convex_parts_are_contained(seed, n, span, theta0, b, c, k, tol):
    rng = np.random.default_rng(seed)
    outline = random_convex(rng, n)
    pivot = outline[rng.integers(len(outline))]
    segment = wavy_motion(pivot, theta0, theta0 + span, 0.0, b, c, k, phase=float(rng.uniform(0, 6)))
    region = swept_region(outline, [segment], tol=tol)
    assert region.certified_error <= tol
    assert region.polygon.is_valid and not region.polygon.interiors
    ref = dense_reference_points(outline, segment, factor=10, spacing=1.0, tol=tol)
    inside = shapely.contains_xy(region.polygon, ref[:, 0], ref[:, 1])
    assert inside.all(), f"{(~inside).sum()} reference points outside"


def test_random_part_overshoot_is_small():
    rng = np.random.default_rng(3)
    outline = random_convex(rng, 24)
    segment = wavy_motion(outline[0], 0.0, 0.8, 0.0, 25.0, 6.0, 3.0)
    region = swept_region(outline, [segment], tol=5e-3)
    assert overshoot(region, outline, segment, spacing=0.5, samples=600) <= 3 * 5e-3


def test_distance_to_sweep_reference():
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    still = MotionSegment(0.0, 1e-9, [0, 0], lambda t: np.zeros_like(t), lambda a, b: 0.0)
    d = distance_to_sweep([[0.5, 0.5], [3.0, 0.5], [-2.0, -2.0]], square, still, samples=3)
    np.testing.assert_allclose(d, [0.0, 2.0, 2 * math.sqrt(2)], atol=1e-9)
    turning = MotionSegment(0.0, math.pi / 2, [0, 0], lambda t: np.zeros_like(t), lambda a, b: 0.0)
    # the corner (1, 1) sweeps the circle of radius √2; a point on the diagonal at radius 2 is 2 − √2 away
    p = 2 * np.array([[math.cos(1.0), math.sin(1.0)]])
    assert distance_to_sweep(p, square, turning)[0] == pytest.approx(2 - math.sqrt(2), abs=1e-9)


# --- dropped pieces and filled notches (internals the certificate relies on) --------------------------------
@pytest.mark.parametrize("seed", range(6))
def test_inside_pose_matches_shapely(seed):
    """The wedge point-in-pose test agrees with shapely off the boundary and counts boundary points as
    inside."""
    from jawgen.grasp.sweep import _inside_pose, _wedges

    rng = np.random.default_rng(seed)
    outline = random_convex(rng, int(rng.integers(3, 40)))
    pivot = outline[int(rng.integers(len(outline)))]
    theta, X = float(rng.uniform(-2, 2)), float(rng.uniform(-30, 30))
    pose = pose_points(outline, pivot, theta, X)[0]
    lo, hi = pose.min(axis=0) - 5, pose.max(axis=0) + 5
    points = rng.uniform(lo, hi, (4000, 2))
    polygon = shapely.Polygon(pose)
    inside = _inside_pose(points, theta, X, _wedges(outline - pivot))
    clear = shapely.distance(polygon.exterior, shapely.points(points)) > 1e-7
    expected = shapely.contains_xy(polygon, points[:, 0], points[:, 1])
    assert (inside == expected)[clear].all()
    t = rng.uniform(0, 1, (len(pose), 1))
    boundary = np.concatenate([pose, pose + t * (np.roll(pose, -1, axis=0) - pose)])
    assert _inside_pose(boundary, theta, X, _wedges(outline - pivot)).all()
    # a point 1e-6 mm outside the middle of every edge is outside
    edge = np.roll(pose, -1, axis=0) - pose
    normal = np.stack([edge[:, 1], -edge[:, 0]], axis=-1) / np.linalg.norm(edge, axis=1)[:, None]
    assert not _inside_pose(pose + 0.5 * edge + 1e-6 * normal, theta, X, _wedges(outline - pivot)).any()


@pytest.mark.parametrize("case", ["lever", "random"])
def test_dropping_pieces_inside_the_end_poses_keeps_the_union(case, monkeypatch):
    """Pieces inside the start or end pose are dropped before the union; the union must not change."""
    import jawgen.grasp.sweep as sweep

    if case == "lever":
        outline, (segment, _, _) = LEVER, contact_motion()
    else:
        outline = random_convex(np.random.default_rng(11), 30)
        segment = wavy_motion(outline[0], 0.0, 0.7, 0.0, 20.0, 5.0, 3.0)
    dropped = swept_region(outline, [segment], tol=1e-3)
    monkeypatch.setattr(
        sweep, "_pieces_inside", lambda points, starts, counts, test, *args: np.zeros_like(test)
    )
    full = swept_region(outline, [segment], tol=1e-3)
    assert full.raw.symmetric_difference(dropped.raw).area <= 1e-8
    assert shapely.hausdorff_distance(full.raw, dropped.raw) <= 1e-7
    assert full.certified_error == dropped.certified_error


def _growth(before, after, rng, samples=4000):
    """Largest distance (mm) from points of `after` (its densified boundary and random points of after −
    before) to the polygon `before`: a sampled one-sided Hausdorff distance."""
    extra = after.difference(before)
    points = [shapely.get_coordinates(shapely.segmentize(after.exterior, after.length / 20000))]
    if not extra.is_empty:
        x0, z0, x1, z1 = extra.bounds
        cloud = rng.uniform([x0, z0], [x1, z1], (samples * 20, 2))
        points.append(cloud[shapely.contains_xy(extra, cloud[:, 0], cloud[:, 1])][:samples])
    points = np.concatenate(points)
    return float(shapely.distance(before, shapely.points(points)).max())


def test_simplify_outward_fills_shallow_notches_within_budget():
    """Shallow reflex vertices (notches) are removed, deep ones and convex vertices kept; outward only."""
    from jawgen.grasp.sweep import _simplify_outward

    rng = np.random.default_rng(0)
    angles = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    ring = np.stack([10 * np.cos(angles), 10 * np.sin(angles)], axis=-1)
    depth = np.zeros(len(ring))
    sagitta = 10 * (1 - math.cos(2 * np.pi / 200))  # of the neighbours' chord: deeper than it is a notch
    depth[10:60:7] = sagitta + 2e-4  # shallow notches, 2e-4 mm inside their chord
    depth[100] = 0.5  # a deep one
    ring = ring * (1 - depth / 10)[:, None]
    budget = 5e-4
    for oriented in (ring, ring[::-1]):
        out = _simplify_outward(oriented, budget)
        before, after = shapely.Polygon(oriented), shapely.Polygon(out)
        assert after.is_valid and after.covers(before)
        assert _growth(before, after, rng) <= budget + 1e-12
        kept = {tuple(p) for p in np.round(out, 12)}
        assert tuple(np.round(ring[100], 12)) in kept  # the deep notch stays
        assert all(tuple(np.round(ring[i], 12)) not in kept for i in range(10, 60, 7))
        assert len(out) == len(ring) - 8
    assert _simplify_outward(ring, 0.0) is ring


def test_simplify_outward_restores_a_chamfered_corner():
    """A short chamfer edge is replaced by the extensions of its neighbours (restoring the corner); outward
    only, within the budget; long edges are kept."""
    from jawgen.grasp.sweep import _simplify_outward

    rng = np.random.default_rng(1)
    angles = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    ring = np.stack([10 * np.cos(angles), 10 * np.sin(angles)], axis=-1)
    corner = ring[3]
    cut = [corner + 1e-3 * (ring[2] - corner) / np.linalg.norm(ring[2] - corner),
           corner + 1e-3 * (ring[4] - corner) / np.linalg.norm(ring[4] - corner)]
    chamfered = np.concatenate([ring[:3], cut, ring[4:]])
    budget = 1e-3
    for oriented in (chamfered, chamfered[::-1]):
        out = _simplify_outward(oriented, budget)
        before, after = shapely.Polygon(oriented), shapely.Polygon(out)
        assert len(out) == len(chamfered) - 1
        assert after.is_valid and after.buffer(1e-12).covers(before)  # the old vertices lie on the new edges
        assert _growth(before, after, rng) <= budget + 1e-12
        assert np.min(np.linalg.norm(out - corner, axis=1)) <= 1e-9  # the corner is back
    assert _simplify_outward(ring, budget) is ring  # a regular 12-gon has no short edge or notch


def test_simplify_outward_removes_clipper_double_vertices():
    """A grid-size double vertex (a convex and a reflex vertex 1e-8 mm apart, ±90° turns, as Clipper's mitre
    offset leaves next to reflex corners) loses its reflex vertex: the triangle it adds is within 1e-8 mm of
    the old boundary although the vertex's foot is off its neighbours' chord."""
    from jawgen.grasp.sweep import _simplify_outward

    angles = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    ring = np.stack([10 * np.cos(angles), 10 * np.sin(angles)], axis=-1)
    v = ring[5]
    inward = -v / np.linalg.norm(v)
    doubled = np.concatenate([ring[:6], [v + 1e-8 * inward], ring[6:]])  # v convex, then its reflex twin
    out = _simplify_outward(doubled, 1e-7)
    assert len(out) == len(ring)
    before, after = shapely.Polygon(doubled), shapely.Polygon(out)
    assert after.buffer(1e-12).covers(before)
    assert shapely.hausdorff_distance(before, after) <= 1e-7


def test_simplify_outward_spends_the_budget_against_the_input():
    """On a concave stretch every vertex is a shallow notch; successive notch steps may not add up their
    depths beyond the budget: the result stays within the budget of the INPUT ring (err is tracked per
    edge)."""
    from jawgen.grasp.sweep import _simplify_outward

    rng = np.random.default_rng(2)
    # a square with a shallow concave arc (sagitta 2e-3 mm over 100 vertices) along its top side
    t = np.linspace(0, 1, 101)[1:-1]
    # from (10, 10) to (0, 10), bending inward
    arc = np.stack([10 - 10 * t, 10 - 8e-3 * t * (1 - t)], axis=-1)
    ring = np.concatenate([[[0, 0], [10, 0], [10, 10]], arc, [[0, 10]]])
    before = shapely.Polygon(ring)
    assert before.is_valid and before.exterior.is_ccw
    depth = 8e-3 * (1 / 100) ** 2  # each vertex's depth below its neighbours' chord (second difference)
    for budget in (0.5 * depth, 1.5 * depth, 5 * depth, 1e-3):
        for moves in ("n", "nen", "nnnnnnnn"):
            out = _simplify_outward(ring, budget, moves)
            after = shapely.Polygon(out)
            assert after.is_valid and after.buffer(1e-12).covers(before)
            assert _growth(before, after, rng) <= budget * (1 + 1e-9) + 1e-12
            if budget < depth:
                assert len(out) == len(ring)
            else:
                assert len(out) < len(ring)
    # a budget beyond the sagitta: nearly a square
    assert len(_simplify_outward(ring, 1e-2, "nnnnnnnnnnnn")) < 20


@pytest.mark.slow
@settings(max_examples=40, deadline=None)
@given(
    st.integers(0, 10_000),
    st.integers(8, 120),
    st.floats(1e-4, 5e-2),
    st.sampled_from(["n", "e", "nen", "nenenene"]),
)
def test_simplify_outward_property_only_grows_within_budget(seed, n, budget, moves):
    """Random star-shaped rings with radial noise: the result (when simple) covers the input and lies within
    the budget of it."""
    from jawgen.grasp.sweep import _simplify_outward

    rng = np.random.default_rng(seed)
    angles = np.sort(rng.uniform(0, 2 * np.pi, n))
    radius = 5 + rng.uniform(-1, 1) * np.sin(3 * angles) + rng.normal(0, 0.02, n)
    ring = np.stack([radius * np.cos(angles), radius * np.sin(angles)], axis=-1)
    before = shapely.Polygon(ring)
    if not before.is_valid:
        return
    for oriented in (ring, ring[::-1]):
        out = _simplify_outward(oriented, budget, moves)
        after = shapely.Polygon(out)
        assert len(out) <= len(ring)
        if not after.is_valid:  # swept_region then keeps the unsimplified ring
            continue
        assert after.buffer(1e-9).covers(before)
        assert _growth(before, after, rng, samples=1000) <= budget * (1 + 1e-9) + 1e-9


# --- input errors -------------------------------------------------------------------------------------------
def test_bad_inputs_raise_value_error():
    segment, _, _ = contact_motion()
    with pytest.raises(ValueError, match="counter-clockwise"):
        swept_region(LEVER[::-1], [segment])
    with pytest.raises(ValueError, match="convex"):
        swept_region(np.array([[0, 0], [4, 0], [2, 1], [4, 4], [0, 4]], float), [segment])
    with pytest.raises(ValueError, match="tol"):
        swept_region(LEVER, [segment], tol=0.0)
    with pytest.raises(ValueError, match="simplify"):
        swept_region(LEVER, [segment], tol=1e-3, simplify=1e-3)
    with pytest.raises(ValueError, match="at least one"):
        swept_region(LEVER, [])
    with pytest.raises(ValueError, match="steps_per_piece"):
        swept_region(LEVER, [segment], steps_per_piece=0)
    with pytest.raises(ValueError, match="theta0 < theta1"):
        MotionSegment(1.0, 1.0, [0, 0], np.sin, lambda a, b: 1.0)
    with pytest.raises(ValueError, match="pivot"):
        MotionSegment(0.0, 1.0, [0, 0, 0], np.sin, lambda a, b: 1.0)
    negative = MotionSegment(0.0, 1.0, [0, 0], np.sin, lambda a, b: -1.0)
    with pytest.raises(ValueError, match="offset_accel_bound"):
        swept_region(LEVER, [negative])
    wrong_shape = MotionSegment(0.0, 1.0, [0, 0], lambda t: 0.0, lambda a, b: 1.0)
    with pytest.raises(ValueError, match="offset"):
        swept_region(LEVER, [wrong_shape])
    with pytest.raises(ValueError, match="x_from"):
        Translation(0.0, [0, 0], float("nan"), 1.0)
