"""3D mesh parts: loading, mass properties, exact stable poses and the planar toppling problem.

A part given as a triangle mesh enters the planar pipeline through its convex hull: the part rests on a facet of
the hull, tips over an edge of that facet, and while it turns about that edge the only thing the table and the
jaws see is the hull projected along the edge (the support function of a solid in any direction perpendicular to
the edge depends only on its projection). So the 3D problem reduces exactly to the 2D one of the paper
(compensatory-grasping, Sections 3-4, Figures 2-3): an outline in the XZ plane, a COM and a thickness.

Conventions (see docs/meshes.md for the full statement):

- Lengths are millimetres after `scale` (mm per file unit) is applied; angles are radians except where a name
  ends in ``_deg``. Arrays are float64.
- Facets are the coplanar-merged facets of the convex hull: every hull triangle whose three vertices lie within
  `tol` of one supporting plane belongs to that one facet (a polygon). `tol` is 1e-6 times the diagonal of the
  mesh's bounding box.
- A facet's vertices are listed counter-clockwise about its outward normal (seen from outside the part, the
  winding of the mesh's own triangles); edge k runs from vertex k to vertex k+1 (mod k).
- A pose is stable when the COM, projected along the facet normal onto the facet's plane, lies strictly inside
  the facet polygon: at least `tol` inside every edge. A COM on an edge is marginal and counted unstable.
- Planar frame (`planar_problem`): Z up (the resting facet lies on z = 0, the part above it), the pivot edge is
  the Y axis (x = 0, z = 0), the resting facet extends towards +X from it, y = 0 is the mid-plane of the part's
  extent along Y. X = Y x Z (right-handed, det = +1). The part tips counter-clockwise as seen with X right and
  Z up, i.e. the viewer stands on -Y looking towards +Y; as a 3D rotation by theta that is the right-handed
  rotation about -Y, (x, z) -> (x cos theta - z sin theta, x sin theta + z cos theta): the right side rises
  and the part falls towards -X, the paper's case.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh
from scipy.spatial import ConvexHull, QhullError

from . import step_mesh

__all__ = [
    "MassProperties",
    "Pose",
    "PlanarProblem",
    "load_mesh",
    "mass_properties",
    "stable_poses",
    "adjacent_poses",
    "planar_problem",
    "posed_mesh",
    "hull_tolerance",
]

# Relative tolerance (times the bounding-box diagonal) for coplanarity, collinearity and strict insideness.
# Float32 STL coordinates carry ~1e-7 relative noise; real features of a part are far above 1e-6.
_REL_TOL = 1e-6


# ---------------------------------------------------------------------------------------------------------------
# values


def _frozen_array(values, dtype=np.float64) -> np.ndarray:
    array = np.array(values, dtype=dtype)
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class MassProperties:
    """Mass properties of a solid part.

    mass_kg: mass in kg, or None when no density was given.
    com: (3,) centre of mass in mm, in the mesh frame.
    volume_mm3: enclosed volume in mm^3.
    density: density in g/cm^3, or None.
    com_given: True when `com` was given by the user rather than computed as the mesh centroid.
    """

    mass_kg: float | None
    com: np.ndarray
    volume_mm3: float
    density: float | None = None
    com_given: bool = False


@dataclass(frozen=True, eq=False)
class Pose:
    """One coplanar-merged facet of the convex hull and the resting pose on it.

    index: position in the list returned by `stable_poses`.
    normal: (3,) unit outward normal of the facet, mesh frame.
    stable: the COM's projection along `normal` lies strictly inside the facet polygon.
    probability: quasi-static landing probability (0 for unstable facets; the stable ones sum to 1).
    facet_vertices: (k, 3) polygon corners in mm, mesh frame, counter-clockwise about `normal`.
    height: COM height above the table in this pose, mm.
    rotation: (3, 3) rotation (det +1) taking the mesh frame into a table frame in which this facet is horizontal
        with outward normal -Z (the minimal rotation taking `normal` to -Z).
    transform: (4, 4) `rotation` plus a translation: the facet on z = 0, the COM above the origin.
    area: facet area, mm^2.
    solid_angle: solid angle the facet subtends from the COM, steradian (all facets sum to 4 pi).
    neighbours: (k,) index of the facet across edge j (facet_vertices[j] -> facet_vertices[j+1]).
    rolls_onto: the facet this one rolls onto when unstable (across its exit edge); its own index when stable.
    exit_edge: index of the edge it rolls over when unstable, else None.
    """

    index: int
    normal: np.ndarray
    stable: bool
    probability: float
    facet_vertices: np.ndarray
    height: float
    rotation: np.ndarray
    transform: np.ndarray
    area: float
    solid_angle: float
    neighbours: np.ndarray
    rolls_onto: int
    exit_edge: int | None


@dataclass(frozen=True, eq=False)
class PlanarProblem:
    """The planar toppling problem of a mesh part (the paper's 2D model), in the planar frame (module docstring).

    outline: (n, 2) convex outline in the XZ plane, mm, counter-clockwise, starting at the pivot C = v1 = (0, 0)
        followed by v2 = (w, 0): edge e1 = v1 -> v2 is the resting facet seen edge-on.
    com: (2,) COM projected onto XZ, mm.
    thickness: extent of the part along Y, mm.
    y_range: (min, max) of the part along Y, mm (symmetric about y = 0 up to rounding).
    transform: (4, 4) rigid transform (det +1) from the mesh frame to the planar frame.
    target_angle: rotation about the pivot onto `target_pose`, rad, or None when no target pose was given.
    initial_pose, target_pose: pose indices (target None when the edge was given by `toppling_edge`).
    toppling_edge: index of the pivot edge in the initial facet's vertex order.
    landing_pose: index of the facet across the pivot edge (the one that lands when the part has turned by
        `landing_angle`).
    landing_angle: rad, pi minus the dihedral angle at the pivot edge (= the outline's exterior angle at v1).
    com_3d: (3,) COM in the planar frame (its y is the offset of the COM from the mid-plane).
    pivot_edge: (2, 3) endpoints of the pivot edge in the mesh frame, mm.
    """

    outline: np.ndarray
    com: np.ndarray
    thickness: float
    y_range: tuple[float, float]
    transform: np.ndarray
    target_angle: float | None
    initial_pose: int
    target_pose: int | None
    toppling_edge: int
    landing_pose: int
    landing_angle: float
    com_3d: np.ndarray
    pivot_edge: np.ndarray


# ---------------------------------------------------------------------------------------------------------------
# loading and mass properties


def load_mesh(path: str | os.PathLike, scale: float = 1.0, use_hull: bool = False) -> trimesh.Trimesh:
    """Load a closed triangle mesh (STL, OBJ, PLY, 3MF, GLB, ... through trimesh; STEP through OCP,
    `jawgen.step_mesh`) and scale it to millimetres.

    path: the mesh file. A file holding a scene (3MF, GLB, multi-object files) is concatenated into one mesh
        with the scene's transforms applied.
    scale: millimetres per file unit (25.4 for a file in inches), > 0.
    use_hull: replace the mesh by its convex hull (always; use it for scans or meshes with holes).

    Returns a watertight trimesh.Trimesh with positive volume, vertices in mm (float64).
    Raises ValueError (naming the part file's `mesh` field) when the file is missing, unreadable, empty,
    not watertight (unless use_hull) or encloses no volume.
    """
    scale = _positive_finite(scale, "scale", "give the mesh's units as millimetres per unit, e.g. 25.4 for inches")
    path = Path(path)
    try:
        exists = "\0" not in str(path) and path.is_file()
    except (OSError, ValueError):
        exists = False
    if not exists:
        raise ValueError(f"mesh: file not found: {str(path)!r}; fix the `mesh` path (relative to the part file)")
    try:
        import warnings

        with warnings.catch_warnings(), np.errstate(all="ignore"):   # garbage files: the error below says it
            warnings.simplefilter("ignore")
            # a STEP file is tessellated by OCP (jawgen.step_mesh, the [cad] extra), anything else by trimesh
            loaded = (step_mesh.load_step(path, scale) if path.suffix.lower() in step_mesh.STEP_SUFFIXES
                      else trimesh.load(str(path)))
    except ModuleNotFoundError as exc:
        raise ValueError(
            f"mesh: reading {path.name!r} needs " + (f"the Python package '{exc.name}'" if exc.name else str(exc))
            + "; install it or convert the mesh to STL"
        ) from exc
    except Exception as exc:  # trimesh raises many types for malformed files
        raise ValueError(
            f"mesh: could not read {str(path)!r} ({type(exc).__name__}: {exc}); give an STL, OBJ, PLY or 3MF file"
        ) from exc

    if isinstance(loaded, trimesh.Scene):
        loaded = loaded.to_mesh() if len(loaded.geometry) else trimesh.Trimesh()
    if not isinstance(loaded, trimesh.Trimesh):
        raise ValueError(
            f"mesh: {path.name!r} holds no triangle mesh (got {type(loaded).__name__}); give a closed surface mesh"
        )
    if len(loaded.faces) == 0 or len(loaded.vertices) < 4:
        raise ValueError(f"mesh: {path.name!r} is empty or unreadable (no triangles); give a closed surface mesh")

    mesh = trimesh.Trimesh(vertices=np.asarray(loaded.vertices, dtype=np.float64) * scale,
                           faces=np.asarray(loaded.faces), process=True)
    if use_hull:
        try:
            mesh = _hull_mesh(mesh.vertices)
        except ValueError as exc:
            raise ValueError(f"mesh: {path.name!r}: {exc}") from exc
    elif not mesh.is_watertight:
        raise ValueError(
            f"mesh: {path.name!r} is not watertight (it has holes or open edges); repair it, or set "
            "`use_hull = true` to use its convex hull"
        )
    if not mesh.is_winding_consistent:
        # a flipped triangle makes the volume and the COM wrong without any other sign: repair, or refuse
        trimesh.repair.fix_winding(mesh)
        if not mesh.is_winding_consistent:
            raise ValueError(f"mesh: {path.name!r} has inconsistently oriented triangles that cannot be repaired; "
                             "fix the mesh or set `use_hull = true`")
    if mesh.volume < 0:
        mesh.invert()  # inside-out winding: the solid is still well defined
    diagonal = float(np.linalg.norm(np.ptp(mesh.vertices, axis=0)))
    if not np.isfinite(mesh.volume) or not mesh.volume > 1e-9 * diagonal**3:
        raise ValueError(
            f"mesh: {path.name!r} encloses no volume ({mesh.volume:.3g} mm^3); give a closed solid, not a sheet"
        )
    return mesh


def _hull_mesh(vertices: np.ndarray) -> trimesh.Trimesh:
    """Convex hull of points as a watertight, outward-wound trimesh (raises ValueError when it is flat)."""
    try:
        hull = ConvexHull(vertices)
    except (QhullError, ValueError) as exc:
        raise ValueError("its points are flat or degenerate, so it has no convex hull with volume") from exc
    simplices = hull.simplices.copy()
    # qhull leaves simplices unoriented: flip those whose normal disagrees with the facet's outward normal
    v0, v1, v2 = (vertices[simplices[:, i]] for i in range(3))
    flip = np.einsum("ij,ij->i", np.cross(v1 - v0, v2 - v0), hull.equations[:, :3]) < 0
    simplices[flip] = simplices[flip][:, ::-1]
    return trimesh.Trimesh(vertices=vertices, faces=simplices, process=True)


def mass_properties(mesh: trimesh.Trimesh, density: float | None = None,
                    com: np.ndarray | None = None) -> MassProperties:
    """Volume, mass and centre of mass of a closed mesh (mm).

    density: g/cm^3 (2.7 for aluminium), > 0, or None (mass_kg is then None).
    com: (3,) mm in the mesh frame; overrides the mesh's volume centroid (a part of non-uniform density).
    Raises ValueError when density is not a positive number or `com` lies outside the convex hull (or on it).
    """
    mesh = _check_mesh(mesh)
    volume = float(mesh.volume)
    if density is not None:
        density = _positive_finite(density, "density", "give the density in g/cm^3, e.g. 2.7 for aluminium")
    # g/cm^3 -> kg/mm^3 is 1e-6
    mass_kg = None if density is None else volume * density * 1e-6
    if com is None:
        centre = np.asarray(mesh.center_mass, dtype=np.float64)
        given = False
    else:
        centre = _check_com(mesh, com)
        given = True
    return MassProperties(mass_kg=mass_kg, com=_frozen_array(centre), volume_mm3=volume,
                          density=density, com_given=given)


# ---------------------------------------------------------------------------------------------------------------
# the convex hull and its merged facets


def hull_tolerance(vertices: np.ndarray) -> float:
    """Geometric tolerance (mm) used for coplanarity and strict insideness: 1e-6 x the bounding-box diagonal."""
    vertices = np.asarray(vertices, dtype=np.float64)
    return _REL_TOL * max(float(np.linalg.norm(np.ptp(vertices, axis=0))), 1e-12)


@dataclass(frozen=True, eq=False)
class _Facets:
    """Coplanar-merged hull facets (internal). Arrays indexed by facet unless noted."""

    points: np.ndarray          # (m, 3) hull vertices
    tol: float
    normals: np.ndarray         # (f, 3) unit outward
    offsets: np.ndarray         # (f,) support value max(points @ n)
    polygons: list              # f arrays of point ids, CCW about the normal
    neighbours: list            # f arrays: facet across edge j of polygon
    triangles: np.ndarray       # (t, 3) hull triangles (point ids)
    triangle_facet: np.ndarray  # (t,) facet of each hull triangle


def _merged_facets(vertices: np.ndarray) -> _Facets:
    """Convex hull of `vertices` with coplanar triangles merged into polygon facets."""
    vertices = np.asarray(vertices, dtype=np.float64)
    tol = hull_tolerance(vertices)
    try:
        hull = ConvexHull(vertices)
    except (QhullError, ValueError) as exc:
        raise ValueError("mesh: its vertices are flat or degenerate (no 3D convex hull); give a solid") from exc
    point_ids = hull.vertices
    points = vertices[point_ids]
    remap = np.full(len(vertices), -1)
    remap[point_ids] = np.arange(len(point_ids))
    triangles = remap[hull.simplices]
    tri_normals = hull.equations[:, :3]
    tri_pts = points[triangles]
    tri_area = 0.5 * np.linalg.norm(np.cross(tri_pts[:, 1] - tri_pts[:, 0], tri_pts[:, 2] - tri_pts[:, 0]), axis=1)

    # Region growing, largest triangles first: a hull triangle joins its neighbour's facet when its three vertices
    # lie within tol of the seed triangle's plane. A face of a convex polytope is one supporting plane's contact,
    # and qhull triangulates it into an edge-connected patch, so growing across shared edges finds all of it.
    triangle_facet = np.full(len(triangles), -1)
    across_edge = hull.neighbors.tolist()
    tri_list = tri_pts.tolist()
    n_facets = 0
    for seed in np.argsort(-tri_area, kind="stable").tolist():
        if triangle_facet[seed] >= 0:
            continue
        nx, ny, nz = tri_normals[seed].tolist()
        d = nx * tri_list[seed][0][0] + ny * tri_list[seed][0][1] + nz * tri_list[seed][0][2]
        triangle_facet[seed] = n_facets
        stack = [seed]
        while stack:
            for other in across_edge[stack.pop()]:
                if triangle_facet[other] >= 0 or tri_normals[other] @ tri_normals[seed] <= 0.0:
                    continue
                if all(abs(nx * x + ny * y + nz * z - d) <= tol for x, y, z in tri_list[other]):
                    triangle_facet[other] = n_facets
                    stack.append(other)
        n_facets += 1

    # area-weighted mean normal of each group: the best plane through slightly noisy coplanar points
    weighted = np.zeros((n_facets, 3))
    np.add.at(weighted, triangle_facet, tri_normals * tri_area[:, None])
    normals = weighted / np.linalg.norm(weighted, axis=1, keepdims=True)
    offsets = (points @ normals.T).max(axis=0)

    counts = np.bincount(triangle_facet, minlength=n_facets)
    by_facet = np.argsort(triangle_facet, kind="stable")
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])
    # qhull leaves triangles unoriented: wind each counter-clockwise about its outward normal
    winding = np.einsum("ij,ij->i", np.cross(tri_pts[:, 1] - tri_pts[:, 0], tri_pts[:, 2] - tri_pts[:, 0]),
                        tri_normals)
    oriented = np.where((winding < 0)[:, None], triangles[:, ::-1], triangles)
    polygons = []
    for f in range(n_facets):
        if counts[f] == 1:
            corners = oriented[by_facet[first[f]]]
        else:
            ids = np.unique(triangles[by_facet[first[f]:first[f] + counts[f]]])
            u, v = _plane_basis(normals[f])
            uv = np.column_stack([points[ids] @ u, points[ids] @ v])
            corners = ids[_convex_hull_2d(uv, tol)]
        # deterministic start: the lexicographically smallest corner (rounded to a tenth of the tolerance)
        key = np.round(points[corners] / (0.1 * tol))
        start = np.lexsort(key.T[::-1])[0]
        polygons.append(np.roll(corners, -start))

    neighbours = _facet_neighbours(polygons, triangles, triangle_facet)
    return _Facets(points=points, tol=tol, normals=normals, offsets=offsets, polygons=polygons,
                   neighbours=neighbours, triangles=triangles, triangle_facet=triangle_facet)


def _facet_neighbours(polygons, triangles, triangle_facet) -> list:
    """For each facet edge (polygon[j] -> polygon[j+1]) the other facet that contains both endpoints.

    Usually the edge is a hull-triangle edge and a lookup finds the facet of the triangle across it; an edge split
    by collinear points (dropped corners) falls back to the facets holding both end points."""
    facets_of_edge: dict[tuple, set] = {}
    for (p, q, r), f in zip(triangles.tolist(), triangle_facet.tolist()):
        for a, b in ((p, q), (q, r), (r, p)):
            facets_of_edge.setdefault((min(a, b), max(a, b)), set()).add(f)
    facets_of_point: dict[int, set] | None = None
    neighbours = []
    for f, polygon in enumerate(polygons):
        across = []
        corners = polygon.tolist()
        for a, b in zip(corners, corners[1:] + corners[:1]):
            shared = facets_of_edge.get((min(a, b), max(a, b)), set()) - {f}
            if len(shared) != 1:
                if facets_of_point is None:
                    facets_of_point = {}
                    for tri, g in zip(triangles.tolist(), triangle_facet.tolist()):
                        for p in tri:
                            facets_of_point.setdefault(p, set()).add(g)
                shared = (facets_of_point[a] & facets_of_point[b]) - {f}
            if len(shared) > 1:
                # a sliver facet also holding both points: keep the facet for which a-b is a polygon edge
                shared = {g for g in shared if _is_polygon_edge(polygons[g], a, b)} or shared
            if len(shared) != 1:
                raise ValueError(
                    "mesh: its convex hull is too degenerate to pair facets across an edge (slivers near the "
                    "tolerance); simplify or repair the mesh"
                )
            across.append(shared.pop())
        neighbours.append(np.array(across, dtype=np.int64))
    return neighbours


def _is_polygon_edge(polygon: np.ndarray, a: int, b: int) -> bool:
    nxt = np.roll(polygon, -1)
    return bool(np.any(((polygon == a) & (nxt == b)) | ((polygon == b) & (nxt == a))))


def _plane_basis(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Orthonormal (u, v) spanning the plane perpendicular to `normal`, with u x v = normal."""
    helper = np.eye(3)[np.argmin(np.abs(normal))]
    u = np.cross(helper, normal)
    u /= np.linalg.norm(u)
    return u, np.cross(normal, u)


def _convex_hull_2d(points: np.ndarray, tol: float) -> np.ndarray:
    """Indices of the convex hull of (n, 2) points, counter-clockwise.

    Qhull gives the hull (robust to near-duplicate points); corners then within `tol` of a neighbour or of the
    line through their two neighbours are dropped, so collinear points along an edge and float noise never
    become corners.
    """
    points = np.asarray(points, dtype=np.float64)
    try:
        hull = list(ConvexHull(points).vertices)  # counter-clockwise in 2D
    except (QhullError, ValueError) as exc:
        raise ValueError("mesh: a hull facet is degenerate (its points are collinear); repair the mesh") from exc
    changed = True
    while changed and len(hull) > 3:
        changed = False
        for j in range(len(hull)):
            o, a, i = points[hull[j - 1]], points[hull[j]], points[hull[(j + 1) % len(hull)]]
            edge = i - o
            length = np.hypot(*edge)
            # (a - o) x (i - o) / |i - o|: how far the corner a stands out of the chord o -> i
            bulge = (a[0] - o[0]) * edge[1] - (a[1] - o[1]) * edge[0]
            if min(np.hypot(*(a - o)), np.hypot(*(i - a))) <= tol or bulge <= tol * length:
                del hull[j]
                changed = True
                break
    return np.array(hull, dtype=np.int64)


def _solid_angles(triangles: np.ndarray, apex: np.ndarray) -> np.ndarray:
    """Solid angle (sr) of each (t, 3, 3) triangle seen from `apex` (Van Oosterom & Strackee 1983).

    Orientation-free (|triple product|): valid for the hull triangles seen from an interior point.
    """
    r = triangles - apex
    lengths = np.linalg.norm(r, axis=2)
    triple = np.abs(np.einsum("ij,ij->i", r[:, 0], np.cross(r[:, 1], r[:, 2])))
    dots = (np.einsum("ij,ij->i", r[:, 0], r[:, 1]) * lengths[:, 2]
            + np.einsum("ij,ij->i", r[:, 0], r[:, 2]) * lengths[:, 1]
            + np.einsum("ij,ij->i", r[:, 1], r[:, 2]) * lengths[:, 0])
    return 2.0 * np.arctan2(triple, lengths.prod(axis=1) + dots)


def _rotations_to_minus_z(normals: np.ndarray) -> np.ndarray:
    """(f, 3, 3) minimal rotations taking each unit normal (f, 3) to (0, 0, -1) (Rodrigues' formula about
    normal x (-Z); a half turn about X for a normal of +Z, where that axis vanishes)."""
    normals = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
    axis = np.column_stack([-normals[:, 1], normals[:, 0], np.zeros(len(normals))])  # normal x (0, 0, -1)
    sin = np.linalg.norm(axis, axis=1)
    cos = -normals[:, 2]
    degenerate = sin < 1e-12
    axis[degenerate] = [1.0, 0.0, 0.0]
    axis /= np.where(degenerate, 1.0, sin)[:, None]
    angle = np.arctan2(sin, cos)
    angle[degenerate] = np.where(cos[degenerate] > 0, 0.0, np.pi)
    k = np.zeros((len(normals), 3, 3))
    k[:, 0, 1], k[:, 0, 2], k[:, 1, 2] = -axis[:, 2], axis[:, 1], -axis[:, 0]
    k -= k.transpose(0, 2, 1)
    return (np.eye(3) + np.sin(angle)[:, None, None] * k
            + (1.0 - np.cos(angle))[:, None, None] * (k @ k))


# ---------------------------------------------------------------------------------------------------------------
# stable poses


def stable_poses(mesh: trimesh.Trimesh, com: np.ndarray) -> list[Pose]:
    """Every coplanar-merged facet of the convex hull as a resting pose, exactly (no sampling).

    mesh: closed mesh in mm; com: (3,) centre of mass in mm, strictly inside the hull.

    Stability: the COM projected along the facet's outward normal lies at least `hull_tolerance` inside every
    edge of the facet polygon. Probability (the quasi-static model, docs/meshes.md): a facet catches the share
    Omega/(4 pi) of random drop orientations, Omega the solid angle it subtends from the COM. An unstable facet
    passes its share to the facet across its exit edge, the edge whose line its COM projection lies farthest
    beyond (the edge about which gravity's moment is largest; the nearest edge whenever the nearest point of the
    polygon is inside an edge), recursively; rolling over an edge lowers the COM, so the chains end on stable
    facets and the stable probabilities sum to 1.

    Order: stable poses first by decreasing probability, then unstable ones by decreasing solid angle; ties
    (symmetric parts) by the normal, rounded. Deterministic for a given mesh and COM.
    """
    mesh = _check_mesh(mesh)
    facets = _merged_facets(mesh.vertices)
    com = _check_com(mesh, com, facets)
    points, tol, normals = facets.points, facets.tol, facets.normals
    n_facets = len(normals)

    omega = np.bincount(facets.triangle_facet, weights=_solid_angles(points[facets.triangles], com),
                        minlength=n_facets)
    share = omega / omega.sum()  # the sum is 4 pi up to rounding; normalise so probabilities sum to 1 exactly
    tri_pts = points[facets.triangles]
    tri_area = 0.5 * np.linalg.norm(np.cross(tri_pts[:, 1] - tri_pts[:, 0], tri_pts[:, 2] - tri_pts[:, 0]), axis=1)
    area = np.bincount(facets.triangle_facet, weights=tri_area, minlength=n_facets)
    height = facets.offsets - normals @ com

    # every facet edge at once: edge j of facet f runs from polygons[f][j] to polygons[f][j + 1]
    sizes = np.array([len(p) for p in facets.polygons])
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    edge_facet = np.repeat(np.arange(n_facets), sizes)
    corner = np.concatenate(facets.polygons)
    local = np.arange(len(corner)) - starts[edge_facet]
    following = corner[starts[edge_facet] + (local + 1) % sizes[edge_facet]]
    clearance = _edge_clearance(points[corner], points[following], normals[edge_facet], com)
    least = np.minimum.reduceat(clearance, starts)
    stable = least > tol
    exit_edge = np.minimum.reduceat(np.where(clearance == least[edge_facet], local, sizes.max()), starts)
    across = np.concatenate(facets.neighbours)[starts + exit_edge]
    rolls_onto = np.where(stable, np.arange(n_facets), across)

    # follow each roll chain to its stable end; heights fall strictly along a chain, so a cycle is a bug
    final = rolls_onto.copy()
    for _ in range(n_facets):
        final = rolls_onto[final]
    if not np.all(stable[final]):
        raise RuntimeError("stable_poses: a rolling chain did not end on a stable facet (please report this mesh)")
    probability = np.where(stable, np.bincount(final, weights=share, minlength=n_facets), 0.0)

    rounded_normals = np.round(normals, 6)
    order = np.lexsort((-rounded_normals[:, 2], -rounded_normals[:, 1], -rounded_normals[:, 0],
                        -np.round(share, 9), -np.round(probability, 9), ~stable))
    index_of = np.empty(n_facets, dtype=np.int64)
    index_of[order] = np.arange(n_facets)

    rotations = _rotations_to_minus_z(normals)
    transforms = np.tile(np.eye(4), (n_facets, 1, 1))
    transforms[:, :3, :3] = rotations
    transforms[:, :3, 3] = -(rotations @ com)
    transforms[:, 2, 3] = facets.offsets  # the rotated z of a point p is -normal.p: the support plane goes to z = 0

    poses = []
    for new, f in enumerate(order.tolist()):
        rotation, transform = rotations[f], transforms[f]
        poses.append(Pose(
            index=new, normal=_frozen_array(normals[f]), stable=bool(stable[f]),
            probability=float(probability[f]), facet_vertices=_frozen_array(points[facets.polygons[f]]),
            height=float(height[f]), rotation=_frozen_array(rotation), transform=_frozen_array(transform),
            area=float(area[f]), solid_angle=float(omega[f]),
            neighbours=_frozen_array(index_of[facets.neighbours[f]], dtype=np.int64),
            rolls_onto=int(index_of[rolls_onto[f]]), exit_edge=None if stable[f] else int(exit_edge[f]),
        ))
    return poses


def _edge_clearance(start: np.ndarray, end: np.ndarray, normal: np.ndarray, point: np.ndarray) -> np.ndarray:
    """Signed distance (mm, > 0 inside) of `point`, projected along `normal`, from the lines of polygon edges.

    start, end, normal: (e, 3), one row per edge of a polygon that is counter-clockwise about its normal;
    point: (3,). Returns (e,)."""
    inward = np.cross(normal, end - start)  # in the facet's plane, pointing into a CCW polygon
    inward /= np.linalg.norm(inward, axis=1, keepdims=True)
    return np.einsum("ij,ij->i", point - start, inward)


def adjacent_poses(mesh: trimesh.Trimesh, com: np.ndarray, poses: list[Pose] | None = None) -> list[dict]:
    """Every pair of poses whose facets share a hull edge, with the rotation between them.

    poses: the list from `stable_poses(mesh, com)` (computed when None).
    Returns dicts, sorted by (pose_a, pose_b) with pose_a < pose_b:
        pose_a, pose_b: pose indices; edge_a, edge_b: the edge's index in each facet's vertex order;
        edge: (2, 3) endpoints in mm, mesh frame, in pose_a's counter-clockwise order;
        angle_deg: rotation about the edge taking one facet onto the table in place of the other
            (180 deg minus the dihedral angle = the angle between the outward normals);
        stable: (pose_a stable, pose_b stable).
    """
    if poses is None:
        poses = stable_poses(mesh, com)
    pairs = []
    for pose in poses:
        for j, other in enumerate(pose.neighbours.tolist()):
            if other <= pose.index:
                continue
            back = int(np.flatnonzero(poses[other].neighbours == pose.index)[0])
            k = len(pose.facet_vertices)
            cos = float(np.clip(pose.normal @ poses[other].normal, -1.0, 1.0))
            pairs.append({
                "pose_a": pose.index, "pose_b": int(other), "edge_a": j, "edge_b": back,
                "edge": np.array([pose.facet_vertices[j], pose.facet_vertices[(j + 1) % k]]),
                "angle_deg": float(np.degrees(np.arccos(cos))),
                "stable": (pose.stable, poses[other].stable),
            })
    return sorted(pairs, key=lambda p: (p["pose_a"], p["pose_b"]))


# ---------------------------------------------------------------------------------------------------------------
# the planar problem


def planar_problem(mesh: trimesh.Trimesh, com: np.ndarray, initial_pose: int, target_pose: int | None = None,
                   toppling_edge: int | None = None) -> PlanarProblem:
    """Reduce toppling a mesh part from one stable pose over one facet edge to the paper's planar problem.

    initial_pose: index of a stable pose (from `stable_poses(mesh, com)`).
    target_pose: a pose whose facet shares an edge with the initial facet: the part tips over that edge, and
        `target_angle` is the rotation that lands it.
    toppling_edge: instead of target_pose, the edge's index in the initial facet's vertex order (counter-
        clockwise about its outward normal); target_angle is then None (choose one below `landing_angle`).

    Frame (module docstring): the resting facet on z = 0, the pivot edge on the Y axis and the facet towards +X,
    y = 0 the mid-plane; the part tips counter-clockwise in XZ (towards -X). The outline is the 2D convex hull of
    all mesh vertices projected along Y, counter-clockwise from the pivot (0, 0). Points within the hull
    tolerance of z = 0 or of the pivot are snapped onto them, so e1 lies exactly on z = 0 and C at the origin.
    """
    mesh = _check_mesh(mesh)
    poses = stable_poses(mesh, com)
    com = np.asarray(com, dtype=np.float64)
    initial = _pose_index(initial_pose, len(poses), "initial_pose")
    pose = poses[initial]
    if not pose.stable:
        stable_ids = [p.index for p in poses if p.stable]
        raise ValueError(f"initial_pose: pose {initial} is not stable (the part cannot rest on it); "
                         f"choose one of the stable poses {stable_ids}")
    if (target_pose is None) == (toppling_edge is None):
        raise ValueError("target_pose/toppling_edge: give exactly one of them (the pose to tip onto, or the "
                         "edge of the initial facet to tip over)")
    neighbours = pose.neighbours.tolist()
    if target_pose is not None:
        target = _pose_index(target_pose, len(poses), "target_pose")
        if target not in neighbours:
            raise ValueError(f"target_pose: pose {target} shares no edge with initial pose {initial}; "
                             f"its neighbours are {sorted(set(neighbours))}")
        edge = neighbours.index(target)
    else:
        target = None
        edge = _pose_index(toppling_edge, len(neighbours), "toppling_edge")
    landing = neighbours[edge]

    k = len(pose.facet_vertices)
    a, b = pose.facet_vertices[edge], pose.facet_vertices[(edge + 1) % k]
    z_axis = -pose.normal
    y_axis = (b - a) / np.linalg.norm(b - a)
    # Y runs along the edge, signed so that X = Y x Z points from the edge into the facet
    centroid = pose.facet_vertices.mean(axis=0)
    if np.cross(y_axis, z_axis) @ (centroid - a) < 0:
        y_axis = -y_axis
    x_axis = np.cross(y_axis, z_axis)
    rotation = np.array([x_axis, y_axis, z_axis])

    rotated = mesh.vertices @ rotation.T
    y_min, y_max = rotated[:, 1].min(), rotated[:, 1].max()
    offset = -np.array([a @ x_axis, 0.5 * (y_min + y_max), rotated[:, 2].min()])
    transform = np.eye(4)
    transform[:3, :3] = rotation
    transform[:3, 3] = offset
    planar = rotated + offset

    tol = hull_tolerance(mesh.vertices)
    xz = planar[:, [0, 2]].copy()
    on_table = np.abs(xz[:, 1]) <= tol
    xz[on_table, 1] = 0.0
    xz[on_table & (np.abs(xz[:, 0]) <= tol), 0] = 0.0
    outline = xz[_convex_hull_2d(xz, tol)]
    pivot = np.flatnonzero((outline[:, 1] == 0.0) & (outline[:, 0] == 0.0))
    if len(pivot) != 1:
        raise RuntimeError("planar_problem: the pivot is not a single outline vertex (please report this mesh)")
    outline = np.roll(outline, -int(pivot[0]), axis=0)

    com_planar = rotation @ com + offset
    angle = float(np.arccos(np.clip(pose.normal @ poses[landing].normal, -1.0, 1.0)))
    return PlanarProblem(
        outline=_frozen_array(outline), com=_frozen_array(com_planar[[0, 2]]), thickness=float(y_max - y_min),
        y_range=(float(planar[:, 1].min()), float(planar[:, 1].max())), transform=_frozen_array(transform),
        target_angle=angle if target is not None else None, initial_pose=initial, target_pose=target,
        toppling_edge=edge, landing_pose=int(landing), landing_angle=angle, com_3d=_frozen_array(com_planar),
        pivot_edge=_frozen_array([a, b]),
    )


def posed_mesh(mesh: trimesh.Trimesh, transform: np.ndarray) -> trimesh.Trimesh:
    """A copy of `mesh` moved by the (4, 4) rigid transform (a rotation, or a mirror: winding is kept outward).

    Use it with PlanarProblem.transform (or Pose.transform) to place the part in the planar (or table) frame.
    Raises ValueError when `transform` is not a finite (4, 4) orthogonal transform.
    """
    mesh = _check_mesh(mesh)
    matrix = np.asarray(transform, dtype=np.float64)
    if matrix.shape != (4, 4) or not np.all(np.isfinite(matrix)):
        raise ValueError(f"transform: expected a finite (4, 4) matrix, got shape {matrix.shape}")
    linear = matrix[:3, :3]
    if not np.allclose(matrix[3], [0, 0, 0, 1]) or not np.allclose(linear.T @ linear, np.eye(3), atol=1e-9):
        raise ValueError("transform: not rigid (its 3x3 block must be orthogonal and its last row [0, 0, 0, 1]); "
                         "pass PlanarProblem.transform or Pose.transform")
    return mesh.copy().apply_transform(matrix)


# ---------------------------------------------------------------------------------------------------------------
# argument checks


def _positive_finite(value, name: str, fix: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name}: expected a number, got {value!r}; {fix}")
    value = float(value)
    if not np.isfinite(value) or value <= 0:
        raise ValueError(f"{name}: must be a positive finite number, got {value!r}; {fix}")
    return value


def _pose_index(value, count: int, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name}: expected an integer index, got {value!r}")
    if not 0 <= value < count:
        raise ValueError(f"{name}: {value} is out of range; valid indices are 0 to {count - 1}")
    return int(value)


def _check_mesh(mesh) -> trimesh.Trimesh:
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise ValueError("mesh: expected a non-empty trimesh.Trimesh; load it with jawgen.mesh.load_mesh")
    return mesh


def _check_com(mesh: trimesh.Trimesh, com, facets: _Facets | None = None) -> np.ndarray:
    """The COM as a (3,) float array, checked to lie strictly inside the convex hull (by more than the tolerance)."""
    com = np.asarray(com, dtype=np.float64)
    if com.shape != (3,) or not np.all(np.isfinite(com)):
        raise ValueError(f"com: expected 3 finite coordinates [x, y, z] in mm, got {np.asarray(com).tolist()}")
    if facets is None:
        facets = _merged_facets(mesh.vertices)
    beyond = float((facets.normals @ com - facets.offsets).max())
    if beyond > -facets.tol:
        raise ValueError(
            f"com: {com.tolist()} lies outside the part's convex hull or on it ({beyond:+.3g} mm from its "
            "surface); give the centre of mass in the mesh file's frame and units, or omit `com` to use the "
            "mesh centroid"
        )
    return com


# ----------------------------------------------------------------------------------------------------------------
# part files with `mesh = ...` (called by jawgen.part.part_from_dict)

def part_fields(data: dict, base) -> dict:
    """Reduce a mesh part-file table to its planar problem, in the part's units.

    Fields: `mesh` (path relative to the part file, inside its folder), `units`, `density` (g/cm³) or `com`
    ([x, y, z] in units), optional `use_hull`, `initial_pose` (default: the most probable stable pose),
    `target_pose` or `toppling_edge`.  Returns {"outline", "com", "thickness"} (part units) plus "problem"
    (PlanarProblem, mm), "mesh" (the loaded mesh, mm), "poses", "path".  Errors name the field (PartError).
    """
    import warnings

    with warnings.catch_warnings(), np.errstate(all="ignore"):
        # a malformed mesh makes numpy warn on the way to the error we raise: the error is the message
        warnings.simplefilter("ignore")
        return _part_fields(data, base)


def _part_fields(data: dict, base) -> dict:
    from .part import UNITS_MM, PartError

    def fail(exc):
        msg = str(exc)
        field = msg.split(":", 1)[0] if ":" in msg and " " not in msg.split(":", 1)[0] else "mesh"
        text = msg.split(":", 1)[1].strip() if field != "mesh" or msg.startswith("mesh:") else msg
        return PartError(field, text)

    raw = data["mesh"]
    if not isinstance(raw, str) or not raw.strip():
        raise PartError("mesh", f"must be a file path (a string), got {raw!r}")
    base = Path(base) if base is not None else Path.cwd()
    if "\0" in raw or len(raw.encode("utf-8")) > 1024:
        raise PartError("mesh", "is not a usable file path (a NUL byte or over 1024 bytes); give the mesh file's "
                                "path relative to the part file")
    try:
        path = (base / raw).resolve() if not Path(raw).is_absolute() else Path(raw).resolve()
    except (OSError, ValueError) as exc:
        raise PartError("mesh", f"{raw!r} is not a usable path ({exc}); give the mesh file's path relative to the "
                                f"part file")
    try:
        path.relative_to(base.resolve())
    except ValueError:
        raise PartError("mesh", f"{raw!r} points outside the part file's folder {base}; keep meshes beside the "
                                f"part file (e.g. meshes/part.stl)")
    scale = UNITS_MM[data["units"]]
    use_hull = data.get("use_hull", False)
    if not isinstance(use_hull, bool):
        raise PartError("use_hull", f"must be true or false, got {use_hull!r}")
    if "density" not in data and "com" not in data:
        raise PartError("density", "a mesh part needs `density` (g/cm^3) or `com` ([x, y, z] in the part's units)")
    try:
        mesh = load_mesh(path, scale=scale, use_hull=use_hull)
        com = data.get("com")
        if com is not None:
            if not isinstance(com, list) or len(com) != 3 or any(
                    isinstance(c, bool) or not isinstance(c, (int, float)) for c in com):
                raise PartError("com", f"a mesh part's com must be [x, y, z] numbers, got {com!r}")
            com = np.asarray(com, float) * scale
        density = data.get("density")
        if density is not None:
            density = _positive_finite(density, "density", "give the material density in g/cm^3")
        mp = mass_properties(mesh, density=density, com=com)
        poses = stable_poses(mesh, mp.com)
        initial = data.get("initial_pose")
        if initial is None:
            initial = next(p.index for p in poses if p.stable)
        target_pose, edge = data.get("target_pose"), data.get("toppling_edge")
        if target_pose is None and edge is None:
            raise PartError("toppling_edge", "a mesh part needs `target_pose` (a pose from `jawgen poses`) or "
                                             "`toppling_edge` (an edge of the initial pose's facet)")
        pp = planar_problem(mesh, mp.com, initial, target_pose=target_pose, toppling_edge=edge)
    except PartError:
        raise
    except ValueError as exc:
        raise fail(exc) from None
    return {"outline": (pp.outline / scale).tolist(), "com": (pp.com / scale).tolist(),
            "thickness": float(pp.thickness / scale), "problem": pp, "mesh": mesh, "poses": poses, "path": str(path),
            "mass": mp}
