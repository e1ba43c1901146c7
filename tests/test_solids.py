"""Tests for jawgen.cad.solids: extrusion along Y, the mounting base and holes, conversion to trimesh, and the
direct (stepped) jaw mesh against the boolean construction."""

import dataclasses
import math
from pathlib import Path

import manifold3d
import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon, box

from jawgen.cad import solids as _solids
from jawgen.cad.profiles import GripperSpec, MountHole, swept_profile, synthetic_inputs, tips_profile
from jawgen.cad.solids import circle_segments, extrude_xz, jaw_solid, mirror_x, part_solid, to_trimesh

SQUARE = [[0, 0], [20, 0], [20, 20], [0, 20]]
TD = math.radians(30)


def inputs_for(side, thickness=6.0, gripper=None):
    tips = ([("A", 18.0, 1.0, 0.0), ("B", 14.0, 1.0, TD)] if side == "right"
            else [("A_prime", 3.0, 1.0, 0.0), ("B_prime", 15.0, 1.0, TD)])
    return synthetic_inputs(SQUARE, TD, tips, side=side, n_poses=61, thickness=thickness, gripper=gripper)


@pytest.fixture(scope="module")
def jaws():
    out = {}
    for side in ("right", "left"):
        inputs = inputs_for(side)
        for make in (tips_profile, swept_profile):
            prof = make(inputs)
            out[(side, prof.style)] = (prof, inputs, jaw_solid(prof, inputs))
    return out


def probe(solid, point, size=0.05):
    """Volume of solid inside a small cube centred at point: > 0 means material there."""
    cube = manifold3d.Manifold.cube([size] * 3, True).translate(list(point))
    return (solid ^ cube).volume()


def cylinder_area(radius):
    n = circle_segments(radius)
    return 0.5 * n * radius**2 * math.sin(2 * math.pi / n)


def test_extrude_xz_maps_section_to_xz_centred_on_y():
    solid = extrude_xz(box(1, 2, 4, 7), 6.0)
    assert solid.bounding_box() == pytest.approx((1, -3, 2, 4, 3, 7))
    assert solid.volume() == pytest.approx(3 * 5 * 6)
    # a clockwise polygon is re-oriented (a clockwise CrossSection would be empty)
    cw = Polygon([(0, 0), (0, 1), (1, 1), (1, 0)])
    assert extrude_xz(cw, 2.0).volume() == pytest.approx(2.0)
    with pytest.raises(ValueError, match="width"):
        extrude_xz(cw, 0.0)


def test_profile_with_hole_extrudes_hollow():
    ring = box(0, 0, 10, 10).difference(box(3, 3, 7, 7))
    solid = extrude_xz(ring, 1.0)
    assert solid.volume() == pytest.approx(100 - 16)
    assert solid.genus() == 1


def test_circle_segments_bound_the_chord_error():
    for r in (0.2, 1.7, 3.25, 20.0):
        n = circle_segments(r)
        assert n % 4 == 0 and n >= 32
        assert r * (1 - math.cos(math.pi / n)) <= 1e-3 + 1e-15


@pytest.mark.parametrize("key", [("right", "tips"), ("right", "swept"), ("left", "tips"), ("left", "swept")])
def test_jaw_solid_is_a_clean_solid_of_the_expected_volume(jaws, key):
    prof, inputs, solid = jaws[key]
    assert solid.status() == manifold3d.Error.NoError
    assert solid.genus() == len(prof.holes)  # one through hole each, nothing else
    width = inputs.thickness + 2 * inputs.spec.finger_margin
    assert prof.width == pytest.approx(width)
    # volume: profile area x width, minus the bolt holes and counterbores (as polygons), plus a base
    # thickening when the finger is thinner than the base
    wb = prof.base_width
    expected = prof.polygon.area * width
    if wb > width:
        x0, z0, x1, z1 = prof.mount
        expected += (x1 - x0) * (z1 - z0) * (wb - width)
    for hole in prof.holes:
        expected -= cylinder_area(hole.diameter / 2) * (wb - hole.cbore_depth)
        expected -= cylinder_area(hole.cbore_diameter / 2) * hole.cbore_depth
    # jaw_solid simplifies by SIMPLIFY_TOL (surfaces move < 1e-4 mm): the volume may change by at most
    # surface area x tolerance
    from jawgen.cad.solids import SIMPLIFY_TOL
    assert solid.volume() == pytest.approx(expected, abs=solid.surface_area() * SIMPLIFY_TOL)
    # y extent: centred on the part's mid-plane
    bb = solid.bounding_box()
    assert bb[1] == pytest.approx(-max(width, wb) / 2) and bb[4] == pytest.approx(max(width, wb) / 2)
    assert bb[0] == pytest.approx(prof.bbox[0], abs=SIMPLIFY_TOL) and bb[3] == pytest.approx(
        prof.bbox[2], abs=SIMPLIFY_TOL
    )


