"""Tests of jawgen.sim: geometry helpers, the MJCF model, and simulated grasps built by hand from geometry."""

import json
import math
import sys

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

mujoco = pytest.importorskip("mujoco")

from jawgen import sim  # noqa: E402
from jawgen.sim import SimSetup, place_tip, prism_mass_properties, simulate, tip_touch_x  # noqa: E402

# A tall box, 20 x 40 mm, 6 mm thick: it topples counter-clockwise about C = (0, 0); g = 0 at θt = atan(0.5).
BOX_W, BOX_H, BOX_T = 20.0, 40.0, 6.0
BOX = np.array([[0, 0], [BOX_W, 0], [BOX_W, BOX_H], [0, BOX_H]], dtype=float)

# The lever of DESIGN.md's part file, cm x 10 -> mm; the paper's tips (MECHANICS.md reading): A at 20 mm,
# A' at 9 mm, B at 27 mm, B' at 30 mm; e6 lands at 37 deg.
LEVER = np.array([[0, 0], [4.1, 0], [5.61, 2.24], [3.6, 3.75], [1.02, 3.49], [-1.02, 0.77]]) * 10.0
LEVER_COM = np.array([1.53, 1.58]) * 10.0
LEVER_TARGET = math.radians(37.0)


def box_setup(d_a, d_a_prime, mu_tip=0.087, tip_radius=1.0, target_deg=20.0, **kw):
    r = tip_radius if tip_radius > 0 else sim.POINT_TIP_RADIUS
    return SimSetup(
        outline=BOX, com=[BOX_W / 2, BOX_H / 2], thickness=BOX_T, mu_table=0.176, mu_tip=mu_tip,
        tip_radius=tip_radius, right_tips={"A": (BOX_W + r, d_a)}, left_tips={"A_prime": (-r, d_a_prime)},
        target_angle=math.radians(target_deg), **kw)


def lever_setup(shift_b=0.0, shift_b_prime=0.0, tip_radius=1.0, pieces=False, **kw):
    """The lever with B and B' placed (by place_tip) where they first meet the part at 37 deg, plus shifts in
    x."""
    r = tip_radius if tip_radius > 0 else sim.POINT_TIP_RADIUS
    d_a, d_ap, d_b, d_bp = 20.0, 9.0, 27.0, 30.0
    right = {"A": (float(tip_touch_x(LEVER, 0.0, d_a, "right", r)), d_a),
             "B": (float(place_tip(LEVER, LEVER_TARGET, d_b, "right", d_a, r)) + shift_b, d_b)}
    left = {"A_prime": (float(tip_touch_x(LEVER, 0.0, d_ap, "left", r)), d_ap),
            "B_prime": (float(place_tip(LEVER, LEVER_TARGET, d_bp, "left", d_ap, r)) + shift_b_prime, d_bp)}
    if pieces:  # the same tips as 48-gon discs: the jaw-geometry path of the full run
        ang = np.linspace(0, 2 * np.pi, 48, endpoint=False)
        disc = np.stack([np.cos(ang), np.sin(ang)], axis=1) * r
        kw["right_jaw_pieces"] = [disc + p for p in right.values()]
        kw["left_jaw_pieces"] = [disc + p for p in left.values()]
    return SimSetup(outline=LEVER, com=LEVER_COM, thickness=6.0, mu_table=0.176, mu_tip=0.087,
                    tip_radius=tip_radius, right_tips=right, left_tips=left, target_angle=LEVER_TARGET, **kw)


# ----------------------------------------------------------------------------------------------------
# geometry


def test_prism_mass_properties_box_matches_closed_form():
    mass = 0.01
    centroid, inertia = prism_mass_properties(BOX, BOX_T, mass)
    np.testing.assert_allclose(centroid, [10.0, 0.0, 20.0])
    expected = mass / 12 * np.diag([BOX_H**2 + BOX_T**2, BOX_W**2 + BOX_H**2, BOX_W**2 + BOX_T**2])
    np.testing.assert_allclose(inertia, expected, rtol=1e-12, atol=1e-15)


