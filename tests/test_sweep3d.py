"""Tests for jawgen.cad.sweep3d: convex pieces, the 3D sweep, jaws cut from it and the 3D clearance check.

One design (the shipped mesh part boss-lever) serves every test: its trajectory also drives a prism (the
part's outline extruded over its thickness), for which the 3D path must agree with the 2D one.
"""

import json
import math
import time
from pathlib import Path

import manifold3d
import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon, box

import jawgen
from jawgen import checks, jaws
from jawgen.cad import build, profiles, solids
from jawgen.cad import sweep3d as s3
from jawgen.grasp.motion import jaw_opening
from jawgen.grasp.sweep import sweep_angles

SIDES = ("right", "left")
PARTS = Path(__file__).resolve().parents[1] / "parts"


def slice_xz(solid, y: float) -> Polygon:
    """The solid's cross-section at height y along Y, as a shapely geometry in (x, z)."""
    # rotate([-90, 0, 0]) maps (x, y, z) -> (x, z, -y): slicing at height -y gives the section at y in (x, z)
    section = solid.rotate([-90.0, 0.0, 0.0]).slice(-y)
    polys = []
    for contour in section.to_polygons():
        contour = np.asarray(contour)
        if len(contour) >= 3:
            polys.append(Polygon(contour))
    outers = [p for p in polys if p.exterior.is_ccw]
    holes = [p for p in polys if not p.exterior.is_ccw]
    geom = shapely.union_all(outers) if outers else Polygon()
    for h in holes:
        geom = geom.difference(Polygon(h.exterior.coords))
    return geom


def probe(solid, point, size=0.05) -> float:
    """Volume of solid inside a small cube centred at point: > 0 means material there."""
    cube = manifold3d.Manifold.cube([size] * 3, True).translate(list(point))
    return (solid ^ cube).volume()


@pytest.fixture(scope="module")
def boss():
    part = jawgen.load_part(PARTS / "boss-lever.toml")
    design = jawgen.design(part)
    t0 = time.perf_counter()
    inputs = build.jaw_inputs(design)
    t_inputs = time.perf_counter() - t0
    out = {
        "part": part,
        "design": design,
        "traj": design.best.traj,
        "inputs": inputs,
        "mesh": s3.planar_mesh(part),
        "opening": jaw_opening(design.part),
        "profiles": {},
        "jaws2d": {},
        "t2d": {},
        "t_inputs": t_inputs,
    }
    for side in SIDES:
        t0 = time.perf_counter()
        prof = profiles.swept_profile(inputs[side])
        jaw = solids.jaw_solid(prof, inputs[side])
        out["t2d"][side] = time.perf_counter() - t0
        out["profiles"][side], out["jaws2d"][side] = prof, jaw
    return out


@pytest.fixture(scope="module")
def boss3d(boss):
    """The 3D-sweep jaws of the boss lever, with their build times."""
    out = {"sweep": {}, "jaw": {}, "t_sweep": {}, "t_jaw": {}}
    for side in SIDES:
        t0 = time.perf_counter()
        sw = s3.sweep3d(boss["mesh"], boss["traj"], side, build.SWEEP_TOL, opening=boss["opening"])
        out["t_sweep"][side] = time.perf_counter() - t0
        t0 = time.perf_counter()
        out["jaw"][side] = s3.swept3d_jaw(boss["profiles"][side], sw, boss["inputs"][side], "swept")
        out["t_jaw"][side] = time.perf_counter() - t0
        out["sweep"][side] = sw
    return out


@pytest.fixture(scope="module")
def prism(boss):
    """The boss lever's outline extruded over its whole thickness: the part the 2D path assumes."""
    y0, y1 = boss["part"].extra["mesh"]["problem"].y_range
    return s3.prism_mesh(boss["traj"].geometry.vertices, y0, y1), (y0, y1)


