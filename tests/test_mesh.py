"""Tests for jawgen.mesh: loading, mass properties, exact stable poses, landing probabilities, the planar
problem, and the shipped mesh parts (parts/make_mesh_parts.py)."""

from __future__ import annotations

import importlib.util
import math
import os
from pathlib import Path

import manifold3d
import numpy as np
import pytest
import shapely
import tomllib
import trimesh
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull
from scipy.spatial.transform import Rotation

from jawgen.mesh import (
    adjacent_poses,
    hull_tolerance,
    load_mesh,
    mass_properties,
    merge_hull_triangles,
    planar_problem,
    posed_mesh,
    stable_poses,
)

ROOT = Path(__file__).resolve().parents[1]
PARTS = ROOT / "parts"
# JAWGEN_HYPOTHESIS_EXAMPLES raises the example count for a local fuzz run
HYPOTHESIS = settings(deadline=None, max_examples=int(os.environ.get("JAWGEN_HYPOTHESIS_EXAMPLES", 40)),
                      suppress_health_check=[HealthCheck.too_slow])


# ------------------------------------------------------------------------------------------------------------
# fixtures and independent reference implementations


def prism(polygon_xy, length: float) -> trimesh.Trimesh:
    """The polygon (in XY) extruded along +Z by `length`."""
    return trimesh.creation.extrude_polygon(shapely.Polygon(polygon_xy), length)


def triangular_prism(length: float = 20.0) -> trimesh.Trimesh:
    return prism([(0, 0), (10, 0), (5, 5 * np.sqrt(3))], length)


def brute_force_facets(vertices: np.ndarray, com: np.ndarray, tol: float):
    """Independent reference: each hull plane's vertex set, its polygon (shapely), and the COM-projection
    test.

    Returns dicts with the outward normal, polygon area, `stable` (shapely strict containment of the projected
    COM) and `margin` (distance of the projected COM from the polygon boundary)."""
    hull = ConvexHull(vertices)
    facets, seen = [], set()
    for equation in hull.equations:
        normal, offset = equation[:3], -equation[3]
        on_plane = np.flatnonzero(np.abs(vertices @ normal - offset) <= tol)
        key = frozenset(on_plane.tolist())
        if key in seen:
            continue
        seen.add(key)
        pts = vertices[on_plane]
        centre = pts.mean(axis=0)
        # in-plane coordinates from the SVD of the facet points (a basis built differently from the module's)
        _, _, vt = np.linalg.svd(pts - centre)
        basis = vt[:2]
        polygon = shapely.convex_hull(shapely.multipoints((pts - centre) @ basis.T))
        projected = com - (com @ normal - offset) * normal
        point = shapely.Point(*((projected - centre) @ basis.T))
        facets.append({"normal": normal, "area": polygon.area, "stable": polygon.contains(point),
                       "margin": polygon.exterior.distance(point)})
    return facets