@st.composite
def convex_polygons(draw):
    n = draw(st.integers(3, 9))
    ang = np.sort(np.array(draw(st.lists(st.floats(0, 2 * np.pi), min_size=n, max_size=n, unique=True))))
    rad = np.array(draw(st.lists(st.floats(5, 40), min_size=n, max_size=n)))
    hull = shapely.convex_hull(shapely.multipoints(np.stack([rad * np.cos(ang), rad * np.sin(ang)], 1)))
    if hull.geom_type != "Polygon" or hull.area < 20:
        return np.array([[0, 0], [10, 0], [3, 8]], dtype=float)
    pts = np.asarray(shapely.geometry.polygon.orient(hull, 1.0).exterior.coords)[:-1]
    return pts


@settings(deadline=None, max_examples=25)
@given(convex_polygons(), st.floats(1.0, 20.0))
def test_prism_mass_properties_match_trimesh(poly, thickness):
    trimesh = pytest.importorskip("trimesh")
    # Extrude in trimesh's frame (polygon in its XY, extrusion along +Z), then map (x, y, z) -> (x, z - t/2,
    # y).
    mesh = trimesh.creation.extrude_polygon(shapely.Polygon(poly), thickness)
    mesh.apply_translation([0, 0, -thickness / 2])
    mesh.apply_transform(np.array([[1, 0, 0, 0], [0, 0, 1, 0], [0, 1, 0, 0], [0, 0, 0, 1]], dtype=float))
    mesh.density = 1.0
    centroid, inertia = prism_mass_properties(poly, thickness, mesh.mass)
    np.testing.assert_allclose(centroid, mesh.center_mass, atol=1e-9 * np.abs(poly).max())
    # trimesh's moment_inertia is about the centre of mass with the axes of the input frame.
    np.testing.assert_allclose(inertia, mesh.moment_inertia, rtol=1e-8, atol=1e-10 * np.abs(inertia).max())


@settings(deadline=None, max_examples=40)
@given(st.floats(0.0, 0.45), st.floats(10.0, 34.0), st.floats(0.0, 2.0))  # heights on the side faces
def test_tip_touch_x_box_matches_closed_form(theta, height, r):
    # The right face offset by r along its normal (cos θ, sin θ): x = (W + r)/cos θ - z tan θ;
    # the left face: x = -r/cos θ - z tan θ.
    right = tip_touch_x(BOX, theta, height, "right", r)
    left = tip_touch_x(BOX, theta, height, "left", r)
    assert right == pytest.approx((BOX_W + r) / math.cos(theta) - height * math.tan(theta), abs=1e-9)
    assert left == pytest.approx(-r / math.cos(theta) - height * math.tan(theta), abs=1e-9)


@settings(deadline=None, max_examples=40)
@given(convex_polygons(), st.floats(0.0, 1.2), st.floats(0.05, 0.95), st.floats(0.0, 3.0),
       st.sampled_from(["right", "left"]))
def test_tip_touch_x_touches_the_rotated_part(poly, theta, frac, r, side):
    c, s = math.cos(theta), math.sin(theta)
    turned = poly @ np.array([[c, s], [-s, c]])
    z0, z1 = turned[:, 1].min(), turned[:, 1].max()
    h = z0 + frac * (z1 - z0)
    x = tip_touch_x(poly, theta, h, side, r)
    part = shapely.Polygon(turned)
    out = 1.0 if side == "right" else -1.0
    assert shapely.distance(part, shapely.Point(x, h)) == pytest.approx(r, abs=1e-7)
    # It is the outermost such point: a little further out no longer touches, a little further in overlaps.
    assert shapely.distance(part, shapely.Point(x + out * 1e-4, h)) > r - 1e-9
    inner = shapely.distance(part, shapely.Point(x - out * 1e-3, h))
    assert inner < r or (r == 0 and inner == 0)


def test_tip_touch_x_rejects_missing_height_and_bad_side():
    with pytest.raises(ValueError, match="misses the part"):
        tip_touch_x(BOX, 0.0, 60.0, "right", 1.0)
    with pytest.raises(ValueError, match="side"):
        tip_touch_x(BOX, 0.0, 10.0, "up", 1.0)