# ------------------------------------------------------------------------------------------ pieces
def test_convex_pieces_of_the_boss_lever_are_plate_and_boss(boss):
    V, F = s3.canonical_mesh(boss["mesh"], boss["traj"].geometry)
    pieces = s3.convex_pieces(V, F)
    assert [p.kind for p in pieces] == ["prism", "prism"]
    plate, hub = pieces
    assert (plate.y0, plate.y1, hub.y0, hub.y1) == pytest.approx((-6.0, 0.0, 0.0, 6.0), abs=1e-6)
    outline = Polygon(boss["traj"].geometry.vertices)
    assert shapely.hausdorff_distance(Polygon(plate.polygon), outline) < 1e-6
    # the boss: a 64-gon of radius 8 about (21, 46), its bore filled by the hull
    assert len(hub.polygon) == 64
    radius = np.hypot(*(hub.polygon - [21.0, 46.0]).T)
    assert radius == pytest.approx(8.0, abs=1e-4)


def _taper(boss, shrink):
    """A convex part whose XZ hull is the lever outline: the outline at y = -6 and 0, shrunk about its
    centroid by `shrink` at y = 6 (a hull piece on [0, 6])."""
    hexa = np.asarray(boss["traj"].geometry.vertices)
    small = hexa.mean(axis=0) + shrink * (hexa - hexa.mean(axis=0))

    def ring(xz, y):
        return np.column_stack([xz[:, 0], np.full(len(xz), y), xz[:, 1]])

    mesh = manifold3d.Manifold.hull_points(np.vstack([ring(hexa, -6.0), ring(hexa, 0.0), ring(small, 6.0)]))
    m = mesh.to_mesh64()
    return np.asarray(m.vert_properties)[:, :3].copy(), np.asarray(m.tri_verts).copy(), mesh


def test_prism_cover_contains_a_tapered_piece_and_keeps_its_budget(boss):
    V, F, solid = _taper(boss, 0.7)
    pieces = s3.convex_pieces(V, F)
    assert [p.kind for p in pieces] == ["prism", "hull"]
    cover = s3.prism_cover(pieces, cover_tol=0.5, max_prisms=8)
    assert len(cover) <= 8 and all(p.kind == "prism" for p in cover)
    steps = cover[1:]
    assert steps[0].y0 == pytest.approx(0.0) and steps[-1].y1 == pytest.approx(6.0)
    assert all(a.y1 == pytest.approx(b.y0) for a, b in zip(steps[:-1], steps[1:], strict=True))
    # sampled points of the piece lie in the prism covering their height, and the staircase is tight to
    # within its recorded cover_error
    sections = [slice_xz(solid, y) for y in (1e-9, 6 - 1e-9)]
    d = shapely.hausdorff_distance(*sections)
    assert [p.cover_error for p in steps] == pytest.approx([d / len(steps)] * len(steps), rel=1e-3)
    rng = np.random.default_rng(7)
    hull = pieces[1].points
    w = rng.dirichlet(np.ones(len(hull)) * 0.3, size=400)
    pts = w @ hull
    for p in steps:
        sel = pts[(pts[:, 1] >= p.y0) & (pts[:, 1] <= p.y1)]
        poly = Polygon(p.polygon).buffer(1e-9)
        assert shapely.contains_xy(poly, sel[:, 0], sel[:, 2]).all()
        section = slice_xz(solid, p.y0 + 1e-9)
        assert shapely.hausdorff_distance(section, Polygon(p.polygon)) <= p.cover_error + 1e-6


# ------------------------------------------------------------------------------------------ prism = 2D
@pytest.mark.slow
@pytest.mark.parametrize("side", SIDES)
def test_prism_sweep_agrees_with_the_2d_sweep(boss, prism, side):
    (V, F), (y0, y1) = prism
    sweep2d = boss["inputs"][side].sweep
    sw = s3.sweep3d((V, F), boss["traj"], side, build.SWEEP_TOL, opening=boss["opening"])
    assert [p.kind for p in sw.pieces] == ["prism"]
    assert sw.certified_error <= build.SWEEP_TOL
    for y in (y0 + 1e-3, 0.5 * (y0 + y1), y1 - 1e-3):
        section = slice_xz(sw.solid, y)
        assert section.symmetric_difference(sweep2d).area < 1e-6 * sweep2d.area
    assert slice_xz(sw.solid, y1 + 1e-3).is_empty