def monte_carlo_shares(vertices: np.ndarray, com: np.ndarray, normals: np.ndarray, n: int = 200_000):
    """Fraction of uniformly random directions from `com` whose ray leaves the hull through each facet."""
    rng = np.random.default_rng(12345)
    directions = rng.normal(size=(n, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    offsets = (vertices @ normals.T).max(axis=0) - normals @ com
    speed = directions @ normals.T
    with np.errstate(divide="ignore"):
        distance = np.where(speed > 0, offsets / speed, np.inf)
    return np.bincount(np.argmin(distance, axis=1), minlength=len(normals)) / n


def match(poses, normal) -> int:
    """Index of the pose whose normal equals `normal`."""
    dots = np.array([p.normal @ normal for p in poses])
    assert dots.max() > 1 - 1e-9, f"no facet with normal {normal}"
    return int(np.argmax(dots))


def check_against_brute_force(mesh: trimesh.Trimesh, com: np.ndarray):
    poses = stable_poses(mesh, com)
    tol = hull_tolerance(mesh.vertices)
    reference = brute_force_facets(np.asarray(mesh.vertices), com, tol)
    assert len(poses) == len(reference)
    for facet in reference:
        pose = poses[match(poses, facet["normal"])]
        assert pose.area == pytest.approx(facet["area"], rel=1e-9, abs=1e-9)
        if facet["margin"] > 100 * tol:  # decide only where the reference is clear-cut
            assert pose.stable == facet["stable"]
    return poses


def random_convex_mesh(seed: int, count: int) -> trimesh.Trimesh:
    points = np.random.default_rng(seed).uniform(-10, 10, size=(count, 3))
    return trimesh.convex.convex_hull(points)


def reference_merge_hull_triangles(normals, triangle_points, across_edge, area, tol, flatness_deg=0.0):
    """Oracle for merge_hull_triangles: the numpy region-growing loop jawgen.mesh ran before (issue 16.5),
    verbatim: largest triangles first, a neighbour joins when its normal makes a positive dot with the
    seed's and its corners lie within tol of the seed's plane, or its normal lies within flatness_deg of the
    seed's."""
    cos_flat = math.cos(math.radians(flatness_deg)) if flatness_deg > 0 else 2.0
    tri_normals = np.asarray(normals, dtype=np.float64)
    triangle_facet = np.full(len(tri_normals), -1)
    across = np.asarray(across_edge).tolist()
    tri_list = np.asarray(triangle_points, dtype=np.float64).tolist()
    n_facets = 0
    for seed in np.argsort(-np.asarray(area), kind="stable").tolist():
        if triangle_facet[seed] >= 0:
            continue
        nx, ny, nz = tri_normals[seed].tolist()
        d = nx * tri_list[seed][0][0] + ny * tri_list[seed][0][1] + nz * tri_list[seed][0][2]
        triangle_facet[seed] = n_facets
        stack = [seed]
        while stack:
            for other in across[stack.pop()]:
                if triangle_facet[other] >= 0 or tri_normals[other] @ tri_normals[seed] <= 0.0:
                    continue
                if tri_normals[other] @ tri_normals[seed] >= cos_flat or all(
                        abs(nx * x + ny * y + nz * z - d) <= tol for x, y, z in tri_list[other]):
                    triangle_facet[other] = n_facets
                    stack.append(other)
        n_facets += 1
    return triangle_facet


def hull_triangle_inputs(vertices):
    """(normals, triangle_points, across_edge, area, tol) of the convex hull of (n, 3) vertices, as
    jawgen.mesh's merged facets build them from qhull."""
    vertices = np.asarray(vertices, dtype=np.float64)
    hull = ConvexHull(vertices)
    pts = vertices[hull.simplices]
    area = 0.5 * np.linalg.norm(np.cross(pts[:, 1] - pts[:, 0], pts[:, 2] - pts[:, 0]), axis=1)
    return hull.equations[:, :3], pts, hull.neighbors, area, hull_tolerance(vertices)


def curved_meshes():
    """Curved parts as CAD exports tessellate them (cylinders, capsules, spheres, a slot), some moved off the
    axes and jittered by ~tol so the coplanarity test chains across neighbours."""
    rng = np.random.default_rng(16)
    slot = trimesh.creation.extrude_polygon(shapely.Point(0, 0).buffer(10, 64).union(
        shapely.Point(30, 0).buffer(10, 64)).convex_hull, 12.0)
    meshes = {"cylinder": trimesh.creation.cylinder(radius=10, height=30, sections=300),
              "capsule": trimesh.creation.capsule(radius=10, height=30, count=[40, 24]),
              "sphere": trimesh.creation.icosphere(subdivisions=3, radius=15), "slot": slot}
    for name in list(meshes):
        moved = meshes[name].copy()
        moved.apply_transform(trimesh.transformations.random_rotation_matrix(rng.random(3)))
        moved.vertices += rng.normal(scale=3e-5, size=moved.vertices.shape)   # ~ tol (1e-6 x ~40 mm)
        meshes[name + "-moved"] = moved
    return meshes


@pytest.mark.parametrize("flatness", [0.0, 0.25, 1.0, 5.0])
def test_merge_hull_triangles_matches_the_reference_loop(flatness):
    meshes = curved_meshes()
    meshes.update({f"random{seed}": random_convex_mesh(seed, 60) for seed in range(6)})
    # many nearly coplanar points: box faces sampled and pushed off their planes by up to ~tol
    rng = np.random.default_rng(5)
    half = np.array([10.0, 15.0, 20.0])
    box = rng.uniform(-half, half, (400, 3))
    box[np.arange(400), rng.integers(0, 3, 400)] *= 0    # a face of each point: that coordinate at ±half
    box += np.where(box == 0, rng.choice([-1.0, 1.0], box.shape) * half, 0.0)
    meshes["noisy-box"] = trimesh.Trimesh(box + rng.uniform(-6e-5, 6e-5, box.shape))
    merged_any = False
    for name, mesh in meshes.items():
        inputs = hull_triangle_inputs(mesh.vertices)
        expected = reference_merge_hull_triangles(*inputs, flatness_deg=flatness)
        labels = merge_hull_triangles(*inputs, flatness_deg=flatness)
        np.testing.assert_array_equal(labels, expected, err_msg=name)
        merged_any |= labels.max() + 1 < len(labels)
    assert merged_any   # the comparison saw facets of several triangles


def test_heights_of_curved_meshes_are_the_support_values():
    for name, mesh in curved_meshes().items():
        com = mass_properties(mesh).com
        poses = stable_poses(mesh, com)
        normals = np.array([p.normal for p in poses])
        support = (np.asarray(mesh.vertices) @ normals.T).max(axis=0)
        np.testing.assert_allclose([p.height for p in poses], support - normals @ com, rtol=0, atol=1e-12,
                                   err_msg=name)


# ------------------------------------------------------------------------------------------------------------
# stable poses


def test_box_poses_merge_coplanar_triangles_and_match_analytic_solid_angles():
    size = np.array([10.0, 20.0, 30.0])
    box = trimesh.creation.box(size).subdivide()  # 8 coplanar triangles and mid-edge vertices on every face
    poses = check_against_brute_force(box, np.zeros(3))
    assert len(poses) == 6
    assert all(p.stable and len(p.facet_vertices) == 4 for p in poses)
    for pose in poses:
        axis = int(np.argmax(np.abs(pose.normal)))
        a, b = np.delete(size, axis)
        d = size[axis] / 2
        # solid angle of an a x b rectangle seen from distance d above its centre
        omega = 4 * np.arctan(a * b / (2 * d * np.sqrt(4 * d**2 + a**2 + b**2)))
        assert pose.solid_angle == pytest.approx(omega, rel=1e-12)
        assert pose.probability == pytest.approx(omega / (4 * np.pi), rel=1e-12)
        assert pose.height == pytest.approx(d)
        assert pose.area == pytest.approx(a * b)


def test_cube_probabilities_are_one_sixth():
    poses = stable_poses(trimesh.creation.box([7.0, 7.0, 7.0]), np.zeros(3))
    assert [p.stable for p in poses] == [True] * 6
    np.testing.assert_allclose([p.probability for p in poses], 1 / 6, rtol=1e-12)
    assert sum(p.probability for p in poses) == pytest.approx(1.0, abs=1e-12)


def test_triangular_prism_poses_angles_and_trimesh_cross_check():
    mesh = triangular_prism(20.0)
    poses = check_against_brute_force(mesh, mesh.center_mass)
    assert len(poses) == 5 and all(p.stable for p in poses)
    assert sorted(len(p.facet_vertices) for p in poses) == [3, 3, 4, 4, 4]
    angles = sorted(round(pair["angle_deg"], 9) for pair in adjacent_poses(mesh, mesh.center_mass, poses))
    # rolling a triangular prism across a long edge turns it 120 deg
    assert angles == [90.0] * 6 + [120.0] * 3
    # trimesh's (sampling) poses, with no COM noise, agree where every facet is stable
    transforms, probabilities = trimesh.poses.compute_stable_poses(mesh, center_mass=mesh.center_mass,
                                                                  n_samples=1, threshold=0.0)
    for transform, probability in zip(transforms, probabilities, strict=True):
        normal = np.linalg.inv(transform)[:3, :3] @ [0.0, 0.0, -1.0]
        assert poses[match(poses, normal)].probability == pytest.approx(probability, abs=1e-9)


@HYPOTHESIS
@given(seed=st.integers(0, 2**32 - 1), count=st.integers(5, 30), blend=st.floats(0.0, 0.9))
def test_random_polyhedron_poses_match_brute_force(seed, count, blend):
    mesh = random_convex_mesh(seed, count)
    assume(mesh.volume > 50.0)
    # a COM anywhere inside, not only the centroid: blend towards a random vertex
    vertex = mesh.vertices[seed % len(mesh.vertices)]
    com = (1 - blend) * mesh.center_mass + blend * vertex
    poses = check_against_brute_force(mesh, com)
    stable = [p for p in poses if p.stable]
    assert stable, "every convex solid has a stable facet"
    assert sum(p.probability for p in stable) == pytest.approx(1.0, abs=1e-12)
    assert all(p.probability == 0.0 for p in poses if not p.stable)
    for pose in poses:
        # heights: support value minus COM offset; rolling always goes to a lower COM and ends on a stable
        # facet
        assert pose.height == pytest.approx((mesh.vertices @ pose.normal).max() - pose.normal @ com)
        if not pose.stable:
            assert pose.rolls_onto == pose.neighbours[pose.exit_edge]
            assert poses[pose.rolls_onto].height < pose.height
        # the table-frame transform puts the facet on z = 0, the part above it, the COM over the origin
        placed = posed_mesh(mesh, pose.transform)
        assert placed.bounds[0, 2] == pytest.approx(0.0, abs=1e-9)
        corners = pose.facet_vertices @ pose.rotation.T + pose.transform[:3, 3]
        # coplanar to the merge tolerance
        np.testing.assert_allclose(corners[:, 2], 0.0, atol=10 * hull_tolerance(mesh.vertices))
        np.testing.assert_allclose(pose.transform[:3, :3] @ com + pose.transform[:3, 3],
                                   [0.0, 0.0, pose.height], atol=1e-9)


@HYPOTHESIS
@given(points=st.lists(st.tuples(*[st.integers(-6, 6)] * 3), min_size=6, max_size=25, unique=True))
def test_lattice_polyhedron_poses_merge_exactly_coplanar_faces(points):
    """Integer points: many exactly coplanar hull triangles and collinear points on facet edges."""
    points = np.array(points, dtype=np.float64)
    try:
        mesh = trimesh.convex.convex_hull(points)
    except Exception:
        assume(False)
    with np.errstate(invalid="ignore", divide="ignore"):  # flat hulls: trimesh divides by a zero volume
        assume(mesh.volume > 5.0 and mesh.is_volume)
    poses = check_against_brute_force(mesh, mesh.center_mass)
    assert sum(p.probability for p in poses) == pytest.approx(1.0, abs=1e-12)
    # neighbours are symmetric: each edge appears once in each facet it bounds
    for pose in poses:
        for other in pose.neighbours:
            assert pose.index in poses[other].neighbours
    # Euler: V - E + F = 2 on the merged polytope
    edges = sum(len(p.facet_vertices) for p in poses) // 2
    corners = {tuple(v) for p in poses for v in np.round(p.facet_vertices, 9)}
    assert len(corners) - edges + len(poses) == 2


def test_solid_angles_match_monte_carlo_ray_casting():
    for mesh, com in [(trimesh.creation.box([10, 20, 30]), np.array([1.0, -2.0, 3.0])),
                      (random_convex_mesh(7, 20), None)]:
        com = mesh.center_mass if com is None else com
        poses = stable_poses(mesh, com)
        normals = np.array([p.normal for p in poses])
        estimate = monte_carlo_shares(np.asarray(mesh.vertices), com, normals)
        exact = np.array([p.solid_angle for p in poses]) / (4 * np.pi)
        assert exact.sum() == pytest.approx(1.0, abs=1e-9)
        np.testing.assert_allclose(estimate, exact, atol=0.004)  # ~4 standard errors at 200k rays


def test_unstable_facet_passes_its_share_to_the_facet_it_rolls_onto():
    # obtuse triangle A B C: the centroid (13.3, 1) lies beyond B, so face AB is unstable and rolls over B
    # onto BC
    mesh = prism([(0, 0), (10, 0), (30, 3)], 40.0)
    com = mesh.center_mass
    poses = stable_poses(mesh, com)
    ab, bc = match(poses, [0, -1, 0]), match(poses, np.array([3.0, -20.0, 0]) / np.hypot(3, 20))
    assert not poses[ab].stable and poses[ab].probability == 0.0
    assert poses[ab].rolls_onto == bc and poses[bc].stable
    normals = np.array([p.normal for p in poses])
    shares = monte_carlo_shares(np.asarray(mesh.vertices), com, normals)
    assert poses[bc].probability == pytest.approx(shares[ab] + shares[bc], abs=0.005)
    # the exit edge is the one at B (x = 10): it is parallel to the extrusion and its corners have x = 10
    edge = poses[ab].facet_vertices[[poses[ab].exit_edge, (poses[ab].exit_edge + 1) % 4]]
    np.testing.assert_allclose(edge[:, 0], 10.0)
    np.testing.assert_allclose(np.sort(edge[:, 2]), [0.0, 40.0])


def test_facet_vertices_are_counter_clockwise_about_the_outward_normal():
    poses = stable_poses(random_convex_mesh(3, 25), random_convex_mesh(3, 25).center_mass)
    for pose in poses:
        v = pose.facet_vertices
        signed = 0.5 * np.cross(v - v[0], np.roll(v, -1, axis=0) - v[0]).sum(axis=0) @ pose.normal
        assert signed == pytest.approx(pose.area, rel=1e-9)
        assert np.linalg.det(pose.rotation) == pytest.approx(1.0)
        np.testing.assert_allclose(pose.rotation @ pose.normal, [0, 0, -1], atol=1e-12)


def test_com_outside_or_on_the_hull_is_rejected():
    box = trimesh.creation.box([10, 10, 10])
    for com in ([6.0, 0.0, 0.0], [5.0, 0.0, 0.0]):
        with pytest.raises(ValueError, match="com"):
            stable_poses(box, com)
        with pytest.raises(ValueError, match="com"):
            mass_properties(box, com=com)
    with pytest.raises(ValueError, match="com"):
        stable_poses(box, [0.0, 0.0])


# ------------------------------------------------------------------------------------------------------------
# mass properties and loading


def test_mass_properties_density_and_com_override():
    box = trimesh.creation.box([10, 10, 10])
    props = mass_properties(box, density=2.7)
    assert props.volume_mm3 == pytest.approx(1000.0)
    assert props.mass_kg == pytest.approx(2.7e-3)  # 1 cm^3 of aluminium is 2.7 g
    np.testing.assert_allclose(props.com, 0.0, atol=1e-12)
    override = mass_properties(box, com=[1.0, 2.0, -3.0])
    assert override.mass_kg is None and override.com_given
    np.testing.assert_allclose(override.com, [1.0, 2.0, -3.0])
    for bad in (0.0, -1.0, float("nan"), True, "2.7"):
        with pytest.raises(ValueError, match="density"):
            mass_properties(box, density=bad)


def test_load_mesh_formats_scale_and_scene(tmp_path):
    box = trimesh.creation.box([10, 20, 30])
    for suffix in ("stl", "obj", "ply"):
        box.export(tmp_path / f"box.{suffix}")
        mesh = load_mesh(tmp_path / f"box.{suffix}", scale=25.4)
        assert mesh.is_watertight and mesh.volume == pytest.approx(6000.0 * 25.4**3, rel=1e-6)
    scene = trimesh.Scene([box, box.copy().apply_translation([50, 0, 0])])
    scene.export(tmp_path / "two.glb")
    assert load_mesh(tmp_path / "two.glb").volume == pytest.approx(12000.0, rel=1e-6)
    inverted = box.copy()
    inverted.invert()
    inverted.export(tmp_path / "inverted.stl")
    assert load_mesh(tmp_path / "inverted.stl").volume == pytest.approx(6000.0, rel=1e-6)
    with pytest.raises(ValueError, match="scale"):
        load_mesh(tmp_path / "box.stl", scale=0)


def test_load_mesh_errors(tmp_path):
    with pytest.raises(ValueError, match="mesh: file not found"):
        load_mesh(tmp_path / "missing.stl")
    (tmp_path / "garbage.stl").write_bytes(np.random.default_rng(0).bytes(700))
    with pytest.raises(ValueError, match="mesh:"):
        load_mesh(tmp_path / "garbage.stl")
    (tmp_path / "empty.stl").write_bytes(b"")
    with pytest.raises(ValueError, match="mesh:.*empty"):
        load_mesh(tmp_path / "empty.stl")
    (tmp_path / "garbage.ply").write_bytes(b"not a ply file at all")
    with pytest.raises(ValueError, match="mesh: could not read"):
        load_mesh(tmp_path / "garbage.ply")

    box = trimesh.creation.box([10, 20, 30])
    open_box = trimesh.Trimesh(box.vertices, box.faces[:-2])  # one face missing
    open_box.export(tmp_path / "open.stl")
    with pytest.raises(ValueError, match="not watertight.*use_hull"):
        load_mesh(tmp_path / "open.stl")
    hull = load_mesh(tmp_path / "open.stl", use_hull=True)
    assert hull.is_watertight and hull.volume == pytest.approx(6000.0)

    # a closed surface with no volume: a tetrahedron whose four points are coplanar
    flat = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]],
                           [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]], process=False)
    flat.export(tmp_path / "flat.stl")
    with pytest.raises(ValueError, match="mesh:.*(volume|flat|watertight)"):
        load_mesh(tmp_path / "flat.stl")
    with pytest.raises(ValueError, match="mesh:.*flat"):
        load_mesh(tmp_path / "flat.stl", use_hull=True)