def test_place_tip_meets_the_part_at_theta_in_the_jaw_frame():
    theta, r, d_a, d_b = math.radians(20), 1.0, 32.0, 12.0
    x_b = place_tip(BOX, theta, d_b, "right", d_a, r)
    # At θ = 0 it is A's own touch point; at θ the jaw has moved by A's shift and B lies on the dilated part.
    assert place_tip(BOX, 0.0, d_b, "right", d_a, r) == pytest.approx(BOX_W + r)
    shift = tip_touch_x(BOX, theta, d_a, "right", r) - (BOX_W + r)
    assert x_b + shift == pytest.approx(tip_touch_x(BOX, theta, d_b, "right", r))
    # Both on the right face: (W + r)/cos θ cancels, the face below A swings right by (dA - dB) tan θ.
    assert x_b == pytest.approx(BOX_W + r + (d_a - d_b) * math.tan(theta), rel=1e-12)
    assert x_b > BOX_W + r


# ------------------------------------------------------------------------------------------------- setup,
# model


def test_setup_defaults_mass_from_density_and_freezes_arrays():
    s = box_setup(32.0, 2.0)
    assert s.mass == pytest.approx(sim.DEFAULT_DENSITY * BOX_W * BOX_H * BOX_T)
    assert s.capsule_radius == 1.0 and s.width == BOX_W
    with pytest.raises(ValueError):
        s.outline[0, 0] = 1.0
    assert box_setup(32.0, 2.0, tip_radius=0.0).capsule_radius == sim.POINT_TIP_RADIUS
    rolled = SimSetup(**{**s.__dict__, "outline": np.roll(BOX, 2, axis=0)})  # any start: stored from C on
    np.testing.assert_array_equal(rolled.outline, BOX)


@pytest.mark.parametrize("change, match", [
    ({"outline": BOX[::-1]}, "counter-clockwise in its resting pose"),
    ({"outline": [[0, 0], [20, 0], [5, 5], [0, 40]]}, "convex and counter-clockwise"),
    ({"outline": BOX + [1.0, 0.0]}, "pivot C"),
    ({"thickness": -1.0}, "thickness"),
    ({"mu_tip": True}, "mu_tip"),
    ({"target_angle": 37.0}, "radians"),
    ({"com": [1.0, float("nan")]}, "com"),
    ({"right_tips": {"B": (30.0, 10.0)}}, "right_tips must contain tip 'A'"),
    ({"left_tips": {"A_prime": (0.0, 1.0), "C": (0.0, 2.0)}}, "unknown tip"),
    ({"right_jaw_pieces": [BOX]}, "both right_jaw_pieces and left_jaw_pieces"),
])
def test_setup_rejects_bad_input(change, match):
    args = dict(outline=BOX, com=[10.0, 20.0], thickness=6.0, mu_table=0.2, mu_tip=0.1, tip_radius=1.0,
                right_tips={"A": (21.0, 30.0)}, left_tips={"A_prime": (-1.0, 2.0)}, target_angle=0.3)
    args.update(change)
    with pytest.raises(ValueError, match=match):
        SimSetup(**args)


def test_model_frames_friction_and_inertia():
    s = lever_setup()
    model = mujoco.MjModel.from_xml_string(sim.build_mjcf(s, "all"))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    gid = {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g): g for g in range(model.ngeom)}
    # No default collisions: every contact comes from a <pair> with the intended coefficient.
    assert np.all(model.geom_contype == 0) and np.all(model.geom_conaffinity == 0)
    pairs = {tuple(sorted((model.pair_geom1[k], model.pair_geom2[k]))): model.pair_friction[k, 0]
             for k in range(model.npair)}
    assert pairs[tuple(sorted((gid["part"], gid["table"])))] == pytest.approx(0.176)
    for tip in ("tip_A", "tip_B", "tip_A_prime", "tip_B_prime"):
        assert pairs[tuple(sorted((gid["part"], gid[tip])))] == pytest.approx(0.087)
    # Part at θ = 0 on the table; A and A' (jaws at zero) just touch it; B and B' do not (they touch at θd).
    fromto = np.zeros(6)
    dist = {g: mujoco.mj_geomDistance(model, data, gid["part"], gid[g], 0.05, fromto) / 1e-3
            for g in ("table", "tip_A", "tip_A_prime", "tip_B", "tip_B_prime")}
    assert abs(dist["table"]) < 1e-6 and abs(dist["tip_A"]) < 1e-5 and abs(dist["tip_A_prime"]) < 1e-5
    assert dist["tip_B"] > 0.5 and dist["tip_B_prime"] > 0.05
    # Mass, COM and inertia (kg, m) as computed for the extruded polygon, placed at the given COM.
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "part")
    assert model.body_mass[body] == pytest.approx(s.mass)
    np.testing.assert_allclose(data.xipos[body], [LEVER_COM[0] * 1e-3, 0, LEVER_COM[1] * 1e-3], atol=1e-12)
    _, inertia = prism_mass_properties(LEVER, 6.0, s.mass)
    np.testing.assert_allclose(np.sort(model.body_inertia[body]), np.sort(np.linalg.eigvalsh(inertia)) * 1e-6,
                               rtol=1e-6)