@pytest.mark.slow
@pytest.mark.parametrize("side", SIDES)
def test_prism_hull_sweep_contains_the_2d_sweep_and_overshoots_by_at_most_a_step(boss, prism, side):
    """The general construction (3D hulls of consecutive poses of the whole piece, grown by the step bound)
    against the 2D sweep: it contains the 2D sweep shrunk by the certified error, and overshoots it by at most
    half the largest displacement d of a point within one step (x = λa + (1-λ)b, a ∈ K_a, b ∈ K_b, lies within
    (1-λ)d of K_a and within λd of K_b)."""
    (V, F), (y0, y1) = prism
    traj = boss["traj"]
    sweep2d = boss["inputs"][side].sweep
    sw = s3.sweep3d((V, F), traj, side, build.SWEEP_TOL, opening=boss["opening"], method="hulls")
    assert sw.regions == (None,) and sw.certified_error <= build.SWEEP_TOL
    segs, _ = s3.jaw_motion(traj, side, boss["opening"])
    xz = sw.pieces[0].points[:, [0, 2]]
    step = 0.0
    for seg in segs:
        angles, _ = sweep_angles(xz, seg, build.SWEEP_TOL)
        r = np.linalg.norm(xz - seg.pivot, axis=1).max()
        step = max(step, float(np.max(r * np.diff(angles) + np.abs(np.diff(seg.offset(angles))))))
    inner = sweep2d.buffer(-2 * build.SWEEP_TOL)
    pts = np.asarray(shapely.get_coordinates(shapely.segmentize(inner.exterior, 0.5)))
    overshoot = 0.0
    for y in (y0 + 1e-3, 0.5 * (y0 + y1), y1 - 1e-3):
        section = slice_xz(sw.solid, y)
        assert shapely.contains_xy(section, pts[:, 0], pts[:, 1]).all()
        outside = shapely.difference(section, sweep2d)
        if not outside.is_empty:
            ring = shapely.get_coordinates(outside)
            overshoot = max(overshoot, float(shapely.distance(shapely.points(ring), sweep2d).max()))
    print(f"\n{side}: hull-of-poses overshoot {overshoot * 1e3:.1f} um (bound {step / 2 * 1e3:.1f} um), "
          f"{sw.n_poses} poses, {sw.seconds * 1e3:.0f} ms")
    assert overshoot <= step / 2 + 2 * build.SWEEP_TOL


@pytest.mark.slow
@pytest.mark.parametrize("side", SIDES)
def test_prism_jaw_agrees_with_the_2d_jaw(boss, prism, side):
    (V, F), _ = prism
    sw = s3.sweep3d((V, F), boss["traj"], side, build.SWEEP_TOL, opening=boss["opening"])
    jaw3 = s3.swept3d_jaw(boss["profiles"][side], sw, boss["inputs"][side], "swept")
    jaw2 = boss["jaws2d"][side]
    assert jaw3.volume() == pytest.approx(jaw2.volume(), rel=1e-4)
    # The bands rebuild the 2D profile's material with the same operations but not bit for bit (the profile
    # snaps vertices within ~2e-4 mm of a tooth circle onto it, its outer faces sit up to ~1e-4 mm inside the
    # block, closings are applied once more): they agree to within the checks' tolerance or two chord sagittas
    # of the largest arc (tool or tip radius; each construction's arcs are chords of the true ones), and where
    # the 3D jaw has material the 2D one lacks, it keeps the clearance from the sweep.
    assert jaw3.bounding_box() == pytest.approx(jaw2.bounding_box(), abs=5e-4)
    spec = boss["inputs"][side].spec
    zones = s3.tooth_zones(boss["profiles"][side].teeth, spec)
    radius = max([spec.tool_radius] + [t.radius for t in boss["profiles"][side].teeth])
    agree = max(checks.TOL, 2 * radius * (1 - math.cos(math.pi / (4 * profiles.QUAD_SEGS))))
    for y in (-5.0, 0.0, 5.0):  # through the finger and, at y = -5, the counterbores
        a, b = slice_xz(jaw3, y), slice_xz(jaw2, y)
        assert shapely.hausdorff_distance(a, b) < agree
        assert a.symmetric_difference(b).area < 2e-4 * b.area
        extra = shapely.difference(a, b).difference(zones)
        assert shapely.distance(extra, boss["inputs"][side].sweep) >= spec.clearance - 1e-4