# ------------------------------------------------------------------------------------------------------------
# the planar problem


def _rigid_motion(seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    motion = np.eye(4)
    motion[:3, :3] = Rotation.random(random_state=rng).as_matrix()
    motion[:3, 3] = rng.uniform(-50, 50, 3)
    return motion


def _check_planar_frame(mesh, problem, poses):
    """Conventions every planar problem obeys: the frame, the outline, the tipping direction."""
    transform = problem.transform
    assert np.linalg.det(transform[:3, :3]) == pytest.approx(1.0)  # right-handed, no mirror
    placed = posed_mesh(mesh, transform)
    tol = 1e-6 * max(1.0, np.linalg.norm(np.ptp(mesh.vertices, axis=0)))
    assert placed.bounds[0, 2] == pytest.approx(0.0, abs=tol)  # resting facet on the table, part above it
    initial = poses[problem.initial_pose]
    facet = initial.facet_vertices @ transform[:3, :3].T + transform[:3, 3]
    np.testing.assert_allclose(facet[:, 2], 0.0, atol=tol)
    assert facet[:, 0].min() == pytest.approx(0.0, abs=tol)  # the facet lies towards +X of the pivot edge
    pivot = problem.pivot_edge @ transform[:3, :3].T + transform[:3, 3]
    np.testing.assert_allclose(pivot[:, [0, 2]], 0.0, atol=tol)  # the pivot edge is the Y axis,
    assert pivot[1, 1] > pivot[0, 1]  # and Y runs from its first corner to its second
    # outline: CCW, from C = (0, 0) then v2 = (w, 0) on the table, and it is the projection's convex hull
    outline = problem.outline
    np.testing.assert_array_equal(outline[0], [0.0, 0.0])
    assert outline[1, 1] == 0.0 and outline[1, 0] > 0
    assert shapely.Polygon(outline).exterior.is_ccw
    projection = shapely.convex_hull(shapely.multipoints(placed.vertices[:, [0, 2]]))
    assert shapely.Polygon(outline).symmetric_difference(projection).area < 1e-9 * projection.area
    assert 0 < problem.com[0] < outline[1, 0]  # a stable initial pose: the COM is over the resting edge
    np.testing.assert_allclose(problem.com_3d[[0, 2]], problem.com)
    assert problem.thickness == pytest.approx(np.ptp(placed.vertices[:, 1]))
    assert problem.y_range[0] == pytest.approx(-problem.thickness / 2, abs=tol)
    assert problem.y_range[1] == pytest.approx(problem.thickness / 2, abs=tol)
    # the exterior angle at the pivot of the outline is the landing angle
    a, b = outline[1] - outline[0], outline[-1] - outline[0]
    interior = np.arccos(a @ b / np.linalg.norm(a) / np.linalg.norm(b))
    assert np.pi - interior == pytest.approx(problem.landing_angle, abs=1e-9)
    # tipping counter-clockwise in XZ (the right-handed rotation about -Y) by the landing angle lands the
    # landing facet on the table, and nothing passes below the table on the way
    landing = poses[problem.landing_pose]
    for theta in np.linspace(0.0, problem.landing_angle, 7):
        c, s = np.cos(theta), np.sin(theta)
        tip = np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]])
        assert (placed.vertices @ tip.T)[:, 2].min() >= -tol
    np.testing.assert_allclose(tip @ transform[:3, :3] @ landing.normal, [0, 0, -1], atol=1e-9)
    # at the start the right side rises and the COM moves towards -X: the part falls to the left
    c, s = np.cos(1e-3), np.sin(1e-3)
    start = placed.vertices @ np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]]).T
    right_side = placed.vertices[:, 0] > outline[1, 0] / 2
    assert (start[right_side, 2] > placed.vertices[right_side, 2]).all()
    assert c * problem.com[0] - s * problem.com[1] < problem.com[0]


