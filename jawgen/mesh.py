"""3D mesh parts: loading, mass properties, exact stable poses and the planar toppling problem.

A part given as a triangle mesh enters the planar pipeline through its convex hull: the part rests on a facet
of the hull, tips over an edge of that facet, and while it turns about that edge the only thing the table and
the jaws see is the hull projected along the edge (the support function of a solid in any direction
perpendicular to the edge depends only on its projection). So the 3D problem reduces exactly to the 2D one of
the paper (compensatory-grasping, Sections 3-4, Figures 2-3): an outline in the XZ plane, a COM and a
thickness.

Conventions (see docs/meshes.md for the full statement):

- Lengths are millimetres after `scale` (mm per file unit) is applied; angles are radians except where a name
  ends in ``_deg``. Arrays are float64.
- Facets are the coplanar-merged facets of the convex hull: every hull triangle whose three vertices lie
within
  `tol` of one supporting plane belongs to that one facet (a polygon). `tol` is 1e-6 times the diagonal of the
  mesh's bounding box.
- A facet's vertices are listed counter-clockwise about its outward normal (seen from outside the part, the
  winding of the mesh's own triangles); edge k runs from vertex k to vertex k+1 (mod k).
- A pose is stable when the COM, projected along the facet normal onto the facet's plane, lies strictly inside
  the facet polygon: at least `tol` inside every edge. A COM on an edge is marginal and counted unstable.
- Planar frame (`planar_problem`): Z up (the resting facet lies on z = 0, the part above it), the pivot edge
is
  the Y axis (x = 0, z = 0), the resting facet extends towards +X from it, y = 0 is the mid-plane of the
  part's extent along Y. X = Y x Z (right-handed, det = +1). The part tips counter-clockwise as seen with X
  right and Z up, i.e. the viewer stands on -Y looking towards +Y; as a 3D rotation by theta that is the
  right-handed rotation about -Y, (x, z) -> (x cos theta - z sin theta, x sin theta + z cos theta): the right
  side rises and the part falls towards -X, the paper's case.
"""

from __future__ import annotations

import math
import os
import re
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from . import step_mesh
from .constants import tol
from .errors import UNITS_MM, MeshError, MissingExtra, PartError

if TYPE_CHECKING:  # trimesh and scipy.spatial cost seconds to import: the functions that use them do
    import trimesh

__all__ = [
    "MassProperties",
    "Pose",
    "PlanarProblem",
    "load_mesh",
    "missing_module",
    "mass_properties",
    "stable_poses",
    "adjacent_poses",
    "planar_problem",
    "posed_mesh",
    "hull_tolerance",
    "Repair",
    "repair_mesh",
    "load_mesh_repaired",
    "MeshInput",
    "mesh_input",
    "pose_groups",
]

# Relative tolerance (times the bounding-box diagonal) for coplanarity, collinearity and strict insideness
# (jawgen.constants, where its value is explained).
_REL_TOL = tol.mesh_hull_rel
_DOT_GUARD = tol.facet_dot_guard     # merge_hull_triangles' `tol` argument is the hull's, a length


# ------------------------------------------------------------------------------------------------------------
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
    rotation: (3, 3) rotation (det +1) taking the mesh frame into a table frame in which this facet is
    horizontal
        with outward normal -Z (the minimal rotation taking `normal` to -Z).
    transform: (4, 4) `rotation` plus a translation: the facet on z = 0, the COM above the origin.
    area: facet area, mm^2.
    solid_angle: solid angle the facet subtends from the COM, steradian (all facets sum to 4 pi).
    neighbours: (k,) index of the facet across edge j (facet_vertices[j] -> facet_vertices[j+1]).
    rolls_onto: the facet this one rolls onto when unstable (across its exit edge); its own index when stable.
    exit_edge: index of the edge it rolls over when unstable, else None.
    depth: mm, the largest distance of the facet's points below its support plane (0 up to rounding; up to the
        tessellation's chordal error for a facet merged by `flatness_deg`).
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
    depth: float = 0.0