# ------------------------------------------------------------------------------------------ the boss lever
@pytest.mark.slow
@pytest.mark.parametrize("side", SIDES)
def test_boss_lever_3d_jaw_is_watertight_and_clears_the_mesh(boss, boss3d, side):
    jaw = boss3d["jaw"][side]
    report = checks.check_mesh(jaw, jaw=side)
    assert all(c.ok for c in report), [c.message for c in report if not c.ok]
    traj, spec = boss["traj"], boss["inputs"][side].spec
    thetas = np.linspace(0.0, traj.theta_d, 21)
    kwargs = dict(teeth=boss["profiles"][side].teeth, spec=spec, opening=boss["opening"])
    check = checks.check_clearance_3d(jaw, boss["mesh"], traj, side, thetas, spec.clearance, **kwargs)
    assert check.ok, check.message
    assert check.value >= spec.clearance - checks.TOL
    # the check measures something: asking for more clearance than was cut fails, at the clearance cut
    tighter = checks.check_clearance_3d(jaw, boss["mesh"], traj, side, thetas, spec.clearance + 0.2, **kwargs)
    assert not tighter.ok and tighter.value == pytest.approx(spec.clearance, abs=0.02)


@pytest.mark.slow
@pytest.mark.parametrize("side", SIDES)
def test_boss_lever_3d_jaw_follows_the_thin_plate(boss, boss3d, side):
    """Beside the plate (where only the boss passes) the 3D jaw keeps material that the 2D jaw cuts away; at
    the plate it is the 2D jaw."""
    jaw3, jaw2 = boss3d["jaw"][side], boss["jaws2d"][side]
    sw = boss3d["sweep"][side]
    assert sw.certified_error <= build.SWEEP_TOL and sw.cover_error == 0.0
    assert jaw3.volume() > 1.2 * jaw2.volume()
    plate_band = slice_xz(jaw3, -3.0)
    assert plate_band.symmetric_difference(slice_xz(jaw2, -3.0)).area < 1e-3 * plate_band.area
    # a point in the 2D air but far from the boss's sweep, at y = 3 (above the plate's face y = 0)
    prof = boss["profiles"][side]
    hub = sw.regions[1].polygon.buffer(prof.clearance + 2 * prof.wall_min)
    candidates = shapely.difference(slice_xz(jaw3, 3.0), slice_xz(jaw2, 3.0)).difference(hub).buffer(-0.5)
    assert candidates.area > 5.0
    point = max(getattr(candidates, "geoms", [candidates]), key=lambda g: g.area).representative_point()
    assert probe(jaw3, (point.x, 3.0, point.y)) > 0 and probe(jaw2, (point.x, 3.0, point.y)) == 0