@HYPOTHESIS
@given(seed=st.integers(0, 2**32 - 1), count=st.integers(3, 9), length=st.floats(1.0, 60.0),
       convex=st.booleans())
def test_outline_of_an_extruded_polygon_is_the_polygon(seed, count, length, convex):
    rng = np.random.default_rng(seed)
    # a star-shaped polygon (non-convex in general) or its convex hull
    angles = np.sort(rng.uniform(0, 2 * np.pi, count + 3))
    radii = rng.uniform(5.0, 25.0, len(angles))
    polygon = shapely.Polygon(np.column_stack([radii * np.cos(angles), radii * np.sin(angles)]))
    assume(polygon.is_valid and polygon.area > 30.0)
    if convex:
        polygon = polygon.convex_hull
    motion = _rigid_motion(seed)
    mesh = prism(polygon.exterior.coords[:-1], length).apply_transform(motion)
    com = mesh.center_mass
    poses = stable_poses(mesh, com)
    extrusion = motion[:3, :3] @ [0.0, 0.0, 1.0]
    sides = [p for p in poses if p.stable and abs(p.normal @ extrusion) < 1e-9]
    assert sides, "a prism can always rest on one of its side faces"
    for side in sides[:2]:
        k = len(side.facet_vertices)
        edges = [j for j in range(k)
                 if abs(np.cross(side.facet_vertices[(j + 1) % k] - side.facet_vertices[j], extrusion)).max()
                 < 1e-6 * length]
        assert len(edges) == 2  # a side face is a rectangle with two edges along the extrusion
        for edge in edges:
            problem = planar_problem(mesh, com, side.index, toppling_edge=edge)
            _check_planar_frame(mesh, problem, poses)
            assert problem.target_angle is None
            assert problem.thickness == pytest.approx(length, rel=1e-9)
            # the outline is the polygon's hull up to a 2D rigid motion (same area and side lengths), and it
            # is the projection of the mesh carried by the problem's transform
            outline = shapely.Polygon(problem.outline)
            assert outline.area == pytest.approx(polygon.convex_hull.area, rel=1e-9)
            assert outline.length == pytest.approx(polygon.convex_hull.length, rel=1e-9)
            planar = mesh.vertices @ problem.transform[:3, :3].T + problem.transform[:3, 3]
            expected = shapely.MultiPoint(planar[:, [0, 2]]).convex_hull
            difference = outline.symmetric_difference(expected).area
            assert difference < 1e-6 * polygon.area