@pytest.mark.parametrize("theta", [-0.4, 0.1, 0.7, 1.4])
def test_angle_is_counter_clockwise_in_xz(theta):
    # A counter-clockwise turn seen with X right, Z up is a turn about -Y: the body x axis goes to (cos, 0,
    # sin).
    s = box_setup(32.0, 2.0)
    model = mujoco.MjModel.from_xml_string(sim.build_mjcf(s, "toppling"))
    data = mujoco.MjData(model)
    data.qpos[3:7] = [math.cos(theta / 2), 0.0, -math.sin(theta / 2), 0.0]
    mujoco.mj_forward(model, data)
    verts = sim._extrude(BOX, BOX_T / 2) * 1e-3
    got, tilt, low, _ = sim._part_pose(data, 1, verts)
    assert got == pytest.approx(theta) and tilt == pytest.approx(0.0, abs=1e-12)
    # The top-left corner (0, 40) moves to (-40 sin θ, 40 cos θ): to the left for θ > 0.
    corner = data.xpos[1] + data.xmat[1].reshape(3, 3) @ np.array([0.0, 0.0, 0.04])
    np.testing.assert_allclose(corner[[0, 2]], [-0.04 * math.sin(theta), 0.04 * math.cos(theta)], atol=1e-12)
    assert low == pytest.approx(min(0.0, BOX_W * math.sin(theta)), abs=1e-9)  # (W, 0) dips for θ < 0


def test_missing_mujoco_raises_import_error_naming_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)  # makes `import mujoco` raise ImportError
    with pytest.raises(ImportError, match=r"jawgen\[sim\]") as info:
        simulate(box_setup(32.0, 2.0), tips="toppling")
    assert isinstance(info.value, sim.MujocoNotInstalledError)


def test_simulate_rejects_bad_tips_argument_and_missing_b():
    with pytest.raises(ValueError, match="tips"):
        simulate(box_setup(32.0, 2.0), tips="some")
    with pytest.raises(ValueError, match="B"):
        simulate(box_setup(32.0, 2.0), tips="all")


# ------------------------------------------------------------------------------------------------ toppling
# runs


@pytest.mark.slow
@pytest.mark.parametrize("tip_radius", [1.0, 0.0])
def test_box_topples_counter_clockwise_with_a_high_and_jams_with_a_low(tip_radius):
    high = simulate(box_setup(0.8 * BOX_H, 2.0, tip_radius=tip_radius), tips="toppling")
    low = simulate(box_setup(0.05 * BOX_H, 2.0, mu_tip=0.8, tip_radius=tip_radius), tips="toppling")
    # A high: the part rolls about C to θd, C on the table, the jaws closing on it.
    assert high.success and high.reached_target and not high.c_lifted, high.reasons
    assert high.final_angle == pytest.approx(math.radians(20), abs=math.radians(1))
    assert high.max_pivot_lift_mm < 0.2
    moving = high.angle > math.radians(0.5)
    assert np.all(np.diff(high.angle[moving]) > -math.radians(0.05))  # counter-clockwise, no going back
    assert high.separation[-1] < high.separation[moving][0] - 5.0  # the jaws closed while it turned
    # A at 5 % of the height with a grippy tip: the jaws clamp it flat, short of the target.
    assert not low.success and not low.reached_target
    assert low.stalled and low.max_angle < math.radians(2)
    assert low.success != high.success and low.reasons and not high.reasons