@pytest.mark.slow
def test_boss_lever_tips_style_from_the_3d_sweep(boss, boss3d):
    side = "right"
    inputs = boss["inputs"][side]
    prof = profiles.tips_profile(inputs)
    jaw3 = s3.swept3d_jaw(prof, boss3d["sweep"][side], inputs, "tips")
    jaw2 = solids.jaw_solid(prof, inputs)
    assert all(c.ok for c in checks.check_mesh(jaw3, jaw=side))
    assert jaw3.volume() >= jaw2.volume() * (1 - 1e-4)  # the necks cross free space: all of them are kept
    for tooth in prof.teeth:
        assert probe(jaw3, (tooth.centre[0], 0.0, tooth.centre[1])) > 0
    check = checks.check_clearance_3d(
        jaw3,
        boss["mesh"],
        boss["traj"],
        side,
        np.linspace(0, boss["traj"].theta_d, 11),
        inputs.spec.clearance,
        teeth=prof.teeth,
        spec=inputs.spec,
        opening=boss["opening"],
    )
    assert check.ok, check.message
    with pytest.raises(ValueError, match="style"):
        s3.swept3d_jaw(prof, boss3d["sweep"][side], inputs, "swept")


@pytest.mark.slow
def test_boss_lever_timing_3d_against_2d(boss, boss3d):
    t2 = boss["t_inputs"] + sum(boss["t2d"].values())
    t3 = boss["t_inputs"] + sum(boss["t2d"][s] + boss3d["t_sweep"][s] + boss3d["t_jaw"][s] for s in SIDES)
    ratio = t3 / t2
    print(f"\nboss-lever, both jaws: 2D path {t2:.2f} s (inputs {boss['t_inputs']:.3f} s, profiles + solids "
          f"{sum(boss['t2d'].values()):.2f} s); 3D path {t3:.2f} s (3D sweeps "
          f"{sum(boss3d['t_sweep'].values()):.3f} s, 3D jaws {sum(boss3d['t_jaw'].values()):.2f} s); "
          f"ratio 3D/2D {ratio:.1f}")
    assert ratio < 25.0  # a regression guard: stacked-cap unions once made this ~40


# ------------------------------------------------------------------------------------------ general pieces
@pytest.mark.slow
def test_taper_hull_sweep_contains_mid_step_poses_and_its_jaw_clears(boss):
    V, F, _ = _taper(boss, 0.9)
    traj, side, tol = boss["traj"], "right", 0.05  # a coarse grid: chord errors of ~tol between poses
    sw = s3.sweep3d((V, F), traj, side, tol, opening=boss["opening"], method="hulls")
    assert [p.kind for p in sw.pieces] == ["prism", "hull"] and sw.certified_error <= tol
    Vc, Fc = s3.canonical_mesh((V, F), traj.geometry)
    part = s3._manifold(Vc, Fc)
    worst_chord = 0.0
    segs, _ = s3.jaw_motion(traj, side, boss["opening"])
    angles, _ = sweep_angles(Vc[:, [0, 2]], segs[0], tol)
    for a, b in zip(angles[:-1], angles[1:], strict=True):
        mid = 0.5 * (a + b)
        posed = part.transform(s3.pose_matrix(traj, side, mid))
        assert (posed - sw.solid).volume() < 1e-9
        ends = [s3._pose3(Vc, segs[0].pivot, np.array([t]), segs[0].offset(np.array([t])))[0] for t in (a, b)]
        here = s3._pose3(Vc, segs[0].pivot, np.array([mid]), segs[0].offset(np.array([mid])))[0]
        worst_chord = max(worst_chord, float(np.linalg.norm(here - 0.5 * (ends[0] + ends[1]), axis=1).max()))
    assert worst_chord > 0.2 * tol  # the dilation is what keeps the mid-step poses inside
    # the jaw from the prism cover of the same part (a small budget keeps the test fast)
    auto = s3.sweep3d((V, F), traj, side, build.SWEEP_TOL, opening=boss["opening"], max_prisms=4)
    assert len(auto.pieces) == 4 and auto.cover_error > 0
    jaw = s3.swept3d_jaw(boss["profiles"][side], auto, boss["inputs"][side], "swept")
    assert all(c.ok for c in checks.check_mesh(jaw, jaw=side))
    spec = boss["inputs"][side].spec
    check = checks.check_clearance_3d(jaw, (V, F), traj, side, np.linspace(0, traj.theta_d, 11),
                                      spec.clearance, teeth=boss["profiles"][side].teeth, spec=spec,
                                      opening=boss["opening"])
    assert check.ok, check.message
    with pytest.raises(ValueError, match="method='auto'"):
        s3.swept3d_jaw(boss["profiles"][side], sw, boss["inputs"][side], "swept")