def test_planar_problem_with_target_pose_gives_the_target_angle():
    # a hexagonal prism rotates 60 deg from one side face onto the next
    hexagon = [(10 * np.cos(a), 10 * np.sin(a)) for a in np.arange(6) * np.pi / 3]
    mesh = prism(hexagon, 8.0).apply_transform(_rigid_motion(5))
    poses = stable_poses(mesh, mesh.center_mass)
    side = next(p for p in poses if len(p.facet_vertices) == 4)
    for edge, target in enumerate(side.neighbours):
        problem = planar_problem(mesh, mesh.center_mass, side.index, target_pose=int(target))
        _check_planar_frame(mesh, problem, poses)
        expected = 60.0 if len(poses[target].facet_vertices) == 4 else 90.0
        assert np.degrees(problem.target_angle) == pytest.approx(expected)
        assert problem.toppling_edge == edge and problem.landing_pose == target
        same = planar_problem(mesh, mesh.center_mass, side.index, toppling_edge=edge)
        np.testing.assert_allclose(same.transform, problem.transform)


def test_planar_problem_argument_errors():
    box = trimesh.creation.box([10, 20, 30])
    com = np.zeros(3)
    poses = stable_poses(box, com)
    opposite = match(poses, -poses[0].normal)
    with pytest.raises(ValueError, match="target_pose.*shares no edge"):
        planar_problem(box, com, 0, target_pose=opposite)
    with pytest.raises(ValueError, match="exactly one"):
        planar_problem(box, com, 0)
    with pytest.raises(ValueError, match="exactly one"):
        planar_problem(box, com, 0, target_pose=int(poses[0].neighbours[0]), toppling_edge=0)
    with pytest.raises(ValueError, match="toppling_edge.*out of range"):
        planar_problem(box, com, 0, toppling_edge=4)
    with pytest.raises(ValueError, match="initial_pose"):
        planar_problem(box, com, 6, toppling_edge=0)
    with pytest.raises(ValueError, match="initial_pose"):
        planar_problem(box, com, 1.0, toppling_edge=0)
    obtuse = prism([(0, 0), (10, 0), (30, 3)], 40.0)
    unstable = next(p for p in stable_poses(obtuse, obtuse.center_mass) if not p.stable)
    with pytest.raises(ValueError, match="initial_pose.*not stable"):
        planar_problem(obtuse, obtuse.center_mass, unstable.index, toppling_edge=0)
    with pytest.raises(ValueError, match="transform"):
        posed_mesh(box, np.diag([2.0, 1.0, 1.0, 1.0]))