def test_holes_and_counterbores_are_where_the_profile_says(jaws):
    prof, inputs, solid = jaws[("right", "swept")]
    wb = prof.base_width
    for hole in prof.holes:
        x, z = hole.centre
        assert probe(solid, (x, 0.0, z)) == 0  # bolt hole through
        ring = hole.diameter / 2 + 0.3
        assert probe(solid, (x + ring, wb / 2 - 0.5, z)) > 0  # material beside the hole at the +Y face
        # counterbore on the -Y face: empty within its diameter and depth, material right after it
        cb = hole.cbore_diameter / 2 - 0.3
        assert probe(solid, (x + cb, -wb / 2 + hole.cbore_depth - 0.2, z)) == 0
        assert probe(solid, (x + cb, -wb / 2 + hole.cbore_depth + 0.2, z)) > 0


def test_thin_part_gets_a_thickened_base():
    gripper = GripperSpec(finger_margin=0.5)
    inputs = inputs_for("right", thickness=1.0, gripper=gripper)
    prof = tips_profile(inputs)
    assert prof.width == pytest.approx(2.0) and prof.base_width == pytest.approx(gripper.mount_base_thickness)
    solid = jaw_solid(prof, inputs)
    assert solid.status() == manifold3d.Error.NoError
    # the base is 8 mm thick along Y (between the holes), the finger below it only 2 mm
    between = (prof.holes[0].centre + prof.holes[1].centre) / 2
    assert probe(solid, (between[0], 2.5, between[1])) > 0
    assert probe(solid, (between[0], -2.5, between[1])) > 0
    assert probe(solid, (prof.teeth[1].centre[0] + 2.0, 2.5, prof.teeth[1].centre[1])) == 0
    assert probe(solid, (prof.teeth[1].centre[0] + 2.0, 0.5, prof.teeth[1].centre[1])) > 0


def test_jaw_solid_rejects_non_profiles(jaws):
    _, inputs, _ = jaws[("right", "tips")]
    with pytest.raises(ValueError, match="profile"):
        jaw_solid(box(0, 0, 1, 1), inputs)


def test_to_trimesh_float64_watertight(jaws):
    for _prof, _inputs, solid in jaws.values():
        mesh = to_trimesh(solid)
        assert mesh.vertices.dtype == np.float64
        assert len(mesh.faces) == solid.num_tri()
        assert mesh.is_watertight and mesh.is_winding_consistent
        assert mesh.volume == pytest.approx(solid.volume(), rel=1e-9)


def test_part_solid_extrudes_pose():
    tri = Polygon([(0, 0), (4, 0), (0, 3)])
    solid = part_solid(tri, 2.0)
    assert solid.volume() == pytest.approx(12.0)
    assert solid.bounding_box()[1] == pytest.approx(-1.0)


def test_mirror_jaws_have_equal_volume():
    right = inputs_for("right")
    from jawgen.cad.profiles import mirror_inputs

    left = mirror_inputs(right)
    a = jaw_solid(swept_profile(right), right)
    b = jaw_solid(swept_profile(left), left)
    assert a.volume() == pytest.approx(b.volume(), rel=1e-9)
    assert dataclasses.replace(right).side == "right"