# ------------------------------------------------------------------------------------------ small pieces
def test_snap_ranges_removes_thin_fins_only_where_they_would_be():
    airs = [box(0, 0, 10, 10), box(0, 0, 10, 10), box(20, 0, 30, 10), box(-1, -1, 11, 11)]
    contains = s3._containment(airs)
    # a 0.5 mm gap between two cuts over the same columns: closed; a range 0.6 mm from a face: through the
    # face
    out = s3._snap_ranges([(-3.0, -1.0), (-0.5, 2.0)], airs[:2], 7.0, 1.0, s3._containment(airs[:2]))
    assert out == [(-3.0, -0.5), (-0.5, 2.0)]
    out = s3._snap_ranges([(0.0, 6.4)], airs[:1], 7.0, 1.0, s3._containment(airs[:1]))
    assert out == [(0.0, 8.0)]
    # no common columns: no fin, nothing moves
    out = s3._snap_ranges([(-3.0, -1.0), (-0.5, 2.0), (-9.0, -8.5)], [airs[0], airs[2], airs[1]], 7.0, 1.0,
                          s3._containment([airs[0], airs[2], airs[1]]))
    assert out[:2] == [(-3.0, -1.0), (-0.5, 2.0)]
    # a third cut covering the whole gap over those columns: no fin either
    out = s3._snap_ranges([(-3.0, -1.0), (-0.5, 2.0), (-1.5, 0.0)], [airs[0], airs[1], airs[3]], 7.0, 1.0,
                          s3._containment([airs[0], airs[1], airs[3]]))
    assert out[:2] == [(-3.0, -1.0), (-0.5, 2.0)]
    assert contains(3, 0) and not contains(0, 3)


def test_stack_solid_is_the_union_of_the_extruded_bands():
    ring = box(0, 0, 10, 10).difference(box(3, 3, 7, 7))
    stack = [(-2.0, 0.0, box(0, 0, 10, 10)), (0.0, 0.5, ring), (0.5, 3.0, ring.union(box(10, 0, 14, 2))),
             (3.0, 4.0, box(2, 2, 8, 5))]  # (open above the ring's hole: no sealed cavity)
    solid = s3._stack_solid(stack)
    assert s3._stack_mesh(stack, s3._columns(stack)) is not None  # built directly, no boolean
    assert solid.volume() == pytest.approx(sum((b - a) * m.area for a, b, m in stack), rel=1e-12)
    assert all(c.ok for c in checks.check_mesh(solid))
    for (a, b, m) in stack:
        assert slice_xz(solid, 0.5 * (a + b)).symmetric_difference(m).area < 1e-9
    # two bands touching only along an edge: no manifold mesh exists, the union of prisms is used
    pinch = [(-1.0, 0.0, box(0, 0, 1, 1)), (0.0, 1.0, box(1, 0, 2, 1))]
    assert s3._stack_mesh(pinch, s3._columns(pinch)) is None
    assert s3._stack_solid(pinch).volume() == pytest.approx(2.0)