def test_posed_mesh_keeps_a_mirrored_solid_outward():
    box = trimesh.creation.box([10, 20, 30])
    mirrored = posed_mesh(box, np.diag([-1.0, 1.0, 1.0, 1.0]))
    assert mirrored.is_watertight and mirrored.volume == pytest.approx(6000.0)
    assert box.vertices[0, 0] == -mirrored.vertices[0, 0]  # a copy: the input is not moved


# ------------------------------------------------------------------------------------------------------------
# the shipped mesh parts


def _generator():
    spec = importlib.util.spec_from_file_location("make_mesh_parts", PARTS / "make_mesh_parts.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_generator_is_deterministic_and_the_shipped_files_are_current(tmp_path):
    generator = _generator()
    first = generator.write_parts(tmp_path / "a")
    second = generator.write_parts(tmp_path / "b")
    for a, b in zip(first, second, strict=True):
        assert a.read_bytes() == b.read_bytes(), a.name
        shipped = PARTS / a.relative_to(tmp_path / "a")
        if a.suffix != ".stl":
            assert shipped.read_bytes() == a.read_bytes(), (
                f"{shipped} is stale: rerun parts/make_mesh_parts.py"
            )
            continue
        # manifold3d 3.x and 4.x triangulate the same solid differently: the shipped mesh must be the same
        # surface (volume, bounds and every vertex on the regenerated surface), not the same bytes
        made, ship = trimesh.load(a, force="mesh"), trimesh.load(shipped, force="mesh")
        assert ship.is_watertight, f"{shipped} is not watertight"
        assert ship.volume == pytest.approx(made.volume, rel=1e-6), (
            f"{shipped} is stale: rerun make_mesh_parts.py"
        )
        assert np.allclose(ship.bounds, made.bounds, atol=1e-4), (
            f"{shipped} is stale: rerun make_mesh_parts.py"
        )
        solid_made, solid_ship = (manifold3d.Manifold(manifold3d.Mesh(
            vert_properties=np.asarray(m.vertices, np.float32), tri_verts=np.asarray(m.faces, np.uint32)))
            for m in (made, ship))
        apart = (solid_made - solid_ship).volume() + (solid_ship - solid_made).volume()
        assert apart < 1e-6 * made.volume, (
            f"{shipped} is stale: {apart:.3g} mm³ differ; rerun make_mesh_parts.py"
        )


@pytest.mark.parametrize("name", ["l-bracket", "boss-lever"])
def test_shipped_parts_load_and_describe_a_plausible_grasp(name):
    text = (PARTS / f"{name}.toml").read_text()
    assert text.startswith(f"# {name}: generated by parts/make_mesh_parts.py")
    fields = tomllib.loads(text)
    assert fields["name"] == name and fields["units"] == "mm"
    stl = PARTS / fields["mesh"]
    assert stl.stat().st_size < 200_000
    mesh = load_mesh(stl)
    com = mass_properties(mesh, density=fields["density"]).com
    poses = stable_poses(mesh, com)
    assert any(p.stable for p in poses)
    assert sum(p.probability for p in poses) == pytest.approx(1.0, abs=1e-12)
    initial = fields["initial_pose"]
    assert poses[initial].stable
    assert 20.0 <= fields["target_angle"] <= 80.0
    for key in ("mu_table", "mu_tip", "epsilon"):
        assert isinstance(fields[key], float)
    if "target_pose" in fields:
        problem = planar_problem(mesh, com, initial, target_pose=fields["target_pose"])
        assert poses[fields["target_pose"]].stable
        assert fields["target_angle"] == pytest.approx(np.degrees(problem.target_angle), abs=1e-5)
    else:
        problem = planar_problem(mesh, com, initial, toppling_edge=fields["toppling_edge"])
        assert fields["target_angle"] < np.degrees(problem.landing_angle)
    _check_planar_frame(mesh, problem, poses)


def test_boss_lever_thickness_varies_along_y():
    mesh = load_mesh(PARTS / "meshes" / "boss-lever.stl")
    com = mass_properties(mesh).com
    fields = tomllib.loads((PARTS / "boss-lever.toml").read_text())
    problem = planar_problem(mesh, com, fields["initial_pose"], toppling_edge=fields["toppling_edge"])
    assert problem.thickness == pytest.approx(12.0)  # 6 mm plate + 6 mm boss
    placed = posed_mesh(mesh, problem.transform)
    # away from the boss the part spans only the plate's 6 mm
    plate_only = placed.vertices[placed.vertices[:, 2] < 20.0]
    assert np.ptp(plate_only[:, 1]) == pytest.approx(6.0)
    # the COM lies off the mid-plane, in the plate's half, but shifted from the plate's centre towards the
    # boss
    plate_centre = 0.5 * (plate_only[:, 1].min() + plate_only[:, 1].max())
    assert abs(plate_centre) == pytest.approx(3.0)
    assert 0.1 < problem.com_3d[1] / plate_centre < 0.95