def test_mirror_x_solid(jaws):
    _, _, solid = jaws[("right", "swept")]
    flipped = mirror_x(solid)
    assert flipped.status() == manifold3d.Error.NoError
    assert flipped.volume() == pytest.approx(solid.volume(), rel=1e-12)
    a, b = solid.bounding_box(), flipped.bounding_box()
    assert b[0] == pytest.approx(-a[3]) and b[3] == pytest.approx(-a[0])
    assert to_trimesh(flipped).is_watertight


# ------------------------------------------------------------------ the direct (stepped) mesh vs the booleans
PARTS = Path(__file__).resolve().parents[1] / "parts"


@pytest.fixture(scope="module")
def part_jaws():
    """{(part, side, style): (profile, inputs)} of the shipped parts' designs (triangle: a thickened base)."""
    from jawgen.cad.build import jaw_inputs
    from jawgen.grasp.search import design
    from jawgen.part import load_part

    out = {}
    for name in ("videotape-lever", "hexagon", "trapezoid", "triangle"):
        inputs = jaw_inputs(design(load_part(PARTS / f"{name}.toml")))
        for side in ("right", "left"):
            for make in (tips_profile, swept_profile):
                prof = make(inputs[side])
                out[(name, side, prof.style)] = (prof, inputs[side])
    return out