def test_canonical_mesh_follows_a_mirrored_part_and_rejects_another_part():
    outline = [[0, 0], [30, 0], [38, 18], [30, 55], [10, 60], [-11.3, 11.3]]
    part = jawgen.Part(outline=outline, com=[15, 25], mu_table=0.2, mu_tip=0.1, target_angle=-20, thickness=8)
    assert part.geometry.mirrored
    V, F = s3.canonical_mesh(s3.planar_mesh(part), part.geometry)
    hull = shapely.convex_hull(shapely.multipoints(V[:, [0, 2]]))
    assert shapely.hausdorff_distance(hull, Polygon(part.geometry.vertices)) < 1e-9
    assert np.ptp(V[:, 1]) == pytest.approx(8.0)
    assert s3._manifold(V, F).volume() == pytest.approx(Polygon(part.geometry.vertices).area * 8.0)
    other = jawgen.Part(outline=[[0, 0], [20, 0], [20, 20], [0, 20]], com=[10, 10], mu_table=0.2, mu_tip=0.1,
                        target_angle=30)
    with pytest.raises(ValueError, match="does not match"):
        s3.canonical_mesh(s3.planar_mesh(other), part.geometry)


@pytest.mark.slow
def test_build_3d_swept_jaws_glue(boss, boss3d):
    details = {}
    jaws = s3.build_3d_swept_jaws(
        boss["design"], boss["inputs"], profiles_2d=boss["profiles"], details=details
    )
    assert set(jaws) == set(SIDES) == set(details)
    for side in SIDES:
        assert jaws[side].volume() == pytest.approx(boss3d["jaw"][side].volume(), rel=1e-9)
        assert details[side]["sweep"].side == side


# ------------------------------------------------------------------------------------------ curved mesh parts
@pytest.fixture(scope="module")
def curved(tmp_path_factory):
    """A mesh part with curved faces (tests/curved_parts.py): 1,154 triangles on 363 vertex y-levels."""
    from curved_parts import write_curved_part

    toml = write_curved_part(tmp_path_factory.mktemp("curved"), 48)
    part = jawgen.load_part(toml)
    design = jawgen.design(part)
    V, F = s3.canonical_mesh(s3.planar_mesh(part), design.best.traj.geometry)
    return {"toml": toml, "part": part, "design": design, "V": V, "F": F}


def _assert_covered(prisms, pts):
    """Every point lies in a prism whose closed y-range holds it (a point on a cut may be in either one)."""
    covered = np.zeros(len(pts), dtype=bool)
    for p in prisms:
        sel = (pts[:, 1] >= p.y0 - 1e-9) & (pts[:, 1] <= p.y1 + 1e-9)
        covered[sel] |= shapely.contains_xy(Polygon(p.polygon).buffer(1e-7), pts[sel, 0], pts[sel, 2])
    assert covered.all(), pts[~covered][:5]


def _surface_points(V, F, n, seed=3):
    """n random points on the mesh's triangles (mm), and its vertices."""
    rng = np.random.default_rng(seed)
    tri = V[F[rng.integers(0, len(F), n)]]
    w = rng.dirichlet(np.ones(3), size=n)
    return np.vstack([np.einsum("ij,ijk->ik", w, tri), V])


def test_mesh_prisms_of_a_curved_part_contain_it_and_bound_their_overcut(curved):
    V, F = curved["V"], curved["F"]
    assert len(np.unique(np.round(V[:, 1], 6))) > 300  # the trait: hundreds of vertex y-levels
    prisms = s3.mesh_prisms(V, F)
    assert 2 <= len(prisms) <= s3.MAX_PRISMS and all(p.kind == "prism" for p in prisms)
    assert prisms[0].y0 == pytest.approx(V[:, 1].min()) and prisms[-1].y1 == pytest.approx(V[:, 1].max())
    assert all(a.y1 == b.y0 for a, b in zip(prisms[:-1], prisms[1:], strict=True))
    # containment: every surface point lies in the prism over its y (the jaws' clearance rests on this)
    _assert_covered(prisms, _surface_points(V, F, 20000))
    # the overcut bound: at any y of a band, the prism is within cover_error of the hull of the section there
    solid = s3._manifold(V, F)
    worst = 0.0
    for p in prisms:
        for y in np.linspace(p.y0, p.y1, 9)[1:-1]:
            section = slice_xz(solid, float(y)).convex_hull
            gap = float(np.max(shapely.distance(shapely.points(p.polygon), section)))
            assert gap <= p.cover_error + 1e-6, (p.y0, p.y1, y, gap, p.cover_error)
            worst = max(worst, gap)
    assert worst > 0.1  # a sphere in 12 prisms does overcut: the check is not vacuous