@pytest.mark.slow
def test_lever_c_lifts_with_a_below_a_prime():
    # A 3 mm up on the lever's right chain, A' at 9 mm: the part turns about A' and C leaves the table.
    d_a, d_ap = 3.0, 9.0
    s = SimSetup(outline=LEVER, com=LEVER_COM, thickness=6.0, mu_table=0.176, mu_tip=0.087, tip_radius=1.0,
                 right_tips={"A": (float(tip_touch_x(LEVER, 0, d_a, "right", 1.0)), d_a)},
                 left_tips={"A_prime": (float(tip_touch_x(LEVER, 0, d_ap, "left", 1.0)), d_ap)},
                 target_angle=LEVER_TARGET)
    res = simulate(s, tips="toppling")
    assert not res.success and res.c_lifted and res.max_pivot_lift_mm > 0.2
    assert any("C lifted" in r for r in res.reasons)


@pytest.mark.slow
def test_box_topples_the_wrong_way_when_a_prime_pushes_above_a():
    res = simulate(box_setup(2.0, 20.0), tips="toppling")
    assert not res.success and res.wrong_way and res.final_angle < -math.radians(5)
    assert any("wrong way" in r for r in res.reasons)


# ---------------------------------------------------------------------------------------------------- full
# runs


@pytest.mark.slow
def test_lever_full_run_succeeds_with_b_placed_at_the_final_pose():
    res = simulate(lever_setup(), tips="all")
    tol = math.radians(1.0)
    assert res.success, res.reasons
    assert res.first_touch["B"] == pytest.approx(LEVER_TARGET, abs=tol)
    assert res.first_touch["B_prime"] == pytest.approx(LEVER_TARGET, abs=tol)
    assert res.final_angle == pytest.approx(LEVER_TARGET, abs=tol)
    assert all(res.touching_at_end.values())
    assert res.held_after_lift and res.lift_slip_mm < 0.5 and abs(res.lift_rotation) < tol


@pytest.mark.slow
def test_lever_full_run_fails_when_b_touches_early():
    # B 3 mm further in: it meets the part almost at once
    res = simulate(lever_setup(shift_b=-3.0), tips="all")
    assert not res.success
    assert res.first_touch["B"] is not None and res.first_touch["B"] < LEVER_TARGET - math.radians(10)
    assert any("tip B first touched" in r for r in res.reasons)


@pytest.mark.slow
def test_lever_full_run_with_jaw_pieces_assigns_contacts_to_the_nearest_tip():
    res = simulate(lever_setup(pieces=True), tips="all")
    assert res.success, res.reasons
    assert res.first_touch["B"] == pytest.approx(LEVER_TARGET, abs=math.radians(1))
    assert res.first_touch["B_prime"] == pytest.approx(LEVER_TARGET, abs=math.radians(1))
    early = simulate(lever_setup(shift_b=-3.0, pieces=True), tips="all")
    assert not early.success and early.first_touch["B"] < LEVER_TARGET - math.radians(10)


@pytest.mark.slow
def test_determinism_and_verify_contract():
    s = lever_setup()
    one = sim.verify(s)
    two = sim.verify(s)
    for run in ("toppling", "full"):
        one[run].pop("wall_time_s")
        two[run].pop("wall_time_s")
    assert one == two
    assert set(one) == {"success", "toppling", "full"} and one["success"] is True
    assert one["toppling"]["run"] == "toppling" and one["full"]["run"] == "full"
    assert one["full"]["first_touch_deg"]["B"] == pytest.approx(37.0, abs=1.0)
    json.dumps(one)  # JSON-ready
    series = simulate(s, tips="toppling").to_dict(series=True)
    assert len(series["angle_deg"]) == len(series["t_s"]) == len(series["separation_mm"]) > 100
    json.dumps(series)




@pytest.mark.slow
def test_values_are_read_only_and_pickle():
    import pickle

    s = lever_setup()
    with pytest.raises(TypeError):
        s.right_tips["A"] = (0.0, 0.0)
    back = pickle.loads(pickle.dumps(s))
    assert dict(back.right_tips) == dict(s.right_tips) and np.array_equal(back.outline, s.outline)
    res = simulate(box_setup(32.0, 2.0), tips="toppling")
    again = pickle.loads(pickle.dumps(res))
    assert again.to_dict() == res.to_dict()
