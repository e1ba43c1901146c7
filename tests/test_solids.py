"""Tests for jawgen.cad.solids: extrusion along Y, the mounting base and holes, conversion to trimesh."""

import dataclasses
import math

import manifold3d
import numpy as np
import pytest
from shapely.geometry import Polygon, box

from jawgen.cad.profiles import GripperSpec, swept_profile, synthetic_inputs, tips_profile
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
    assert bb[0] == pytest.approx(prof.bbox[0], abs=SIMPLIFY_TOL) and bb[3] == pytest.approx(prof.bbox[2], abs=SIMPLIFY_TOL)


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
    for prof, inputs, solid in jaws.values():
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