def test_mesh_prisms_split_a_taper_to_the_cover_tolerance(boss):
    V, F, solid = _taper(boss, 0.7)
    prisms = s3.mesh_prisms(V, F, cover_tol=0.5, max_prisms=40)
    assert prisms[0].cover_error == 0.0 and (prisms[0].y0, prisms[0].y1) == pytest.approx((-6.0, 0.0))
    steps = prisms[1:]
    assert 2 <= len(steps) and max(p.cover_error for p in steps) <= 0.5 + 1e-9
    for p in steps:
        for y in (p.y0 + 1e-6, 0.5 * (p.y0 + p.y1), p.y1 - 1e-6):
            gap = float(np.max(shapely.distance(shapely.points(p.polygon), slice_xz(solid, y))))
            assert gap <= p.cover_error + 1e-6
    # a budget of 3 prisms: the least error that fits, still a true bound, and larger
    tight = s3.mesh_prisms(V, F, cover_tol=0.5, max_prisms=3)
    assert len(tight) == 3 and max(p.cover_error for p in tight) > 0.5
    for p in tight[1:]:
        gap = float(np.max(shapely.distance(shapely.points(p.polygon), slice_xz(solid, p.y1 - 1e-6))))
        assert gap <= p.cover_error + 1e-6


def test_mesh_prisms_thin_many_levels_into_cells_and_still_contain_the_part(curved):
    V, F = curved["V"], curved["F"]
    prisms = s3.mesh_prisms(V, F, max_cells=64)  # 363 levels grouped into 64 cells
    assert len(prisms) <= s3.MAX_PRISMS
    _assert_covered(prisms, _surface_points(V, F, 20000, seed=5))


@pytest.mark.slow
def test_curved_part_3d_jaws_end_to_end(curved, tmp_path):
    """`jawgen design --sweep 3d` on a curved mesh part: the jaws pass every check, among them the 3D
    clearance;
    -q keeps standard error free of the progress bar."""
    from conftest import run_cli

    out = tmp_path / "curved"
    r = run_cli("design", curved["toml"], "-o", out, "--no-report", "--sweep", "3d", "--no-robustness", "-q")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "[" not in r.stderr
    doc = json.loads((out / "checks.json").read_text())
    assert doc["ok"]
    c3 = [c for c in doc["checks"] if c["name"] == "body_clearance_3d"]
    assert len(c3) == 2 and all(c["ok"] and c["value"] >= 0.3 - 1e-3 for c in c3)


@pytest.mark.slow
def test_curved_part_with_thousands_of_levels_gets_checked_3d_jaws(tmp_path):
    """6,200 triangles on ~2,500 vertex y-levels (the traits of the user's STL of issue 15): both 3D jaws are
    built and pass the 3D clearance check, with the progress callback reaching its total."""
    from curved_parts import write_curved_part

    part = jawgen.load_part(write_curved_part(tmp_path, 128))
    design = jawgen.design(part)
    calls = []
    built = jaws.build_and_check(design, tmp_path, styles=("swept",), sweep="3d",
                                  progress=lambda done, total, label: calls.append((done, total, label)))
    assert built.checks.ok, built.failures
    assert calls and calls[-1][0] == calls[-1][1] and "left jaw" in calls[-1][2]
    assert [d for d, _, _ in calls] == sorted(d for d, _, _ in calls)
    c3 = [c for c in built.checks.checks if c.name == "body_clearance_3d"]
    assert len(c3) == 2 and all(c.ok for c in c3)