@dataclass(frozen=True, eq=False)
class PlanarProblem:
    """The planar toppling problem of a mesh part (the paper's 2D model), in the planar frame (module
    docstring).

    outline: (n, 2) convex outline in the XZ plane, mm, counter-clockwise, starting at the pivot C = v1 = (0,
    0)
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


# ------------------------------------------------------------------------------------------------------------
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
    return load_mesh_repaired(path, scale=scale, use_hull=use_hull, repair=False)[0]


def missing_module(exc: ModuleNotFoundError) -> str | None:
    """The top-level package a ModuleNotFoundError is about: `exc.name`, or the name in its message when the
    raiser left `name` unset (trimesh re-raises "No module named 'lxml'" for a 3MF that way), else None."""
    found = exc.name or (re.search(r"No module named '([^']+)'", str(exc)) or [None, None])[1]
    return found.split(".")[0] if found else None


def load_mesh_repaired(path: str | os.PathLike, scale: float = 1.0, use_hull: bool = False,
                       repair: bool = False, max_change: float = 0.05) -> tuple[trimesh.Trimesh,
                                                                                Repair | None]:
    """`load_mesh`, and with `repair` a mesh that is not watertight is repaired (`repair_mesh`) instead of
    refused.

    Returns (mesh, the Repair made or None); the other arguments and errors are `load_mesh`'s (a repair that
    fails or changes the mesh by more than `max_change` is a ValueError naming `mesh`, with the numbers).
    """
    scale = _positive_finite(scale, "scale", "give the mesh's units as millimetres per unit, e.g. 25.4 for "
                                             "inches")
    path = Path(path)
    try:
        exists = "\0" not in str(path) and path.is_file()
    except (OSError, ValueError):
        exists = False
    if not exists:
        raise MeshError("mesh", f"file not found: {str(path)!r}; fix the `mesh` path (relative to the part "
                                "file)")
    import trimesh

    loaded = _read_mesh_file(path, scale)
    mesh = trimesh.Trimesh(vertices=np.asarray(loaded.vertices, dtype=np.float64) * scale,
                           faces=np.asarray(loaded.faces), process=True)
    mesh, made = _watertight(mesh, path.name, use_hull=use_hull, repair=repair, max_change=max_change)
    _orient_outward(mesh, path.name)
    return mesh, made


def _read_mesh_file(path: Path, scale: float):
    """The triangle mesh (a trimesh.Trimesh, file units; a STEP file tessellated at `scale` mm per unit)
    read from `path`, or a MeshError naming `mesh` that says why it cannot be read and what to give."""
    import trimesh

    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):   # garbage files: the error below says it
            warnings.simplefilter("ignore")
            # a STEP file is tessellated by OCP (jawgen.step_mesh, the [cad] extra), anything else by trimesh
            loaded = (step_mesh.load_step(path, scale) if path.suffix.lower() in step_mesh.STEP_SUFFIXES
                      else trimesh.load(str(path)))
    except MissingExtra as exc:  # a STEP file without OCP: the message names the extra that installs it
        raise MeshError("mesh", f"reading {path.name!r}: {exc}; or convert the mesh to STL") from exc
    except ModuleNotFoundError as exc:
        package = missing_module(exc)
        raise MeshError("mesh",
            f"reading {path.name!r} needs " + (f"the Python package '{package}'" if package else str(exc))
            + "; install it or convert the mesh to STL"
        ) from exc
    except Exception as exc:  # trimesh raises many types for malformed files
        raise MeshError("mesh",
            f"could not read {str(path)!r} ({type(exc).__name__}: {exc}); give an STL, OBJ, PLY or 3MF file"
        ) from exc

    if isinstance(loaded, trimesh.Scene):
        loaded = loaded.to_mesh() if len(loaded.geometry) else trimesh.Trimesh()
    if not isinstance(loaded, trimesh.Trimesh):
        raise MeshError("mesh",
            f"{path.name!r} holds no triangle mesh (got {type(loaded).__name__}); give a closed surface mesh"
        )
    if len(loaded.faces) == 0 or len(loaded.vertices) < 4:
        raise MeshError("mesh", f"{path.name!r} is empty or unreadable (no triangles); give a closed surface "
                                "mesh")
    return loaded


def _watertight(mesh, name: str, *, use_hull: bool, repair: bool, max_change: float) -> tuple:
    """(mesh, Repair or None): `mesh`'s convex hull with `use_hull`, the mesh repaired (`repair_mesh`) with
    `repair` when it is not watertight, else the mesh itself, or a MeshError when it is not watertight."""
    made = None
    if use_hull:
        try:
            mesh = _hull_mesh(mesh.vertices)
        except ValueError as exc:
            raise MeshError("mesh", f"{name!r}: {exc}") from exc
    elif not mesh.is_watertight and repair:
        mesh, made = repair_mesh(mesh, max_change=max_change, name=name)
    elif not mesh.is_watertight:
        raise MeshError("mesh",
            f"{name!r} is not watertight ({_open_edges(mesh)} open edges); set `repair = true` "
            "(`--repair` on the command line: pymeshfix closes the holes and reports what it changed), "
            "repair it in CAD, or set `use_hull = true` to use its convex hull"
        )
    return mesh, made


def _orient_outward(mesh, name: str) -> None:
    """Make `mesh`'s triangles consistently and outward oriented (in place), or raise a MeshError when they
    cannot be, or when the mesh encloses no volume (a sheet)."""
    import trimesh

    if not mesh.is_winding_consistent:
        # a flipped triangle makes the volume and the COM wrong without any other sign: repair, or refuse
        trimesh.repair.fix_winding(mesh)
        if not mesh.is_winding_consistent:
            raise MeshError("mesh", f"{name!r} has inconsistently oriented triangles that cannot be "
                                    "repaired; "
                             "fix the mesh or set `use_hull = true`")
    if mesh.volume < 0:
        mesh.invert()  # inside-out winding: the solid is still well defined
    diagonal = float(np.linalg.norm(np.ptp(mesh.vertices, axis=0)))
    if not np.isfinite(mesh.volume) or not mesh.volume > tol.mesh_volume_rel * diagonal**3:
        raise MeshError("mesh",
            f"{name!r} encloses no volume ({mesh.volume:.3g} mm^3); give a closed solid, not a sheet"
        )


@dataclass(frozen=True)
class Repair:
    """What `repair_mesh` changed. Volumes in mm^3 (an open mesh's volume is the divergence-theorem sum over
    its triangles, exact when the holes are small); bodies are edge-connected components."""

    open_edges_before: int
    open_edges_after: int
    bodies_before: int
    bodies_dropped: int
    triangles_before: int
    triangles_after: int
    volume_before: float
    volume_after: float

    def describe(self) -> str:
        return (f"closed {self.open_edges_before - self.open_edges_after} of {self.open_edges_before} open "
                f"edges, dropped {self.bodies_dropped} of {self.bodies_before} bodies, kept "
                f"{self.triangles_after} of {self.triangles_before} triangles (as re-triangulated), volume "
                f"{self.volume_before:.6g} -> {self.volume_after:.6g} mm^3")


def _open_edges(mesh: trimesh.Trimesh) -> int:
    """Edges used by exactly one triangle (a hole's rim)."""
    return int(np.count_nonzero(np.bincount(mesh.edges_unique_inverse) == 1))


def _open_volume(body: trimesh.Trimesh) -> float:
    """|volume| (mm^3) of a body by the divergence theorem about its own centroid (for an open body the sum
    depends on that point; the centroid keeps a small hole's missing cone small)."""
    moved = body.copy()
    moved.apply_translation(-moved.vertices.mean(axis=0))
    return abs(float(moved.volume))


def repair_mesh(mesh: trimesh.Trimesh, max_change: float = 0.05, name: str = "the mesh"
                ) -> tuple[trimesh.Trimesh, Repair]:
    """Close the holes of a mesh that is not watertight, body by body, with pymeshfix (MeshFix, Attene 2010).

    Each edge-connected body that is not watertight is repaired on its own (MeshFix keeps one component, so
    repairing the whole at once would drop every other body); a body that does not come back watertight is
    dropped. Refused (ValueError naming `mesh`, with the numbers) when the repair drops a body, or changes the
    volume or the triangle count by more than `max_change` (a fraction): a repair that large is guessing the
    part. Returns (the repaired mesh, mm; the Repair). Needs pymeshfix: pip install -e '.[mesh]'.
    """
    import trimesh

    try:
        import pymeshfix
    except ImportError:
        raise MeshError("mesh", f"repairing {name!r} needs pymeshfix: pip install -e '.[mesh]' (in a source "
                                "tree) "
                         "or pip install 'jawgen[mesh]'; or set `use_hull = true`") from None
    bodies = mesh.split(only_watertight=False)
    kept, dropped = [], 0
    for body in bodies:
        if body.is_watertight:
            kept.append(body)
            continue
        fix = pymeshfix.MeshFix(np.asarray(body.vertices, float), np.asarray(body.faces, np.int32))
        fix.repair()
        fixed = trimesh.Trimesh(vertices=np.asarray(fix.points), faces=np.asarray(fix.faces), process=True)
        if len(fixed.faces) and fixed.is_watertight:
            kept.append(fixed)
        else:
            dropped += 1
    repaired = trimesh.util.concatenate(kept) if kept else trimesh.Trimesh()
    made = Repair(
        open_edges_before=_open_edges(mesh), open_edges_after=_open_edges(repaired) if kept else 0,
        bodies_before=len(bodies), bodies_dropped=dropped, triangles_before=len(mesh.faces),
        triangles_after=len(repaired.faces), volume_before=sum(_open_volume(body) for body in bodies),
        volume_after=abs(float(repaired.volume)) if kept else 0.0)
    volume_change = abs(made.volume_after - made.volume_before) / max(made.volume_before, tol.divisor_floor)
    # holes add
    triangle_change = max(made.triangles_before - made.triangles_after, 0) / made.triangles_before
    if dropped or not kept or volume_change > max_change or triangle_change > max_change:
        raise MeshError("mesh", f"the repair of {name!r} changes it too much to trust ({made.describe()}; "
                         f"allowed: no body dropped, volume and triangles within {max_change:.0%}); repair "
                         "it in CAD, or set `use_hull = true` to use its convex hull")
    return repaired, made


def _hull_mesh(vertices: np.ndarray) -> trimesh.Trimesh:
    """Convex hull of points as a watertight, outward-wound trimesh (raises ValueError when it is flat)."""
    import trimesh
    from scipy.spatial import ConvexHull, QhullError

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


# ------------------------------------------------------------------------------------------------------------
# the convex hull and its merged facets


def hull_tolerance(vertices: np.ndarray) -> float:
    """Geometric tolerance (mm) used for coplanarity and strict insideness: 1e-6 x the bounding-box
    diagonal."""
    vertices = np.asarray(vertices, dtype=np.float64)
    return _REL_TOL * max(float(np.linalg.norm(np.ptp(vertices, axis=0))), tol.mesh_scale_floor)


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


def _merged_facets(vertices: np.ndarray, flatness_deg: float = 0.0) -> _Facets:
    """Convex hull of `vertices` with coplanar triangles merged into polygon facets; with flatness_deg > 0
    also the hull triangles whose normals lie within flatness_deg of the seed triangle's (a face of a CAD
    export whose tessellation is flat to its chordal error, not to 1e-6 of the part's size)."""
    from scipy.spatial import ConvexHull, QhullError

    vertices = np.asarray(vertices, dtype=np.float64)
    tol = hull_tolerance(vertices)
    try:
        hull = ConvexHull(vertices)
    except (QhullError, ValueError) as exc:
        raise MeshError("mesh",
                        "its vertices are flat or degenerate (no 3D convex hull); give a solid") from exc
    point_ids = hull.vertices
    points = vertices[point_ids]
    remap = np.full(len(vertices), -1)
    remap[point_ids] = np.arange(len(point_ids))
    triangles = remap[hull.simplices]
    tri_normals = hull.equations[:, :3]
    tri_pts = points[triangles]
    tri_area = 0.5 * np.linalg.norm(np.cross(tri_pts[:, 1] - tri_pts[:, 0], tri_pts[:, 2] - tri_pts[:, 0]),
                                    axis=1)

    triangle_facet = merge_hull_triangles(tri_normals, tri_pts, hull.neighbors, tri_area, tol, flatness_deg)
    n_facets = int(triangle_facet.max()) + 1

    # area-weighted mean normal of each group: the best plane through slightly noisy coplanar points
    weighted = np.zeros((n_facets, 3))
    np.add.at(weighted, triangle_facet, tri_normals * tri_area[:, None])
    normals = weighted / np.linalg.norm(weighted, axis=1, keepdims=True)
    offsets = _support_values(points, normals)

    # qhull leaves triangles unoriented: wind each counter-clockwise about its outward normal
    winding = np.einsum("ij,ij->i", np.cross(tri_pts[:, 1] - tri_pts[:, 0], tri_pts[:, 2] - tri_pts[:, 0]),
                        tri_normals)
    oriented = np.where((winding < 0)[:, None], triangles[:, ::-1], triangles)
    polygons, neighbours = _facet_polygons(oriented, triangle_facet, n_facets, points, tol)
    return _Facets(points=points, tol=tol, normals=normals, offsets=offsets, polygons=polygons,
                   neighbours=neighbours, triangles=triangles, triangle_facet=triangle_facet)


def merge_hull_triangles(normals: np.ndarray, triangle_points: np.ndarray, across_edge: np.ndarray,
                         area: np.ndarray, tol: float, flatness_deg: float = 0.0) -> np.ndarray:
    """(t,) int facet label of each convex-hull triangle: coplanar triangles merged into facets.

    normals: (t, 3) unit outward triangle normals; triangle_points: (t, 3, 3) mm, each triangle's corners;
    across_edge: (t, 3) the triangle across each edge (qhull's `neighbors`); area: (t,) mm^2; tol: mm.
    Region growing, largest triangles first (ties by index): a triangle joins its neighbour's facet when its
    normal makes a positive dot with the seed triangle's and its three corners lie within tol of the seed's
    plane, or (flatness_deg > 0) its normal lies within flatness_deg of the seed's (a face of a CAD export
    tessellated flat to its chordal error, not to 1e-6 of the part's size). A face of a convex polytope is one
    supporting plane's contact, and qhull triangulates it into an edge-connected patch, so growing across
    shared edges finds all of it. Labels count from 0 in seed order.

    The loop runs on Python floats (a numpy scalar costs ~1 us a test: 3.5 s on a 30,000-triangle capsule,
    now ~0.1 s), with the same arithmetic as the numpy loop it replaced, so the facets are the same
    (tests/test_mesh.py compares it with that loop on random and curved meshes).
    """
    normals = np.asarray(normals, dtype=np.float64)
    cos_flat = math.cos(math.radians(flatness_deg)) if flatness_deg > 0 else 2.0   # 2: never by angle alone
    nrm = normals.tolist()
    corners = np.asarray(triangle_points, dtype=np.float64).tolist()
    across = np.asarray(across_edge).tolist()
    label = [-1] * len(nrm)
    n_facets = 0
    for seed in np.argsort(-np.asarray(area), kind="stable").tolist():
        if label[seed] >= 0:
            continue
        sx, sy, sz = nrm[seed]
        (px, py, pz), _, _ = corners[seed]
        d = sx * px + sy * py + sz * pz
        label[seed] = n_facets
        stack = [seed]
        while stack:
            for other in across[stack.pop()]:
                if label[other] >= 0:
                    continue
                ox, oy, oz = nrm[other]
                dot = ox * sx + oy * sy + oz * sz
                if abs(dot) <= _DOT_GUARD or abs(dot - cos_flat) <= _DOT_GUARD:
                    dot = float(normals[other] @ normals[seed])
                if dot <= 0.0:
                    continue
                if not dot >= cos_flat:   # (`not`: a NaN fails every test, as in the numpy loop)
                    (ax, ay, az), (bx, by, bz), (cx, cy, cz) = corners[other]
                    if not (abs(sx * ax + sy * ay + sz * az - d) <= tol
                            and abs(sx * bx + sy * by + sz * bz - d) <= tol
                            and abs(sx * cx + sy * cy + sz * cz - d) <= tol):
                        continue
                label[other] = n_facets
                stack.append(other)
        n_facets += 1
    return np.array(label, dtype=np.int64)


def _support_values(points: np.ndarray, normals: np.ndarray, rows: int = 8) -> np.ndarray:
    """(f,) max over the (m, 3) points of points @ normal for each (f, 3) unit normal (mm), `rows` normals a
    product: the whole (m, f) product at once was 1.8 GB and ~3.7 s on a 30,000-triangle capsule's 15,000
    points and facets (a GEMM of inner size 3 runs badly on shared cores), blocks of 8 take 0.26 s. The same
    numbers as the whole product (tests/test_mesh.py checks the heights of generated curved meshes)."""
    transposed = np.ascontiguousarray(np.asarray(points, dtype=np.float64).T)
    if not len(normals):
        return np.zeros(0)
    return np.concatenate([(normals[i:i + rows] @ transposed).max(axis=1)
                           for i in range(0, len(normals), rows)])


def _facet_polygons(oriented: np.ndarray, triangle_facet: np.ndarray, n_facets: int, points: np.ndarray,
                    tol: float) -> tuple[list, list]:
    """Each facet's polygon and the facet across each of its edges, from the topology of the hull triangles.

    oriented: (t, 3) hull triangles wound counter-clockwise about their outward normal; triangle_facet: (t,).
    A facet's boundary is the loop of its triangles' edges whose other side belongs to another facet, walked
    in the triangles' winding (counter-clockwise about the normal). Its corners are the loop vertices where
    the facet across changes: on a convex polytope two faces share one straight edge, so a vertex between two
    boundary edges with the same neighbour lies on that edge (a collinear point, not a corner). Being
    topological, this pairs every edge with exactly one neighbour however close to collinear a fine
    tessellation's corners are (a 2D hull with a distance tolerance dropped such corners and lost the
    pairing). Returns (polygons, neighbours): lists of (k,) int arrays, polygon[j] -> polygon[j + 1] bordering
    neighbours[j]; each polygon starts at its lexicographically smallest corner (rounded to tol / 10).
    """
    # every directed edge (p, q), (q, r), (r, p) of the triangles and its facet; the reverse edge (q, p) is
    # its neighbour's, found by sorting the edges' keys p * n + q
    oriented = np.asarray(oriented, dtype=np.int64)
    start, end = oriented.reshape(-1), np.roll(oriented, -1, axis=1).reshape(-1)
    facet = np.repeat(np.asarray(triangle_facet, dtype=np.int64), 3)
    n_points = int(oriented.max()) + 1
    keys = start * n_points + end
    order = np.argsort(keys, kind="stable")
    sorted_keys = keys[order]
    reverse = order[np.minimum(np.searchsorted(sorted_keys, end * n_points + start), len(keys) - 1)]
    if np.any(sorted_keys[1:] == sorted_keys[:-1]) or np.any(keys[reverse] != end * n_points + start):
        raise MeshError("mesh", "its convex hull is not a closed manifold of triangles (an edge without or "
                                "with two twins); repair or simplify the mesh")
    across_of = facet[reverse]
    boundary = np.flatnonzero(across_of != facet)
    # per facet: boundary vertex -> (next vertex, facet across)
    loops: list[dict] = [{} for _ in range(n_facets)]
    for a, b, f, across in zip(start[boundary].tolist(), end[boundary].tolist(), facet[boundary].tolist(),
                               across_of[boundary].tolist(), strict=True):
        loops[f][a] = (b, across)
    corner_ids, side_ids = [], []
    for loop in loops:
        start = min(loop)
        walk, across = [start], [loop[start][1]]
        while True:
            nxt, g = loop[walk[-1]]
            if nxt == start:
                break
            if len(walk) > len(loop):
                raise MeshError("mesh", "its convex hull has a facet whose boundary is not one loop; repair "
                                        "or simplify the mesh")
            walk.append(nxt)
            across.append(loop[nxt][1])
        corner = [j for j in range(len(walk)) if across[j] != across[j - 1]]
        if len(corner) < 3:
            raise MeshError("mesh", "its convex hull has a facet with fewer than 3 neighbours (degenerate "
                                    "slivers near the tolerance); repair or simplify the mesh")
        corner_ids.append([walk[j] for j in corner])
        side_ids.append([across[j] for j in corner])
    # each polygon's lexicographically smallest corner, all facets in one stable sort (first of equal keys)
    sizes = np.array([len(c) for c in corner_ids], dtype=np.int64)
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    key = np.round(points[np.concatenate(corner_ids)] / (0.1 * tol))
    owner = np.repeat(np.arange(len(sizes)), sizes)
    order = np.lexsort((key[:, 2], key[:, 1], key[:, 0], owner))
    firsts = (order[starts] - starts).tolist()
    polygons = [np.array(c[k:] + c[:k], dtype=np.int64) for c, k in zip(corner_ids, firsts, strict=True)]
    neighbours = [np.array(c[k:] + c[:k], dtype=np.int64) for c, k in zip(side_ids, firsts, strict=True)]
    return polygons, neighbours


def _convex_hull_2d(points: np.ndarray, tol: float, keep: int | None = None) -> np.ndarray:
    """Indices of the convex hull of (n, 2) points, counter-clockwise (`keep`, a point id on the hull, is
    never dropped).

    Qhull gives the hull (robust to near-duplicate points); corners then within `tol` of a neighbour or of the
    line through their two neighbours are dropped, so collinear points along an edge and float noise never
    become corners.
    """
    from scipy.spatial import ConvexHull, QhullError

    points = np.asarray(points, dtype=np.float64)
    try:
        hull = list(ConvexHull(points).vertices)  # counter-clockwise in 2D
        if keep is not None and keep not in hull:
            raise RuntimeError("_convex_hull_2d: the point to keep is not on the hull (please report this "
                               "mesh)")
    except (QhullError, ValueError) as exc:
        raise MeshError("mesh",
                        "a hull facet is degenerate (its points are collinear); repair the mesh") from exc
    xy = dict(zip(hull, points[hull].tolist(), strict=True))
    changed = True
    while changed and len(hull) > 3:
        changed = False
        j = 0
        # the first failing corner is dropped; only its neighbours' tests change, so the scan resumes one back
        # (linear in the corners of a finely tessellated curve, where restarting from 0 was quadratic)
        while j < len(hull) and len(hull) > 3:
            if hull[j] == keep:
                j += 1
                continue
            (ox, oz), (ax, az), (ix, iz) = xy[hull[j - 1]], xy[hull[j]], xy[hull[(j + 1) % len(hull)]]
            length = math.hypot(ix - ox, iz - oz)
            # (a - o) x (i - o) / |i - o|: how far the corner a stands out of the chord o -> i
            bulge = (ax - ox) * (iz - oz) - (az - oz) * (ix - ox)
            if min(math.hypot(ax - ox, az - oz), math.hypot(ix - ax,
                                                            iz - az)) <= tol or bulge <= tol * length:
                del hull[j]
                changed = True
                j = max(j - 1, 0)
            else:
                j += 1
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
    degenerate = sin < tol.rotation_degenerate
    axis[degenerate] = [1.0, 0.0, 0.0]
    axis /= np.where(degenerate, 1.0, sin)[:, None]
    angle = np.arctan2(sin, cos)
    angle[degenerate] = np.where(cos[degenerate] > 0, 0.0, np.pi)
    k = np.zeros((len(normals), 3, 3))
    k[:, 0, 1], k[:, 0, 2], k[:, 1, 2] = -axis[:, 2], axis[:, 1], -axis[:, 0]
    k -= k.transpose(0, 2, 1)
    return (np.eye(3) + np.sin(angle)[:, None, None] * k
            + (1.0 - np.cos(angle))[:, None, None] * (k @ k))


# ------------------------------------------------------------------------------------------------------------
# stable poses


def _exit_edges(facets, com: np.ndarray, height: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(stable, exit_edge, rolls_onto), each (f,) over the merged facets: a facet is stable when the COM (3,)
    projected along its normal lies more than `facets.tol` inside every edge (height (f,): each facet's
    distance below the COM, mm); exit_edge is the local index of
    the edge it lies least inside of (farthest beyond), rolls_onto the facet across that edge (itself when
    stable). A facet whose exit edge leads to a neighbour no lower than itself rests too: the COM lies
    within `facets.tol` of that edge (marginal), and a roll cannot raise it, so the chain ends there (two
    such neighbours would otherwise roll onto each other; seen on a jittered slot). Edge j of facet f runs
    from polygons[f][j] to polygons[f][j + 1]; all edges are checked at once."""
    points, normals = facets.points, facets.normals
    n_facets = len(normals)
    sizes = np.array([len(p) for p in facets.polygons])
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    edge_facet = np.repeat(np.arange(n_facets), sizes)
    corner = np.concatenate(facets.polygons)
    local = np.arange(len(corner)) - starts[edge_facet]
    following = corner[starts[edge_facet] + (local + 1) % sizes[edge_facet]]
    clearance = _edge_clearance(points[corner], points[following], normals[edge_facet], com)
    least = np.minimum.reduceat(clearance, starts)
    stable = least > facets.tol
    exit_edge = np.minimum.reduceat(np.where(clearance == least[edge_facet], local, sizes.max()), starts)
    across = np.concatenate(facets.neighbours)[starts + exit_edge]
    stable |= height[across] >= height          # a roll from here would not lower the COM: a marginal rest
    rolls_onto = np.where(stable, np.arange(n_facets), across)
    return stable, exit_edge, rolls_onto


def _stable_probability(stable: np.ndarray, rolls_onto: np.ndarray, share: np.ndarray) -> np.ndarray:
    """(f,) resting probability of each facet: a stable facet collects its own share (f,) and that of every
    facet whose roll chain ends on it, an unstable one gets 0 (docs/meshes.md). Heights fall strictly along a
    chain, so a chain that does not end on a stable facet is a bug."""
    n_facets = len(stable)
    # each roll's end by pointer doubling: after k squarings final is rolls_onto applied 2^k times, and a
    # stable facet is its own roll, so 2^k >= n_facets steps reach every chain's end (log2 f passes, not f)
    final, steps = rolls_onto.copy(), 1
    while steps <= n_facets:
        final = final[final]
        steps *= 2
    if not np.all(stable[final]):
        raise RuntimeError("stable_poses: a rolling chain did not end on a stable facet (please report this "
                           "mesh)")
    return np.where(stable, np.bincount(final, weights=share, minlength=n_facets), 0.0)


def _facet_depths(facets, tri_pts: np.ndarray) -> np.ndarray:
    """(f,) how far (mm) each facet's points lie below its support plane, from its triangles' points
    tri_pts (t, 3, 3): 0 up to rounding unless merged by flatness."""
    normals = facets.normals
    depth = np.zeros(len(normals))
    np.maximum.at(depth, facets.triangle_facet, (facets.offsets[facets.triangle_facet][:, None]
                                                 - np.einsum("tkj,tj->tk", tri_pts,
                                                             normals[facets.triangle_facet])
                                                 ).max(axis=1))
    return depth


def _pose_transforms(normals: np.ndarray, offsets: np.ndarray, com: np.ndarray):
    """(rotations (f, 3, 3), transforms (f, 4, 4)): each facet's minimal rotation of its normal to -Z, and
    the rigid transform that also moves the COM onto the z axis and the support plane to z = 0 (the rotated
    z of a point p is -normal.p, so the plane's offset is the translation)."""
    rotations = _rotations_to_minus_z(normals)
    transforms = np.tile(np.eye(4), (len(normals), 1, 1))
    transforms[:, :3, :3] = rotations
    transforms[:, :3, 3] = -(rotations @ com)
    transforms[:, 2, 3] = offsets
    return rotations, transforms


def stable_poses(mesh: trimesh.Trimesh, com: np.ndarray, flatness_deg: float = 0.0) -> list[Pose]:
    """Every coplanar-merged facet of the convex hull as a resting pose, exactly (no sampling).

    mesh: closed mesh in mm; com: (3,) centre of mass in mm, strictly inside the hull.
    flatness_deg: also merge hull triangles whose normals lie within this angle of their facet's seed
    (largest) triangle, degrees (0: coplanar to the tolerance only, the default, which part files' indices
    refer to). A merged facet's points lie up to `Pose.depth` below its support plane.

    Stability: the COM projected along the facet's outward normal lies at least `hull_tolerance` inside every
    edge of the facet polygon. Probability (the quasi-static model, docs/meshes.md): a facet catches the share
    Omega/(4 pi) of random drop orientations, Omega the solid angle it subtends from the COM. An unstable
    facet passes its share to the facet across its exit edge, the edge whose line its COM projection lies
    farthest beyond (the edge about which gravity's moment is largest; the nearest edge whenever the nearest
    point of the polygon is inside an edge), recursively; rolling over an edge lowers the COM, so the chains
    end on stable facets and the stable probabilities sum to 1.

    Order: stable poses first by decreasing probability, then unstable ones by decreasing solid angle; ties
    (symmetric parts) by the normal, rounded. Deterministic for a given mesh and COM.
    """
    mesh = _check_mesh(mesh)
    flatness_deg = _flatness(flatness_deg)
    facets = _merged_facets(mesh.vertices, flatness_deg)
    com = _check_com(mesh, com, facets)
    points, normals = facets.points, facets.normals
    n_facets = len(normals)

    omega = np.bincount(facets.triangle_facet, weights=_solid_angles(points[facets.triangles], com),
                        minlength=n_facets)
    share = omega / omega.sum()  # the sum is 4 pi up to rounding; normalise so probabilities sum to 1 exactly
    tri_pts = points[facets.triangles]
    tri_area = 0.5 * np.linalg.norm(np.cross(tri_pts[:, 1] - tri_pts[:, 0], tri_pts[:, 2] - tri_pts[:, 0]),
                                    axis=1)
    area = np.bincount(facets.triangle_facet, weights=tri_area, minlength=n_facets)
    height = facets.offsets - normals @ com

    stable, exit_edge, rolls_onto = _exit_edges(facets, com, height)
    probability = _stable_probability(stable, rolls_onto, share)
    depth = _facet_depths(facets, tri_pts)
    rounded_normals = np.round(normals, 6)
    order = np.lexsort((-rounded_normals[:, 2], -rounded_normals[:, 1], -rounded_normals[:, 0],
                        -np.round(share, 9), -np.round(probability, 9), ~stable))
    index_of = np.empty(n_facets, dtype=np.int64)
    index_of[order] = np.arange(n_facets)

    rotations, transforms = _pose_transforms(normals, facets.offsets, com)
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
            depth=float(depth[f]),
        ))
    return poses


def pose_groups(poses: list[Pose], angle_deg: float = 2.0) -> list[dict]:
    """The stable poses grouped into those a user cannot tell apart: normals within `angle_deg` of the group's
    first (most probable) member. On a finely tessellated curved part neighbouring facets are stable poses a
    fraction of a degree apart; the part rests the same way on each.

    poses: `stable_poses`'s list (stable first, by decreasing probability). Returns dicts, most probable group
    first: index (the group's most probable pose, the one to name in a part file), members (pose indices, that
    one first), probability (summed), spread_deg (largest angle of a member's normal from the first's).
    """
    cos_limit = math.cos(math.radians(angle_deg))
    groups: list[dict] = []
    firsts = np.empty((len(poses), 3))       # the groups' first normals, in the order the groups were made
    for pose in poses:
        if not pose.stable:
            continue
        near = np.flatnonzero(firsts[:len(groups)] @ pose.normal >= cos_limit)
        if len(near):
            group = groups[int(near[0])]     # the first group made that takes it
            cos = float(np.clip(firsts[int(near[0])] @ pose.normal, -1.0, 1.0))
            group["members"].append(pose.index)
            group["probability"] += pose.probability
            group["spread_deg"] = max(group["spread_deg"], math.degrees(math.acos(cos)))
        else:
            firsts[len(groups)] = pose.normal
            groups.append({"index": pose.index, "members": [pose.index], "probability": pose.probability,
                           "spread_deg": 0.0})
    groups.sort(key=lambda g: (-round(g["probability"], 12), g["index"]))
    return groups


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


# ------------------------------------------------------------------------------------------------------------
# the planar problem


def planar_problem(mesh: trimesh.Trimesh, com: np.ndarray, initial_pose: int, target_pose: int | None = None,
                   toppling_edge: int | None = None, poses: list[Pose] | None = None) -> PlanarProblem:
    """Reduce toppling a mesh part from one stable pose over one facet edge to the paper's planar problem.

    initial_pose: index of a stable pose (from `stable_poses(mesh, com)`).
    target_pose: a pose whose facet shares an edge with the initial facet: the part tips over that edge, and
        `target_angle` is the rotation that lands it.
    toppling_edge: instead of target_pose, the edge's index in the initial facet's vertex order (counter-
        clockwise about its outward normal); target_angle is then None (choose one below `landing_angle`).
    poses: `stable_poses(mesh, com)`, when the caller has it (computed here when None: the hull of a mesh of
        thousands of triangles takes a second, and a table of its transitions calls this hundreds of times).

    Frame (module docstring): the resting facet on z = 0, the pivot edge on the Y axis and the facet towards
    +X, y = 0 the mid-plane; the part tips counter-clockwise in XZ (towards -X). The outline is the 2D convex
    hull of all mesh vertices projected along Y, counter-clockwise from the pivot (0, 0). Points within the
    hull tolerance of z = 0 or of the pivot are snapped onto them, so e1 lies exactly on z = 0 and C at the
    origin.
    """
    mesh = _check_mesh(mesh)
    if poses is None:
        poses = stable_poses(mesh, com)
    com = np.asarray(com, dtype=np.float64)
    initial = _pose_index(initial_pose, len(poses), "initial_pose")
    pose = poses[initial]
    if not pose.stable:
        stable_ids = [p.index for p in poses if p.stable]
        raise MeshError("initial_pose", f"pose {initial} is not stable (the part cannot rest on it); "
                         f"choose one of the stable poses {stable_ids}")
    if (target_pose is None) == (toppling_edge is None):
        raise MeshError("target_pose/toppling_edge", "give exactly one of them (the pose to tip onto, or the "
                         "edge of the initial facet to tip over)")
    neighbours = pose.neighbours.tolist()
    if target_pose is not None:
        target = _pose_index(target_pose, len(poses), "target_pose")
        if target not in neighbours:
            raise MeshError("target_pose", f"pose {target} shares no edge with initial pose {initial}; "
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

    # only hull vertices matter for the outline and the extents (trimesh caches the hull on the mesh)
    rotated = np.asarray(mesh.convex_hull.vertices, dtype=np.float64) @ rotation.T
    y_min, y_max = rotated[:, 1].min(), rotated[:, 1].max()
    offset = -np.array([a @ x_axis, 0.5 * (y_min + y_max), rotated[:, 2].min()])
    transform = np.eye(4)
    transform[:3, :3] = rotation
    transform[:3, 3] = offset
    planar = rotated + offset

    # a facet merged within a flatness rests on its lowest points: snap within its depth, not only the
    # tolerance
    tol = max(hull_tolerance(mesh.vertices), 1.01 * pose.depth)
    outline = _outline_from_pivot(planar[:, [0, 2]], tol)

    com_planar = rotation @ com + offset
    angle = float(np.arccos(np.clip(pose.normal @ poses[landing].normal, -1.0, 1.0)))
    return PlanarProblem(
        outline=_frozen_array(outline), com=_frozen_array(com_planar[[0, 2]]), thickness=float(y_max - y_min),
        y_range=(float(planar[:, 1].min()), float(planar[:, 1].max())), transform=_frozen_array(transform),
        target_angle=angle if target is not None else None, initial_pose=initial, target_pose=target,
        toppling_edge=edge, landing_pose=int(landing), landing_angle=angle, com_3d=_frozen_array(com_planar),
        pivot_edge=_frozen_array([a, b]),
    )


def _outline_from_pivot(xz: np.ndarray, tol: float) -> np.ndarray:
    """The convex outline (k, 2) of points projected onto XZ (mm), counter-clockwise from the pivot C = (0,
    0).

    xz: (n, 2), every z >= 0 up to tol, the pivot edge at the origin. Points of x > 0 within tol of z = 0 are
    snapped onto it and those within tol of C merged into it. C is a corner of the outline however flat the
    turn
    there: on a finely tessellated curved part the facet across the pivot edge meets the resting facet at a
    fraction of a degree, and the collinear-corner test of the 2D hull would otherwise drop C (it is kept, its
    too-near or collinear neighbours are dropped instead).
    """
    xz = xz.copy()
    near_pivot = np.hypot(xz[:, 0], xz[:, 1]) <= tol
    # only the resting facet's side is snapped: a point beyond the pivot (x < 0) on a facet rising at a
    # fraction of a degree keeps its small z > 0, which keeps C a convex corner
    xz[(np.abs(xz[:, 1]) <= tol) & (xz[:, 0] > 0), 1] = 0.0
    points = np.vstack([xz[~near_pivot], [[0.0, 0.0]]])
    pivot = len(points) - 1
    hull = _convex_hull_2d(points, tol, keep=pivot)
    at = int(np.flatnonzero(hull == pivot)[0])
    return points[np.roll(hull, -at)]


def posed_mesh(mesh: trimesh.Trimesh, transform: np.ndarray) -> trimesh.Trimesh:
    """A copy of `mesh` moved by the (4, 4) rigid transform (a rotation, or a mirror: winding is kept
    outward).

    Use it with PlanarProblem.transform (or Pose.transform) to place the part in the planar (or table) frame.
    Raises ValueError when `transform` is not a finite (4, 4) orthogonal transform.
    """
    mesh = _check_mesh(mesh)
    matrix = np.asarray(transform, dtype=np.float64)
    if matrix.shape != (4, 4) or not np.all(np.isfinite(matrix)):
        raise MeshError("transform", f"expected a finite (4, 4) matrix, got shape {matrix.shape}")
    linear = matrix[:3, :3]
    orthogonal = np.allclose(linear.T @ linear, np.eye(3), atol=tol.rotation_orthonormal)
    if not np.allclose(matrix[3], [0, 0, 0, 1]) or not orthogonal:
        raise MeshError("transform", "not rigid (its 3x3 block must be orthogonal and its last row [0, 0, 0, "
                                     "1]); "
                         "pass PlanarProblem.transform or Pose.transform")
    return mesh.copy().apply_transform(matrix)


# ------------------------------------------------------------------------------------------------------------
# argument checks


def _positive_finite(value, name: str, fix: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise MeshError(name, f"expected a number, got {value!r}; {fix}")
    value = float(value)
    if not np.isfinite(value) or value <= 0:
        raise MeshError(name, f"must be a positive finite number, got {value!r}; {fix}")
    return value


def _flatness(value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) or not (
            np.isfinite(value) and 0 <= value < 10):
        raise MeshError("flatness", f"must be an angle in degrees, 0 <= flatness < 10, got {value!r}; a "
                                    "fraction "
                         "of a degree merges the faces a CAD export tessellated flat to its chordal error")
    return float(value)


def _pose_index(value, count: int, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise MeshError(name, f"expected an integer index, got {value!r}")
    if not 0 <= value < count:
        raise MeshError(name, f"{value} is out of range; valid indices are 0 to {count - 1}")
    return int(value)


def _check_mesh(mesh) -> trimesh.Trimesh:
    import trimesh

    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise MeshError("mesh", "expected a non-empty trimesh.Trimesh; load it with jawgen.mesh.load_mesh")
    return mesh


def _check_com(mesh: trimesh.Trimesh, com, facets: _Facets | None = None) -> np.ndarray:
    """The COM as a (3,) float array, checked to lie strictly inside the convex hull (by more than the
    tolerance)."""
    com = np.asarray(com, dtype=np.float64)
    if com.shape != (3,) or not np.all(np.isfinite(com)):
        raise MeshError("com", "expected 3 finite coordinates [x, y, z] in mm, got "
                               f"{np.asarray(com).tolist()}")
    if facets is None:
        facets = _merged_facets(mesh.vertices)
    beyond = float((facets.normals @ com - facets.offsets).max())
    if beyond > -facets.tol:
        raise MeshError("com", 
            f"{com.tolist()} lies outside the part's convex hull or on it ({beyond:+.3g} mm from its "
            "surface); give the centre of mass in the mesh file's frame and units, or omit `com` to use the "
            "mesh centroid"
        )
    return com


# ------------------------------------------------------------------------------------------------------------
# part files with `mesh = ...` (called by jawgen.part.part_from_dict)

def part_fields(data: dict, base, *, confine: bool = True) -> dict:
    """Reduce a mesh part-file table to its planar problem, in the part's units.

    Fields: `mesh` (path relative to the part file; inside its folder when `confine`), `units`, `density`
    (g/cm³) or `com` ([x, y, z] in units), optional `use_hull`, `repair`, `initial_pose` (default: the most
    probable stable pose), `target_pose` or `toppling_edge`, `target_angle` (with `target_pose` it must be the
    landing angle to _ANGLE_AGREEMENT_DEG, or be omitted).  Returns {"outline", "com", "thickness"} (part
    units), "target_angle" (degrees: with `target_pose` the exact landing angle, the full roll onto that pose,
    whether the file gives it rounded or omits it; with `toppling_edge` the file's value or None) plus
    "problem" (PlanarProblem, mm), "mesh" (the loaded mesh, mm), "poses", "path", "mass", "repair".  Errors
    name the field (PartError).
    """
    if "density" not in data and "com" not in data:
        raise PartError("density", "a mesh part needs `density` (g/cm^3) or `com` ([x, y, z] in the part's "
                                   "units)")
    source = mesh_input(data, base, confine=confine)
    initial = data.get("initial_pose")
    if initial is None:
        initial = next(p.index for p in source.poses if p.stable)
    target_pose, edge = data.get("target_pose"), data.get("toppling_edge")
    if target_pose is None and edge is None:
        raise PartError("toppling_edge", "a mesh part needs `target_pose` (a pose from `jawgen poses`) or "
                                         "`toppling_edge` (an edge of the initial pose's facet)")
    try:
        pp = planar_problem(source.mesh, source.mass.com, initial, target_pose=target_pose,
                            toppling_edge=edge,
                            poses=source.poses)
    except ValueError as exc:
        raise _field_error(exc) from None
    angle = data.get("target_angle")
    if pp.target_angle is not None and _is_number(angle) \
            and abs(abs(angle) - math.degrees(pp.target_angle)) > _ANGLE_AGREEMENT_DEG:
        raise PartError("target_angle", f"{angle}° contradicts target_pose = {pp.target_pose}, which lands "
                                        f"at {math.degrees(pp.target_angle):.3f}° from pose "
                                        f"{pp.initial_pose}; omit target_angle, or tip part-way with "
                                        f"toppling_edge = {pp.toppling_edge} and target_angle = {angle}")
    if pp.target_angle is not None and (angle is None or _is_number(angle)):
        # the full roll: the landing angle itself, never a file's rounding of it (36.163 is beyond θn =
        # 36.16295...°, and an omitted target_angle means this angle)
        angle = math.degrees(pp.target_angle)
    scale = source.scale
    return {"outline": (pp.outline / scale).tolist(), "com": (pp.com / scale).tolist(),
            "thickness": float(pp.thickness / scale), "target_angle": angle, "problem": pp,
            "mesh": source.mesh, "poses": source.poses,
            "path": str(source.path), "mass": source.mass, "repair": source.repair}


def _is_number(value) -> bool:
    """A part file's number (int or float, not a bool): anything else is left to Part to refuse by name."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


# A target_angle next to a target_pose must be its landing angle (a part file rounds it to a few decimals).
_ANGLE_AGREEMENT_DEG = 0.01


@dataclass(frozen=True, eq=False)
class MeshInput:
    """A mesh part before any target is chosen: what `jawgen poses` needs (hull and poses computed once).

    mesh: the loaded (possibly repaired) mesh, mm; mass: its MassProperties; poses: `stable_poses(mesh, com)`;
    path: the mesh file; units: the part's unit name; scale: mm per unit; repair: the Repair made, or None.
    """

    mesh: trimesh.Trimesh
    mass: MassProperties
    poses: list
    path: Path
    units: str
    scale: float
    repair: "Repair | None" = None


def mesh_input(data: dict, base, *, confine: bool = True) -> MeshInput:
    """Load the mesh of a part-file table (`mesh`, `units`, `density` or `com`, `use_hull`, `repair`,
    `flatness` in degrees) and its stable poses, once.

    base: the part file's folder (relative `mesh` paths start there; the current folder when None).
    confine: refuse a mesh outside `base` (input that is not the user's own: a batch, a web form); the command
    line passes False, since a user's paths are theirs. No density and no com means uniform density (the mass
    is then unknown). Raises PartError naming the field.
    """
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        # a malformed mesh makes numpy warn on the way to the error we raise: the error is the message
        warnings.simplefilter("ignore")
        return _mesh_input(data, base, confine)


def _field_error(exc: ValueError) -> PartError:
    """The PartError of the field a MeshError names (of `mesh` for any other ValueError on the way: a
    library's message about the mesh file)."""
    if isinstance(exc, MeshError):
        return PartError(exc.field, exc.message)
    return PartError("mesh", str(exc))


def _mesh_path(raw, base, confine: bool) -> Path:
    if not isinstance(raw, str) or not raw.strip():
        raise PartError("mesh", f"must be a file path (a string), got {raw!r}")
    base = Path(base) if base is not None else Path.cwd()
    if "\0" in raw or len(raw.encode("utf-8")) > 1024:
        raise PartError("mesh", "is not a usable file path (a NUL byte or over 1024 bytes); give the mesh "
                                "file's path relative to the part file")
    try:
        path = (base / raw).resolve() if not Path(raw).is_absolute() else Path(raw).resolve()
    except (OSError, ValueError) as exc:
        raise PartError("mesh", f"{raw!r} is not a usable path ({exc}); give the mesh file's path relative "
                                f"to the part file") from exc
    if confine:
        try:
            path.relative_to(base.resolve())
        except ValueError:
            raise PartError("mesh", f"{raw!r} points outside the part file's folder {base} (this input is "
                                    "confined to it); keep meshes beside the part file (e.g. "
                                    "meshes/part.stl)") from None
    return path


def _mesh_input(data: dict, base, confine: bool) -> MeshInput:
    path = _mesh_path(data.get("mesh"), base, confine)
    units = data.get("units", "mm")
    if not isinstance(units, str) or units not in UNITS_MM:
        raise PartError("units", f"unknown unit {units!r}; use one of {', '.join(UNITS_MM)}")
    scale = UNITS_MM[units]
    use_hull, repair = data.get("use_hull", False), data.get("repair", False)
    for key, value in (("use_hull", use_hull), ("repair", repair)):
        if not isinstance(value, bool):
            raise PartError(key, f"must be true or false, got {value!r}")
    try:
        mesh, made = load_mesh_repaired(path, scale=scale, use_hull=use_hull, repair=repair)
        com = data.get("com")
        if com is not None:
            if not isinstance(com, (list, tuple)) or len(com) != 3 or any(
                    isinstance(c, bool) or not isinstance(c, (int, float)) for c in com):
                raise PartError("com", f"a mesh part's com must be [x, y, z] numbers, got {com!r}")
            com = np.asarray(com, float) * scale
        density = data.get("density")
        if density is not None:
            density = _positive_finite(density, "density", "give the material density in g/cm^3")
        mp = mass_properties(mesh, density=density, com=com)
        poses = stable_poses(mesh, mp.com, flatness_deg=data.get("flatness", 0.0))
    except PartError:
        raise
    except ValueError as exc:
        raise _field_error(exc) from None
    return MeshInput(mesh=mesh, mass=mp, poses=poses, path=path, units=units, scale=scale, repair=made)