def random_jaws(seed, count):
    """(label, profile, inputs) of `count` random convex parts (seeded), both styles, both sides at random."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < 2 * count:
        k = int(rng.integers(3, 8))
        ang = np.sort(rng.uniform(0, 2 * np.pi, k))
        pts = np.column_stack([np.cos(ang), np.sin(ang)]) * rng.uniform(8, 60) * rng.uniform(0.5, 1, (k, 1))
        c = np.asarray(Polygon(pts).convex_hull.exterior.coords)[:-1]
        c = c - [c[np.argmin(c[:, 1]), 0], c[:, 1].min()]  # resting on its lowest vertex at the origin
        td, h = rng.uniform(0.2, 0.8), c[:, 1].max()
        side = "right" if rng.random() < 0.5 else "left"
        tips = ([("A", 0.7 * h, 1.0, 0.0), ("B", 0.4 * h, 1.0, td)] if side == "right"
                else [("A_prime", 0.2 * h, 1.0, 0.0), ("B_prime", 0.6 * h, 1.0, td)])
        try:
            inputs = synthetic_inputs(
                c, td, tips, side=side, n_poses=41, thickness=float(rng.uniform(6.5, 12.0))
            )
            made = [(f"seed {seed} #{len(out) // 2} {side} {make.__name__}", make(inputs), inputs)
                    for make in (tips_profile, swept_profile)]
        except ValueError:  # no tip contact or a detached tooth: not a jaw
            continue
        out += made
    return out


def stl_watertight(solid):
    import io

    import trimesh

    from jawgen.cad.export import stl_bytes

    return trimesh.load(io.BytesIO(stl_bytes(solid)), file_type="stl").is_watertight


def assert_same_as_booleans(prof, label=""):
    """The direct mesh exists, is a clean solid and is the boolean construction (unsimplified) up to
    triangulation."""
    direct = _solids._stepped_mesh(prof)
    assert direct is not None, f"{label}: the direct mesh was not built"
    assert direct.status() == manifold3d.Error.NoError
    ref = _solids._boolean_solid(prof, simplify=False)
    assert direct.volume() == pytest.approx(ref.volume(), rel=1e-7), label
    assert direct.bounding_box() == pytest.approx(ref.bounding_box(), abs=1e-6), label
    assert direct.genus() == ref.genus() == len(prof.holes) + len(prof.polygon.interiors), label
    # and the jaw_solid of before (booleans, simplified): within its simplification
    simplified = _solids._boolean_solid(prof)
    assert direct.volume() == pytest.approx(
        simplified.volume(), abs=direct.surface_area() * _solids.SIMPLIFY_TOL
    )
    mesh = to_trimesh(direct)
    assert mesh.is_watertight and mesh.is_winding_consistent and mesh.body_count == 1, label
    assert mesh.volume == pytest.approx(direct.volume(), rel=1e-9)  # positive: the faces point outward
    assert stl_watertight(direct), f"{label}: the float32 STL does not read back watertight"
    return direct


def test_direct_mesh_equals_the_booleans_on_shipped_parts(part_jaws):
    direct = 0
    for (name, side, style), (prof, inputs) in part_jaws.items():
        if prof.base_width > prof.width:
            continue
        solid = assert_same_as_booleans(prof, f"{name} {side} {style}")
        assert jaw_solid(prof, inputs).num_tri() == solid.num_tri()  # jaw_solid takes the direct path
        direct += 1
    assert direct >= 12 and all(p.base_width <= p.width for (n, _, _), (p, _) in part_jaws.items()
                                if n == "videotape-lever")


@pytest.mark.parametrize("seed", [3, 11])
def test_direct_mesh_equals_the_booleans_on_random_parts(seed):
    for label, prof, inputs in random_jaws(seed, 2):
        assert prof.base_width <= prof.width  # parts >= 6.5 mm thick: no thickened base
        solid = assert_same_as_booleans(prof, label)
        if not prof.carried:
            assert jaw_solid(prof, inputs).num_tri() == solid.num_tri()
            continue
        # a tooth the sweep cuts off: its island and the web that carries it are added to the slab (one body)
        full = jaw_solid(prof, inputs)
        mesh = to_trimesh(full)
        assert mesh.is_watertight and mesh.body_count == 1 and stl_watertight(full), label
        extra = sum(p.area for p in prof.carried) * prof.width + prof.web.area * prof.web_thickness
        assert full.volume() == pytest.approx(solid.volume() + extra, rel=1e-3), label
        y0, y1 = _solids.web_y_range(prof)
        box_ = full.bounding_box()
        assert box_[1] == pytest.approx(min(y0, -prof.width / 2)) and box_[4] == pytest.approx(
            max(y1, prof.width / 2)
        )


def test_thickened_base_takes_the_booleans(part_jaws):
    # the triangle is 5 mm thick: its fingers (7 mm) are thinner than the 8 mm mount base
    for side in ("right", "left"):
        for style in ("tips", "swept"):
            prof, inputs = part_jaws[("triangle", side, style)]
            assert prof.base_width > prof.width
            solid = jaw_solid(prof, inputs)
            ref = _solids._boolean_solid(prof)
            assert solid.volume() == ref.volume() and solid.num_tri() == ref.num_tri()
            assert solid.status() == manifold3d.Error.NoError and solid.genus() == len(prof.holes)
            assert solid.bounding_box()[4] == pytest.approx(prof.base_width / 2)
            assert stl_watertight(solid)


def test_counterbore_crossing_the_profile_falls_back_to_booleans(jaws):
    prof, inputs, _ = jaws[("right", "tips")]
    hole = prof.holes[0]
    # move the first hole up until its counterbore pokes out of the mount strip's top face
    top = prof.polygon.bounds[3]
    moved = MountHole(np.array([hole.centre[0], top - hole.cbore_diameter / 4]), hole.diameter,
                      hole.cbore_diameter, hole.cbore_depth)
    bad = dataclasses.replace(prof, holes=(moved,) + prof.holes[1:])
    assert _solids._stepped_mesh(bad) is None
    solid = jaw_solid(bad, inputs)
    assert solid.status() == manifold3d.Error.NoError
    assert solid.volume() == _solids._boolean_solid(bad).volume()
    # the material: the profile minus the bolts through the width, minus the counterbores (where they cut the
    # profile) over their depth
    bolts = [_solids._circle(h.centre, h.diameter / 2) for h in bad.holes]
    expected = bad.polygon.difference(shapely.union_all(bolts)).area * bad.width
    for h, bolt in zip(bad.holes, bolts, strict=True):
        expected -= (
            bad.polygon.intersection(_solids._circle(h.centre, h.cbore_diameter / 2)).difference(bolt).area
            * h.cbore_depth
        )
    assert solid.volume() == pytest.approx(expected, abs=solid.surface_area() * _solids.SIMPLIFY_TOL)
    # two counterbores overlapping: no direct mesh either
    twin = MountHole(
        prof.holes[1].centre + [hole.cbore_diameter / 2, 0.0],
        hole.diameter,
        hole.cbore_diameter,
        hole.cbore_depth,
    )
    assert _solids._stepped_mesh(dataclasses.replace(prof, holes=(prof.holes[1], twin))) is None


def test_near_duplicate_vertices_are_merged_for_float32(jaws):
    prof, inputs, _ = jaws[("right", "swept")]
    ring = np.asarray(prof.polygon.exterior.coords)[:-1]
    # a vertex 1e-7 mm after vertex 5, along its edge: float32 (an STL) would merge the two
    k = 5
    extra = ring[k] + 1e-7 * (ring[k + 1] - ring[k]) / np.linalg.norm(ring[k + 1] - ring[k])
    doubled = np.insert(ring, k + 1, extra, axis=0)
    assert not _solids._float32_distinct(doubled)
    bad = dataclasses.replace(prof, polygon=Polygon(doubled))
    solid = assert_same_as_booleans(bad, "doubled vertex")
    assert solid.num_tri() == _solids._stepped_mesh(prof).num_tri()  # the extra vertex is gone


def test_profile_with_an_interior_ring(jaws):
    prof, inputs, _ = jaws[("right", "swept")]
    x0, z0, x1, z1 = prof.block
    below = prof.holes[0].centre[1] - prof.holes[0].cbore_diameter
    window = box(x1 - 3.0, below - 2.0, x1 - 1.5, below - 1.0)
    assert prof.polygon.contains(window.buffer(0.2))
    holed = dataclasses.replace(prof, polygon=prof.polygon.difference(window))
    solid = assert_same_as_booleans(holed, "window")
    assert solid.genus() == 3
    assert solid.volume() == pytest.approx(
        jaw_solid(prof, inputs).volume() - window.area * prof.width, rel=1e-9
    )


def test_profile_without_holes_is_an_extrusion(jaws):
    prof, inputs, _ = jaws[("left", "tips")]
    plain = dataclasses.replace(prof, holes=())
    solid = jaw_solid(plain, inputs)
    assert solid.status() == manifold3d.Error.NoError and solid.genus() == 0
    assert solid.volume() == pytest.approx(extrude_xz(prof.polygon, prof.width).volume(), rel=1e-9)
    assert solid.num_tri() == _solids._stepped_mesh(plain).num_tri()


@pytest.mark.parametrize("gap, roll", [(0.5, 0), (1e-3, 0), (0.5, 64)])
def test_ring_between_tiles_the_annulus(gap, roll, monkeypatch):
    calls = []
    real = manifold3d.triangulate
    monkeypatch.setattr(manifold3d, "triangulate", lambda *a, **k: calls.append(1) or real(*a, **k))
    centre = np.array([2.0, -1.0])
    inner = np.roll(_solids._circle_xz(centre, 3.25), roll, axis=0)  # rolled: vertex 0 is not at angle 0
    n = _solids._SPLIT_SEGMENTS
    radius = (3.25 + gap) / math.cos(math.pi / n)
    a = np.pi * (2 * np.arange(n) + 1) / n
    outer = centre + radius * np.column_stack([np.cos(a), np.sin(a)])
    tri = _solids._ring_between(outer, np.pi / n, inner, 0.0)
    pts = np.vstack([outer, inner])
    p, q, r = pts[tri[:, 0]], pts[tri[:, 1]], pts[tri[:, 2]]
    area = 0.5 * ((q[:, 0] - p[:, 0]) * (r[:, 1] - p[:, 1]) - (q[:, 1] - p[:, 1]) * (r[:, 0] - p[:, 0]))
    assert (area > 0).all() and len(tri) == len(pts)
    assert area.sum() == pytest.approx(Polygon(outer).area - Polygon(inner).area, rel=1e-12)
    # concentric rings as documented are zipped, however close; a wrong start angle is caught and ear-clipped
    assert bool(calls) == (roll != 0)
