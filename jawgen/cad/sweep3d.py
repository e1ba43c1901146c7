"""Jaws cut from the true 3D sweep of a mesh part (jawgen issue 7, item 4). Derivations: docs/sweep3d.md.

The 2D pipeline cuts every jaw from the sweep of the part's convex outline, extruded through the whole jaw
width. A part that is thinner in places (a plate with a boss) then gets jaws that stay clear of its thickest
section everywhere. Here the jaw is cut from the region the actual mesh occupies relative to the jaw:

1. `convex_pieces`: the mesh is cut into slabs along Y between consecutive vertex levels. Inside a slab no
   vertex lies strictly between the planes, so the slab's hull is the hull of the points where the mesh's
   edges cross its two planes (exact, computed from the edges; no plane clipping, which is ambiguous at faces
   lying in the plane). A slab whose two end sections have the same XZ hull is a *prism* (convex polygon x
   [y0, y1]); otherwise it is a general convex *hull* piece. Equal neighbouring prisms are merged. Non-convex
   cross-sections are hulled (a bore is filled), which is conservative and never looser than the 2D outline.
2. `sweep3d`: the motion of the part relative to one jaw is planar (rotation about Y, translation along X),
   with the same MotionSegments and approach/release Translations as `build.jaw_inputs`
   (`grasp.motion.jaw_motion`). A prism's exact sweep is its polygon's 2D sweep times [y0, y1], so prisms use
   `grasp.sweep.swept_region` (hulls of the leading chains of consecutive poses on the certified adaptive
   grid, dilated by the certified error: no first-order overshoot). A hull piece uses the hulls of
   consecutive poses of the whole piece on the grid of `grasp.sweep.sweep_angles` (every step's `step_bound`
   <= tol), each grown by the bound with a cube (Minkowski sum; a cube contains the ball). The pieces are
   unioned with a pairwise tree. For the jaw (method "auto") a hull piece is first covered by a staircase of
   prisms (`prism_cover`), so that every piece is a prism.
3. `swept3d_jaw`: the jaw is a stack of 2D profiles along Y. The Y axis is cut into bands at the piece
   ranges grown by the clearance; in each band the material is the 2D profile pipeline (block minus the
   machinable air of the pieces present there, opening by half the minimum wall, the teeth of the 2D
   profile added, closing by the tool radius); ranges ending near a jaw face or near each other are snapped
   so that no fin thinner than the minimum wall is left along Y. The stack is split into disjoint XZ
   columns and written directly as one closed mesh (caps and walls sharing every vertex), then the mounting
   features of `solids.jaw_solid` are added. (Unions of stacked prisms were slow and left kissing caps
   unmerged; subtracting 3D hulls from the stack left float32-fragile slivers where the hulls graze a
   band's faces: the STL did not read back watertight.)

Frames: the mesh is given in the planar frame of `jawgen.mesh.PlanarProblem` (mm, y = 0 the mid-plane); the
trajectory works in the canonical body frame of `Part.geometry` (x mirrored for a clockwise target, v1 at the
origin); every result is in the jaw frame of `build.jaw_inputs` (mm), like `Built.solids`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import manifold3d
import numpy as np
import shapely
from shapely.geometry import MultiLineString, Polygon, box
from shapely.geometry.polygon import orient

from .. import constants
from ..constants import just_before, tol
from ..grasp.motion import SWEEP_TOL, jaw_motion, jaw_opening
from ..grasp.sweep import sweep_angles, swept_region, tree_union
from ..mechanics.radius import pivot_index
from ..part import convex_hull_ccw
from . import profiles
from .profiles import SWEEP_SIMPLIFY, JawProfile, closing, disc, machinable_air, tooth_zone_radius
from .solids import cut_key_groove, mount_features

__all__ = ["Piece", "Sweep3D", "canonical_mesh", "planar_mesh", "prism_mesh", "convex_pieces", "jaw_motion",
           "pose_matrix", "mesh_prisms", "sweep3d", "swept3d_jaw", "build_3d_swept_jaws", "clearance_gaps_3d"]

#: Overlap (mm) added at both ends of every extruded prism piece so that neighbouring slabs overlap instead of
#: touching on a shared plane (a conservative growth along Y).
Y_OVERLAP = tol.slab_y_overlap
#: Allowance (mm) added to every dilation for floating-point rounding of the posed points and of the hulls.
_ALLOWANCE = tol.sweep3d_allowance
#: Bands along Y thinner than this (mm) are merged with their neighbour (the union of both airs is cut there).
_MIN_BAND = tol.band_min
#: How far beyond the clearance (mm) `clearance_gaps_3d` searches for the nearest point of the jaw body.
GAP_SEARCH = 0.05
#: Largest number of convex pieces; beyond it the cheapest neighbours (least hull volume added) are merged.
MAX_PIECES = 16
#: Slab sections (and neighbouring prisms) this close (Hausdorff, mm) are one prism with the hull of both.
SECTION_MERGE = tol.slab_section_merge
#: relative to the mesh's bounding-box diagonal: vertex y-levels this close are one slab boundary (float32
#: noise, as the mesh's hull tolerance `constants.tol.mesh_hull_rel`)
_LEVEL_REL = tol.mesh_hull_rel
#: relative to the mesh's bounding-box diagonal: a hull piece's vertex levels this close are one
#: (`prism_cover`; the part model's point snap `constants.tol.part_snap_rel`)
_SNAP_REL = tol.part_snap_rel
#: A non-prism piece is covered by prisms (a staircase along Y) whose sections step by at most this (mm)...
COVER_TOL = 0.1
#: ...using at most this many prisms for the whole part (the budget is shared in proportion to the taper).
MAX_PRISMS = 12


# --------------------------------------------------------------------------------------------- mesh input
def _mesh_arrays(mesh) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (n, 3) float64, faces (f, 3) int64) of a trimesh.Trimesh, a
    manifold3d.Manifold or a (V, F) pair."""
    if isinstance(mesh, manifold3d.Manifold):
        m = mesh.to_mesh64()
        return np.asarray(m.vert_properties, dtype=np.float64)[:, :3], np.asarray(m.tri_verts, dtype=np.int64)
    if isinstance(mesh, (tuple, list)) and len(mesh) == 2:
        V, F = mesh
    else:
        V, F = getattr(mesh, "vertices", None), getattr(mesh, "faces", None)
        if V is None or F is None:
            raise ValueError(
                "mesh must be a trimesh.Trimesh, a manifold3d.Manifold or a (vertices, faces) pair, "
                f"got {type(mesh).__name__}"
            )
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    if V.ndim != 2 or V.shape[1] != 3 or len(V) < 4 or F.ndim != 2 or F.shape[1] != 3 or len(F) < 4:
        raise ValueError(
            f"mesh needs (n >= 4, 3) vertices and (f >= 4, 3) faces, got {V.shape} and {F.shape}"
        )
    if not np.isfinite(V).all():
        raise ValueError("mesh vertices must be finite (no NaN or infinity)")
    return V, F


def canonical_mesh(mesh_planar, geometry) -> tuple[np.ndarray, np.ndarray]:
    """The mesh (planar frame, mm) in the canonical body frame of `geometry` (= traj.geometry): x mirrored
    when the part is solved mirrored, then v1 moved to the origin. Returns (vertices (n, 3), faces (f, 3)),
    faces re-wound after a mirror so that they stay outward. Raises ValueError when the mesh's XZ hull is not
    the geometry's outline (a mesh in another frame, or of another part)."""
    V, F = _mesh_arrays(mesh_planar)
    V = V.copy()
    if geometry.mirrored:
        V[:, 0] = -V[:, 0]
        F = F[:, ::-1]
    V[:, 0] -= geometry.origin[0]
    V[:, 2] -= geometry.origin[1]
    hull = shapely.convex_hull(shapely.multipoints(V[:, [0, 2]]))
    outline = Polygon(geometry.vertices)
    size = max(float(geometry.size), 1.0)
    gap = shapely.hausdorff_distance(hull, outline)
    if not gap <= tol.mesh_outline_match_rel * size:
        raise ValueError(
            f"mesh_planar does not match the trajectory's part: its XZ hull is {gap:.3g} mm from the "
            "part's outline; pass the mesh in the planar frame (jawgen.mesh.posed_mesh(mesh, "
            "problem.transform)) of the same part"
        )
    return V, F


def prism_mesh(outline, y0: float, y1: float) -> tuple[np.ndarray, np.ndarray]:
    """A convex polygon (k, 2) in XZ (any orientation, mm) extruded over y0 < y1:
    (vertices (2k, 3), faces)."""
    poly = orient(shapely.convex_hull(shapely.multipoints(np.asarray(outline, dtype=np.float64))), 1.0)
    if not isinstance(poly, Polygon) or poly.area <= 0 or not y1 > y0:
        raise ValueError("prism_mesh needs a polygon with area and y0 < y1")
    xz = np.asarray(poly.exterior.coords)[:-1]
    k = len(xz)
    V = np.vstack([np.column_stack([xz[:, 0], np.full(k, y0), xz[:, 1]]),
                   np.column_stack([xz[:, 0], np.full(k, y1), xz[:, 1]])])
    # Seen along +Y, a counter-clockwise XZ polygon turns clockwise (X right, Z up, Y into the page is -Y in a
    # right-handed view), so the y0 cap (outward normal -Y) uses the XZ order and the y1 cap the reverse.
    faces = [[0, i, i + 1] for i in range(1, k - 1)] + [[k, k + i + 1, k + i] for i in range(1, k - 1)]
    for i in range(k):
        j = (i + 1) % k
        faces += [[i, k + i, j], [j, k + i, k + j]]
    F = np.asarray(faces, dtype=np.int64)
    m = manifold3d.Manifold(
        manifold3d.Mesh64(np.ascontiguousarray(V), np.ascontiguousarray(F, dtype=np.uint64))
    )
    if m.status().name != "NoError" or m.volume() <= 0:
        F = F[:, ::-1]
    return V, F


def planar_mesh(part) -> tuple[np.ndarray, np.ndarray]:
    """The part as a mesh in its planar frame (mm): a mesh part's mesh moved by its PlanarProblem's transform,
    or for an outline part the outline (file frame, mm) extruded over the thickness centred on y = 0."""
    info = part.extra.get("mesh") if isinstance(getattr(part, "extra", None), dict) else None
    if info and "mesh" in info and "problem" in info:
        mesh, T = info["mesh"], np.asarray(info["problem"].transform, dtype=np.float64)
        V = np.asarray(mesh.vertices, dtype=np.float64) @ T[:3, :3].T + T[:3, 3]
        F = np.asarray(mesh.faces, dtype=np.int64)
        if np.linalg.det(T[:3, :3]) < 0:
            F = F[:, ::-1]
        return V, F
    t = float(part.thickness) * part.scale
    return prism_mesh(np.asarray(part.outline, dtype=np.float64) * part.scale, -t / 2, t / 2)


def _manifold(V: np.ndarray, F: np.ndarray) -> manifold3d.Manifold:
    m = manifold3d.Manifold(manifold3d.Mesh64(np.ascontiguousarray(V, dtype=np.float64),
                                              np.ascontiguousarray(F, dtype=np.uint64)))
    if m.status().name != "NoError" or m.is_empty():
        raise ValueError(f"the mesh is not a closed manifold solid (manifold3d status {m.status().name})")
    if m.volume() < 0:
        raise ValueError("the mesh encloses a negative volume (inside-out faces)")
    return m


# ----------------------------------------------------------------------------------------- convex pieces
@dataclass(frozen=True, eq=False)
class Piece:
    """One convex piece of the part, canonical body frame (mm).

    kind: "prism" (polygon x [y0, y1]) or "hull" (the convex hull of points).
    points: (k, 3) the piece's hull points (for a prism: the polygon at both ends).
    polygon: (m, 2) counter-clockwise convex XZ polygon of a prism, None for a hull piece.
    y0, y1: the piece's extent along Y.
    cover_error: mm; 0 for a piece of the mesh itself, else how far this prism (of
    `prism_cover`) may overshoot
        the part inside it.
    """

    kind: str
    points: np.ndarray
    polygon: np.ndarray | None
    y0: float
    y1: float
    cover_error: float = 0.0


def _hull2d(xz: np.ndarray, tol: float) -> np.ndarray | None:
    """Counter-clockwise convex hull (m, 2) of XZ points, near-duplicate corners dropped; None when flat."""
    if len(xz) < 3:
        return None
    xz = np.asarray(xz, dtype=np.float64)
    if len(xz) > 64:  # the hull's own corners first (GEOS, in C): the chain below is Python
        corners = shapely.get_coordinates(shapely.convex_hull(shapely.multipoints(xz)))
        if len(corners) >= 3:
            xz = corners
    hull = convex_hull_ccw(xz, tol)
    if len(hull) < 3 or Polygon(hull).area <= tol * tol:
        return None
    return hull


def _outer_hull2d(xz: np.ndarray, tol: float) -> np.ndarray | None:
    """Counter-clockwise convex hull (m, 2) of XZ points with the input's own corners (GEOS; no corner moved
    or dropped beyond exact collinearity, so that it contains every point); None when flat (area <= tol²)."""
    hull = shapely.convex_hull(shapely.multipoints(np.asarray(xz, dtype=np.float64)))
    if not isinstance(hull, Polygon) or hull.area <= tol * tol:
        return None
    return np.asarray(orient(hull, 1.0).exterior.coords)[:-1]


def _slab_points(V, edges, ya, yb, tol):
    """Points of the mesh's edges at y = ya and y = yb for an open slab (ya, yb) holding no
    vertex: each edge with one end at or below ya and the other at or above yb, interpolated
    at both planes. (Pa (k, 3), Pb (k, 3))."""
    y = V[:, 1]
    a, b = edges[:, 0], edges[:, 1]
    lo = np.minimum(y[a], y[b])
    hi = np.maximum(y[a], y[b])
    span = (lo <= ya + tol) & (hi >= yb - tol) & (hi - lo > tol)
    pa, pb = V[a[span]], V[b[span]]
    dy = pb[:, 1] - pa[:, 1]

    def at(level):
        t = (level - pa[:, 1]) / dy
        p = pa + t[:, None] * (pb - pa)
        p[:, 1] = level
        return p

    return at(ya), at(yb)


def convex_pieces(vertices, faces, *, max_pieces: int = MAX_PIECES, tol: float | None = None,
                  merge_tol: float = SECTION_MERGE) -> tuple:
    """Convex pieces covering a closed mesh (canonical frame, mm): slabs along Y between consecutive vertex
    levels, each the exact convex hull of the mesh inside it. A slab whose end sections' XZ hulls are within
    `merge_tol` (Hausdorff, mm) is a prism with the hull of both; neighbouring prisms within `merge_tol` of
    each other are merged (polygon: the hull of both, so the merge only grows the cover); then, while there
    are more than `max_pieces`, the neighbouring pair whose merged hull adds the least volume is merged into a
    hull piece. `tol` (mm, default 1e-6 x the bounding-box diagonal) clusters the vertex levels. Returns a
    tuple of Piece ordered along +Y. See docs/sweep3d.md for why this is exact for the shipped parts."""
    V = np.asarray(vertices, dtype=np.float64)
    F = np.asarray(faces, dtype=np.int64)
    if tol is None:
        tol = _LEVEL_REL * max(float(np.linalg.norm(np.ptp(V, axis=0))), constants.tol.length_scale_floor)
    edges = np.unique(np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1), axis=0)
    ys = np.sort(V[:, 1])
    levels = [ys[0]]
    for value in ys[1:]:
        if value - levels[-1] > tol:
            levels.append(value)
    levels = np.asarray(levels)
    # snap vertex y to their level, so that "no vertex strictly inside a slab" holds exactly
    V = V.copy()
    V[:, 1] = levels[np.clip(np.searchsorted(levels, V[:, 1] - tol), 0, len(levels) - 1)]
    pieces = []
    for ya, yb in zip(levels[:-1], levels[1:], strict=True):
        Pa, Pb = _slab_points(V, edges, ya, yb, tol)
        if len(Pa) < 3:
            continue  # the mesh has a gap along Y here
        ha, hb = _hull2d(Pa[:, [0, 2]], tol), _hull2d(Pb[:, [0, 2]], tol)
        points = np.vstack([Pa, Pb])
        if (
            ha is not None
            and hb is not None
            and shapely.hausdorff_distance(Polygon(ha), Polygon(hb)) <= merge_tol
        ):
            poly = _hull2d(points[:, [0, 2]], tol)
            k = len(poly)
            ends = np.vstack([np.column_stack([poly[:, 0], np.full(k, ya), poly[:, 1]]),
                              np.column_stack([poly[:, 0], np.full(k, yb), poly[:, 1]])])
            pieces.append(Piece("prism", ends, poly, float(ya), float(yb)))
        else:
            pieces.append(Piece("hull", points, None, float(ya), float(yb)))
    if not pieces:
        raise ValueError("the mesh has no volume between its Y levels; give a closed solid")
    merged = [pieces[0]]
    for piece in pieces[1:]:
        last = merged[-1]
        if (piece.kind == last.kind == "prism" and abs(piece.y0 - last.y1) <= tol
                and shapely.hausdorff_distance(Polygon(piece.polygon), Polygon(last.polygon)) <= merge_tol):
            poly = _hull2d(np.vstack([last.polygon, piece.polygon]), tol)
            k = len(poly)
            ends = np.vstack([np.column_stack([poly[:, 0], np.full(k, last.y0), poly[:, 1]]),
                              np.column_stack([poly[:, 0], np.full(k, piece.y1), poly[:, 1]])])
            merged[-1] = Piece("prism", ends, poly, last.y0, piece.y1)
        else:
            merged.append(piece)
    while len(merged) > max(1, int(max_pieces)):
        costs = []
        for i in range(len(merged) - 1):
            both = np.vstack([merged[i].points, merged[i + 1].points])
            costs.append(manifold3d.Manifold.hull_points(both).volume()
                         - manifold3d.Manifold.hull_points(merged[i].points).volume()
                         - manifold3d.Manifold.hull_points(merged[i + 1].points).volume())
        i = int(np.argmin(costs))
        both = np.vstack([merged[i].points, merged[i + 1].points])
        merged[i:i + 2] = [Piece("hull", both, None, merged[i].y0, merged[i + 1].y1)]
    return tuple(merged)


def _prism(poly: np.ndarray, y0: float, y1: float, cover_error: float = 0.0) -> Piece:
    k = len(poly)
    ends = np.vstack([np.column_stack([poly[:, 0], np.full(k, y0), poly[:, 1]]),
                      np.column_stack([poly[:, 0], np.full(k, y1), poly[:, 1]])])
    return Piece("prism", ends, poly, float(y0), float(y1), float(cover_error))


def prism_cover(pieces, *, cover_tol: float = COVER_TOL, max_prisms: int = MAX_PRISMS) -> tuple:
    """The pieces with every hull piece replaced by a staircase of prisms that
    contains it (canonical frame, mm).

    A convex hull piece is cut at its vertex levels and, between two of them, into n equal sub-slabs.
    Inside a sub-slab the piece is the hull of its two end sections (no vertex lies strictly between), so
    the prism of the XZ hull of both sections over the sub-slab contains it. Between vertex levels the
    sections are Minkowski interpolations, so the sections of one sub-slab differ by d/n, d the Hausdorff
    distance of the end sections; n = ceil(d / cover_tol), shrunk in proportion when the part would need
    more than `max_prisms` prisms. Each prism records its `cover_error` (d/n, mm): how far it may
    overshoot the piece. Exact prisms pass through.
    """
    plan = []  # (piece index, [(ya, yb, Pa, Pb, d), ...]) for hull pieces
    for index, piece in enumerate(pieces):
        if piece.kind != "hull":
            continue
        hull = manifold3d.Manifold.hull_points(piece.points).to_mesh64()
        V = np.array(hull.vert_properties, dtype=np.float64)[:, :3].copy()
        F = np.asarray(hull.tri_verts, dtype=np.int64)
        tol = _SNAP_REL * max(float(np.linalg.norm(np.ptp(V, axis=0))), constants.tol.length_scale_floor)
        edges = np.unique(np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1), axis=0)
        levels = np.unique(np.round(V[:, 1] / tol) * tol)
        V[:, 1] = levels[np.argmin(np.abs(V[:, 1][:, None] - levels[None, :]), axis=1)]
        runs = []
        for ya, yb in zip(levels[:-1], levels[1:], strict=True):
            Pa, Pb = _slab_points(V, edges, ya, yb, tol)
            ha, hb = _hull2d(Pa[:, [0, 2]], tol), _hull2d(Pb[:, [0, 2]], tol)
            d = shapely.hausdorff_distance(
                *(
                    Polygon(h) if h is not None else shapely.multipoints(P[:, [0, 2]])
                    for h, P in ((ha, Pa), (hb, Pb))
                )
            )
            runs.append((ya, yb, Pa, Pb, float(d)))
        plan.append((index, runs))
    wanted = [max(1, math.ceil(d / cover_tol)) for _, runs in plan for *_, d in runs]
    budget = max(len(wanted), int(max_prisms) - sum(p.kind == "prism" for p in pieces))
    if sum(wanted) > budget:
        scale = budget / sum(wanted)
        wanted = [max(1, int(w * scale)) for w in wanted]
    counts = iter(wanted)
    covers = {}
    for index, runs in plan:
        prisms = []
        for ya, yb, Pa, Pb, d in runs:
            n = next(counts)
            for i in range(n):
                t0, t1 = i / n, (i + 1) / n
                ends = np.vstack([Pa + t0 * (Pb - Pa), Pa + t1 * (Pb - Pa)])  # edge points move linearly
                on_chord = constants.tol.prism_hull_rel * max(1.0, float(np.abs(ends).max()))
                poly = _hull2d(ends[:, [0, 2]], on_chord)
                if poly is None:
                    continue
                prisms.append(_prism(poly, ya + t0 * (yb - ya), ya + t1 * (yb - ya), d / n))
        covers[index] = prisms
    out = []
    for index, piece in enumerate(pieces):
        out.extend(covers.get(index, [piece]))
    return tuple(out)


#: Most cells (slabs between chosen vertex levels) `mesh_prisms` measures the part in; a part with more vertex
#: levels has them grouped (every feature level, where several vertices share a y, is kept as a cut).
MAX_CELLS = 512
#: Directions of the sampled support functions that choose the bands (the reported error is computed exactly).
_DIRECTIONS = 128
#: Corners kept of a cell's hull when the reported cover error is measured (an
#: inscribed polygon, an upper bound).
_ERROR_CORNERS = 48
#: ...when measuring against the cells' own hulls would take more than this many corner-edge distances
_ERROR_WORK = 2_000_000


def _cell_cuts(V: np.ndarray, tol: float, max_cells: int) -> np.ndarray:
    """Sorted cut levels (mm) of the cells of `mesh_prisms`: every vertex level (levels clustered within
    tol) when there are at most max_cells + 1 of them, else the levels holding the most vertices (the
    planes of flat faces lying across Y, up to half the budget) and, for the rest of the budget, the level
    nearest to each point of an even grid in y."""
    ys = np.sort(V[:, 1])
    starts = np.concatenate([[0], np.flatnonzero(np.diff(ys) > tol) + 1])
    levels = ys[starts]
    if len(levels) <= max_cells + 1:
        return levels
    counts = np.diff(np.concatenate([starts, [len(ys)]]))
    feature = np.flatnonzero(counts >= 3)
    feature = feature[np.argsort(-counts[feature], kind="stable")][: max_cells // 2]
    grid = np.linspace(levels[0], levels[-1], max_cells - len(feature) + 1)
    nearest = np.clip(np.searchsorted(levels, grid), 0, len(levels) - 1)
    keep = np.unique(np.concatenate([[0, len(levels) - 1], feature, nearest]))
    return levels[keep]


def _cell_hulls(V: np.ndarray, edges: np.ndarray, cuts: np.ndarray, tol: float):
    """The XZ convex hull of the part inside each cell (cuts[c], cuts[c + 1]): of the parts of the mesh's
    edges that enter the open cell, that is, the ends of an edge that lie in the cell or on its planes (an
    edge lying in a plane, within tol, enters neither neighbour) and the points where edges cross the cell's
    two planes. A face lying in a cut plane (the plate's face at the foot of a boss) is so kept out of the
    cell it only touches, whose hull it would swell. Returns (hulls: (C,) shapely geometries, possibly
    degenerate; coords (N, 2) of the hulls' corners, grouped by cell; cell (N,) the cell of each corner,
    non-decreasing; taper (C,) mm: the largest XZ run of an edge across the cell, the cell's height times the
    largest |d(x, z)/dy| of the edges entering it). For a cell between consecutive vertex levels every corner
    of its hull is a point p_e(y0) or p_e(y1) of an edge e spanning the cell, and p_e(y) lies in the section
    at y, so the hull is within `taper` of the hull of the part's section at every y of the cell."""
    y = V[:, 1]
    n_cells = len(cuts) - 1
    a, b = edges[:, 0], edges[:, 1]
    swap = y[a] > y[b]
    a, b = np.where(swap, b, a), np.where(swap, a, b)
    keep = y[b] - y[a] > tol
    a, b = a[keep], b[keep]
    first = np.searchsorted(cuts, y[a] + tol, side="right")  # the first cut above the low end
    last = np.searchsorted(cuts, y[b] - tol, side="left")    # the first cut at or above the high end
    slope = np.hypot(*(V[b][:, [0, 2]] - V[a][:, [0, 2]]).T) / (y[b] - y[a])  # XZ mm per mm of y
    xs = [V[a][:, [0, 2]], V[b][:, [0, 2]]]
    cells = [np.clip(first - 1, 0, n_cells - 1), np.clip(last - 1, 0, n_cells - 1)]
    slopes = [slope, slope]
    # crossings of every cut strictly inside an edge's y-span: one point per (edge,
    # cut), in both cells beside it
    n = np.maximum(last - first, 0)
    if n.sum():
        e = np.repeat(np.arange(len(a)), n)
        k = np.repeat(first - np.cumsum(n) + n, n) + np.arange(n.sum())
        pa, pb = V[a[e]], V[b[e]]
        t = (cuts[k] - pa[:, 1]) / (pb[:, 1] - pa[:, 1])
        p = pa[:, [0, 2]] + t[:, None] * (pb[:, [0, 2]] - pa[:, [0, 2]])
        xs += [p, p]
        cells += [k - 1, k]
        slopes += [slope[e], slope[e]]
    xs, cells, slopes = np.vstack(xs), np.concatenate(cells), np.concatenate(slopes)
    order = np.argsort(cells, kind="stable")
    xs, cells, slopes = xs[order], cells[order], slopes[order]
    if len(np.unique(cells)) < n_cells:  # a cell no edge enters: a gap along Y (not in a closed mesh)
        raise ValueError("the mesh has no volume between some of its Y levels; give a closed solid")
    hulls = shapely.convex_hull(shapely.multipoints(xs, indices=cells))
    coords, index = shapely.get_coordinates(hulls, return_index=True)
    # the taper only needs the hull's corners, each through the flattest edge that has it
    # (GEOS keeps the input coordinates exactly): a prism's side quad has a steep diagonal,
    # but its corner also has the side's edge
    group = np.concatenate([cells, index])
    px, pz = np.concatenate([xs[:, 0], coords[:, 0]]), np.concatenate([xs[:, 1], coords[:, 1]])
    order = np.lexsort((pz, px, group))
    new = np.ones(len(order), dtype=bool)
    new[1:] = ((np.diff(group[order]) != 0) | (np.diff(px[order]) != 0) | (np.diff(pz[order]) != 0))
    key = np.empty(len(order), dtype=np.int64)
    key[order] = np.cumsum(new) - 1  # one id per distinct (cell, x, z)
    flattest = np.full(key.max() + 1, np.inf)
    np.minimum.at(flattest, key[:len(xs)], slopes)
    run = flattest[key[len(xs):]] * np.diff(cuts)[index]  # each corner's move across its cell
    taper = np.zeros(n_cells)
    starts = np.concatenate([[0], np.flatnonzero(np.diff(index)) + 1, [len(index)]])
    for c, (i, j) in enumerate(zip(starts[:-1], starts[1:], strict=True)):
        taper[c] = _ring_taper(coords[i:j], run[i:j])
    return hulls, coords, index, taper


def _ring_taper(ring: np.ndarray, run: np.ndarray) -> float:
    """The largest distance (mm) a corner of a convex ring (k, 2), closed or not, may lie from the section of
    the part at any y of its cell, given each corner's own bound `run` (k,): for a corner that lies within d
    of the segment joining its two neighbours (a crossing of a side face's diagonal, almost collinear), the
    smaller of its own bound and d plus the larger of theirs."""
    if len(ring) > 3 and np.array_equal(ring[0], ring[-1]):
        ring, run = ring[:-1], run[:-1]
    if len(ring) < 3:
        return float(np.max(run))
    prev, nxt = np.roll(ring, 1, axis=0), np.roll(ring, -1, axis=0)
    chord = nxt - prev
    lam = np.clip(np.einsum("ij,ij->i", ring - prev, chord) / np.maximum(np.einsum("ij,ij->i", chord, chord),
                                                                         tol.divisor_floor), 0.0, 1.0)
    d = np.hypot(*(ring - prev - lam[:, None] * chord).T)  # distance to the segment prev -> next
    via = d + np.maximum(np.roll(run, 1), np.roll(run, -1))
    return float(np.max(np.minimum(run, via)))


def _inscribed(hulls: np.ndarray, max_corners: int = _ERROR_CORNERS) -> np.ndarray:
    """Each convex hull, or, when it has more than max_corners corners, the polygon of every k-th of them,
    which lies inside it: a distance to it bounds the distance to the hull from above, at a bounded cost."""
    out = hulls.copy()
    for k, hull in enumerate(hulls):
        if isinstance(hull, Polygon) and len(hull.exterior.coords) - 1 > max_corners:
            ring = np.asarray(hull.exterior.coords)[:-1]
            out[k] = Polygon(ring[:: math.ceil(len(ring) / max_corners)])
    return out


def _greedy_bands(support: np.ndarray, taper: np.ndarray, tau: float) -> list[tuple[int, int]]:
    """Fewest runs [i, j) of consecutive cells with a sampled cover error (the largest,
    over the directions, of the run's largest support minus its smallest, plus the run's
    largest cell taper) of at most tau, or single
    cells: greedy from the bottom (optimal, because the error of a run only grows as it grows)."""
    runs, start = [], 0
    top, low, worst = support[0].copy(), support[0].copy(), taper[0]
    for c in range(1, len(support)):
        new_top, new_low = np.maximum(top, support[c]), np.minimum(low, support[c])
        new_worst = max(worst, taper[c])
        if float(np.max(new_top - new_low)) + new_worst <= tau:
            top, low, worst = new_top, new_low, new_worst
            continue
        runs.append((start, c))
        start, top, low, worst = c, support[c].copy(), support[c].copy(), taper[c]
    runs.append((start, len(support)))
    return runs


def _split_tapers(cuts: np.ndarray, taper: np.ndarray, cover_tol: float, max_cells: int) -> np.ndarray:
    """The cuts with every cell whose taper exceeds cover_tol split into n = ceil(taper / cover_tol) equal
    cells (sections between vertex levels move linearly, so each part tapers by taper / n), n shrunk in
    proportion when the cells would exceed 2 max_cells."""
    want = np.maximum(1, np.ceil(taper / cover_tol)).astype(np.int64)
    room = max(2 * int(max_cells) - len(taper), 0)
    extra = want - 1
    if extra.sum() > room:
        extra = np.floor(extra * (room / extra.sum())).astype(np.int64)
    if not extra.any():
        return cuts
    parts = [np.linspace(cuts[c], cuts[c + 1], n + 2)[:-1] for c, n in enumerate(extra)]
    return np.concatenate(parts + [cuts[-1:]])


def mesh_prisms(vertices, faces, *, cover_tol: float = COVER_TOL, max_prisms: int = MAX_PRISMS,
                merge_tol: float = SECTION_MERGE, max_cells: int = MAX_CELLS,
                tol: float | None = None) -> tuple:
    """Prisms covering a closed mesh (canonical frame, mm), at most `max_prisms` of them, ordered along +Y:
    what `sweep3d(method="auto")` sweeps. Linear in the mesh size (docs/sweep3d.md, "Prism bands").

    The mesh is measured in cells: slabs between consecutive vertex levels (clustered within tol, default
    1e-6 x the bounding-box diagonal), or, beyond `max_cells`, between chosen levels (`_cell_cuts`). Cell c's
    polygon Q_c is the XZ hull of the vertices in it and of the points where the edges cross its two planes:
    exactly the XZ hull of the part inside the cell. Consecutive cells are grouped into bands; a band's prism
    is the hull of its cells' polygons over its y-range, so it contains the part there (for any grouping).
    Its `cover_error` (mm) is the largest Hausdorff distance between its polygon and its cells' polygons,
    computed exactly: how far it may overcut the part beyond the cells' own hulls. The grouping: the fewest
    bands whose (sampled) error is at most `merge_tol` if that is at most max_prisms, else at most `cover_tol`
    if that fits, else the smallest error that fits max_prisms bands (bisection); within the chosen count, the
    smallest error. A band of no area (a vertex or an edge) is merged into its neighbour."""
    V = np.asarray(vertices, dtype=np.float64)
    F = np.asarray(faces, dtype=np.int64)
    if tol is None:
        tol = _LEVEL_REL * max(float(np.linalg.norm(np.ptp(V, axis=0))), constants.tol.length_scale_floor)
    edges = np.unique(np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1), axis=0)
    cuts = _cell_cuts(V, tol, int(max_cells))
    if len(cuts) < 2:
        raise ValueError("the mesh has no extent along Y; give a closed solid")
    hulls, coords, index, taper = _cell_hulls(V, edges, cuts, tol)
    finer = _split_tapers(cuts, taper, cover_tol, int(max_cells))
    if len(finer) > len(cuts):
        cuts = finer
        hulls, coords, index, taper = _cell_hulls(V, edges, cuts, tol)
    angles = np.linspace(0.0, 2 * np.pi, _DIRECTIONS, endpoint=False)
    dots = coords @ np.vstack([np.cos(angles), np.sin(angles)])
    starts = np.concatenate([[0], np.flatnonzero(np.diff(index)) + 1])
    support = np.maximum.reduceat(dots, starts, axis=0)  # (cells, directions)
    runs = _band_runs(support, taper, merge_tol, cover_tol, max(1, int(max_prisms)))
    ends = np.concatenate([starts, [len(coords)]])  # cell c's hull corners: coords[ends[c]:ends[c + 1]]
    bands = [[float(cuts[i]), float(cuts[j]), coords[ends[i]:ends[j]]] for i, j in runs]
    bands = _without_flat_bands(bands, tol)
    out = []
    for y0, y1, pts in bands:
        poly = _outer_hull2d(pts, tol)
        if poly is None:
            raise ValueError("the mesh encloses no area across Y; give a closed solid")
        inside = (cuts[:-1] >= y0 - tol) & (cuts[1:] <= y1 + tol)
        cells = hulls[inside]
        if len(cells) == 1:
            gaps = np.zeros(1)  # the band's prism is its cell's hull
        else:
            corners = shapely.points(poly)
            work = len(poly) * int(np.sum(shapely.get_num_coordinates(cells)))
            cells = cells if work <= _ERROR_WORK else _inscribed(cells)
            gaps = np.max(shapely.distance(corners[:, None], cells[None, :]), axis=0)
        out.append(_prism(poly, y0, y1, float(np.max(gaps + taper[inside]))))
    return tuple(out)


def _band_runs(support, taper, merge_tol: float, cover_tol: float, budget: int) -> list:
    """The cell runs [(i, j)] of `mesh_prisms`' bands (cells i..j-1): the fewest whose (sampled) error
    (`_greedy_bands`; support (cells, directions) and taper (cells,) mm) is at most merge_tol if that is at
    most `budget` bands, else at most cover_tol if that fits, else the smallest error that fits (bisection);
    then, within that count, the smallest error (bisection to `tol.band_bisection_rel`)."""
    runs = _greedy_bands(support, taper, merge_tol)
    if len(runs) > budget:
        runs = _greedy_bands(support, taper, cover_tol)
    if len(runs) > budget:  # the smallest error that fits the budget
        lo_tau = cover_tol
        hi_tau = (float(np.max(support.max(axis=0) - support.min(axis=0)) + taper.max())
                  + tol.band_bisection_abs)
        for _ in range(40):
            mid = 0.5 * (lo_tau + hi_tau)
            lo_tau, hi_tau = (
                (lo_tau, mid) if len(_greedy_bands(support, taper, mid)) <= budget else (mid, hi_tau)
            )
            if hi_tau - lo_tau <= tol.band_bisection_rel * hi_tau:
                break
        runs = _greedy_bands(support, taper, hi_tau)
    # the smallest error with that many bands (fewer bands only with a larger error)
    count = len(runs)
    lo_tau, hi_tau = (
        0.0,
        max(
            float(np.max(support[i:j].max(axis=0) - support[i:j].min(axis=0)) + taper[i:j].max())
            for i, j in runs
        ),
    )
    for _ in range(30):
        if hi_tau - lo_tau <= max(tol.band_bisection_rel * hi_tau, tol.band_bisection_abs):
            break
        mid = 0.5 * (lo_tau + hi_tau)
        lo_tau, hi_tau = (lo_tau, mid) if len(_greedy_bands(support, taper, mid)) <= count else (mid, hi_tau)
    runs = _greedy_bands(support, taper, hi_tau) if hi_tau > 0 else runs
    return runs


def _without_flat_bands(bands: list, tol: float) -> list:
    """`bands` [[y0, y1, points]] with every band of no area (a tip, an edge: no XZ hull beyond `tol` mm)
    joined to its neighbour (the one below, or above for the first)."""
    while len(bands) > 1:  # a band of no area (a tip, an edge) joins its neighbour
        flat = [k for k, (_, _, pts) in enumerate(bands) if _outer_hull2d(pts, tol) is None]
        if not flat:
            break
        k = flat[0]
        other = k - 1 if k > 0 else k + 1
        lo, hi = min(k, other), max(k, other)
        bands[lo:hi + 1] = [[bands[lo][0], bands[hi][1], np.vstack([bands[lo][2], bands[hi][2]])]]
    return bands


# ---------------------------------------------------------------------------------------------- motion
def _rot_matrix(theta, pivot, X) -> np.ndarray:
    """3x4 matrix of p = Rot(θ)·(q − pivot) + (X, 0, 0), Rot turning (x, z) counter-clockwise about Y."""
    c, s = math.cos(theta), math.sin(theta)
    px, pz = float(pivot[0]), float(pivot[1])
    return np.array([[c, 0.0, -s, X - (c * px - s * pz)],
                     [0.0, 1.0, 0.0, 0.0],
                     [s, 0.0, c, -(s * px + c * pz)]])


def pose_matrix(traj, side: str, theta: float, X: float | None = None) -> np.ndarray:
    """3x4 transform taking canonical body points (mm) to the side's jaw frame at angle θ (rad); X overrides
    the pivot's jaw-frame x (for the approach and release corridors)."""
    g = traj.geometry
    piv = g.vertices[pivot_index(g.vertices, [min(theta, just_before(traj.theta_d))])[0]]
    X = float(traj.offset(side, [theta])[0]) if X is None else float(X)
    return _rot_matrix(theta, piv, X)


def _pose3(points: np.ndarray, pivot, thetas, X) -> np.ndarray:
    """(m, k, 3) posed copies of points (k, 3) at angles thetas (m,) with pivot x offsets X (m,)."""
    rel_x = points[:, 0] - pivot[0]
    rel_z = points[:, 2] - pivot[1]
    c, s = np.cos(thetas)[:, None], np.sin(thetas)[:, None]
    x = c * rel_x - s * rel_z + np.asarray(X)[:, None]
    z = s * rel_x + c * rel_z
    y = np.broadcast_to(points[:, 1], x.shape)
    return np.stack([x, y, z], axis=-1)


# ---------------------------------------------------------------------------------------------- sweep
@dataclass(frozen=True, eq=False)
class Sweep3D:
    """Result of `sweep3d`: the region the mesh occupies relative to one jaw (jaw frame, mm).

    solid: manifold3d.Manifold containing every point of the part over approach,
    motion and release; it contains
        the union of the pieces' step hulls dilated by `certified_error`.
    certified_error: mm, the largest step bound used (<= tol): the union of step hulls may miss a swept point
        by at most this much. With method "auto" the sweep overshoots the true one by about this much (plus
        mitre corners, see `grasp.sweep`) plus `cover_error`; with "hulls" to first order in the angle step,
        at most half the largest displacement of a point within one step (docs/sweep3d.md).
    n_poses: poses evaluated (all pieces). pieces: the Piece tuple swept (canonical body frame): with
        method "auto" the exact prisms and the prism covers of the other pieces (`prism_cover`).
    cover_error: mm, the largest `Piece.cover_error` (how far a staircase cover may
    overshoot a tapered piece).
    regions: per piece, its 2D `SweptRegion` (jaw-frame XZ) with method "auto", None with method "hulls".
    clouds: per piece, with method "hulls" a tuple of (k, 3) posed point sets, one per step or corridor (jaw
        frame), whose hulls cover the piece's motion up to `bounds[i]`; () with method "auto".
    bounds: per piece, its certified error (mm). side: "right"/"left". seconds: build time.
    """

    solid: manifold3d.Manifold
    certified_error: float
    n_poses: int
    pieces: tuple
    regions: tuple
    clouds: tuple
    bounds: tuple
    side: str
    cover_error: float = 0.0
    seconds: float = 0.0


def _tree_union(solids: list) -> manifold3d.Manifold:
    """Pairwise tree union (LIBRARY-NOTES: batch_boolean grows as N^2)."""
    if not solids:
        return manifold3d.Manifold()
    return tree_union(solids)


_CUBE = np.array([[sx, sy, sz] for sx in (-1.0, 1.0) for sy in (-1.0, 1.0) for sz in (-1.0, 1.0)])


def _extrude_band(geom, y0: float, y1: float):
    """A shapely (Multi)Polygon in XZ extruded over [y0, y1] as a Manifold (empty for an empty geometry)."""
    contours = []
    for poly in _polygons(geom):
        poly = orient(poly, 1.0)
        contours.append(np.asarray(poly.exterior.coords, dtype=np.float64)[:-1])
        contours += [np.asarray(r.coords, dtype=np.float64)[:-1] for r in poly.interiors]
    if not contours:
        return manifold3d.Manifold()
    section = manifold3d.CrossSection([np.ascontiguousarray(c) for c in contours])
    # extrude along +Z, rotate [90, 0, 0]: (u, v, w) -> (u, -w, v), the solid spans y in [-(y1 - y0), 0]
    return (
        manifold3d.Manifold.extrude(section, float(y1 - y0))
        .rotate([90.0, 0.0, 0.0])
        .translate([0.0, y1, 0.0])
    )


def _polygons(geom) -> list:
    if geom is None or geom.is_empty:
        return []
    if isinstance(geom, Polygon):
        return [geom]
    return [g for g in getattr(geom, "geoms", []) if isinstance(g, Polygon) and not g.is_empty]


def sweep3d(mesh_planar, traj, side: str, tol: float = SWEEP_TOL, *, opening: float | None = None,
            method: str = "auto", max_pieces: int = MAX_PIECES, cover_tol: float = COVER_TOL,
            max_prisms: int = MAX_PRISMS, pieces: tuple | None = None) -> Sweep3D:
    """Certified region swept by the mesh relative to one jaw over approach, motion and release.

    mesh_planar: the part in its planar frame (mm; trimesh.Trimesh, manifold3d.Manifold or (V, F)), e.g.
        `planar_mesh(part)`. traj: the design's `Trajectory` (`design.best.traj`). side: "right" or "left".
    tol: mm, certified error budget (`grasp.motion.SWEEP_TOL` = 1 µm in the
    pipeline). opening: mm, the approach
        and release travel (`grasp.motion.jaw_opening(design.part)`; default the
        outline's width, i.e. no stroke limit).
    method: "auto" (every piece a prism, the pieces that are not covered by prisms, `prism_cover`; each prism
        swept exactly through its 2D sweep: what `swept3d_jaw` needs) or "hulls" (the exact convex
        pieces swept as 3D hulls of consecutive poses on the certified grid, grown by the bound; a
        general construction used to cross-check the prisms). max_pieces: see `convex_pieces`;
        cover_tol, max_prisms: see `mesh_prisms`.
    pieces: the prisms of `mesh_prisms` of this mesh (canonical frame) when already
    made (both jaws share them);
        with method "auto" only.
    Returns Sweep3D (jaw frame, mm). Raises ValueError for a mesh that is not this trajectory's part.
    """
    start = time.perf_counter()
    if method not in ("auto", "hulls"):
        raise ValueError(f"method must be 'auto' or 'hulls', got {method!r}")
    tol = float(tol)
    if not (math.isfinite(tol) and tol > 0):
        raise ValueError(f"tol must be a finite number > 0 mm, got {tol}")
    g = traj.geometry
    V, F = canonical_mesh(mesh_planar, g)
    if opening is None:
        opening = float(np.ptp(g.vertices[:, 0]))
    segs, trans = jaw_motion(traj, side, float(opening))
    if pieces is not None:
        if method != "auto" or any(p.kind != "prism" for p in pieces):
            raise ValueError("pieces must be the prisms of mesh_prisms, with method 'auto'")
        pieces = tuple(pieces)
    elif method == "auto":
        pieces = mesh_prisms(V, F, cover_tol=cover_tol, max_prisms=max_prisms)
    else:
        pieces = convex_pieces(V, F, max_pieces=max_pieces)
    solids, regions, clouds, bounds, n_poses = [], [], [], [], 0
    for piece in pieces:
        if method == "auto":
            region = swept_region(piece.polygon, segs, trans, tol=tol)
            regions.append(region)
            clouds.append(())
            bounds.append(region.certified_error)
            n_poses += region.n_poses
            solids.append(_extrude_band(region.polygon, piece.y0 - Y_OVERLAP, piece.y1 + Y_OVERLAP))
            continue
        pts = piece.points
        piece_clouds, bound = [], 0.0
        for seg in segs:
            angles, step_bounds = sweep_angles(pts[:, [0, 2]], seg, tol)
            bound = max(bound, float(np.max(step_bounds)))
            X = np.asarray(seg.offset(angles), dtype=np.float64)
            posed = _pose3(pts, seg.pivot, angles, X)
            piece_clouds += [np.vstack([posed[i], posed[i + 1]]) for i in range(len(angles) - 1)]
            n_poses += len(angles)
        for corridor in trans:
            ends = np.array([corridor.x_from, corridor.x_to])
            posed = _pose3(pts, corridor.pivot, np.full(2, corridor.theta), ends)
            piece_clouds.append(posed.reshape(-1, 3))
            n_poses += 2
        grow = (bound + _ALLOWANCE) * _CUBE
        solids += [
            manifold3d.Manifold.hull_points((c[:, None, :] + grow).reshape(-1, 3)) for c in piece_clouds
        ]
        regions.append(None)
        clouds.append(tuple(piece_clouds))
        bounds.append(bound)
    solid = _tree_union(solids)
    solid.num_tri()  # booleans are lazy: evaluate inside the timing
    return Sweep3D(solid=solid, certified_error=float(max(bounds)), n_poses=int(n_poses), pieces=pieces,
                   regions=tuple(regions), clouds=tuple(clouds), bounds=tuple(float(b) for b in bounds),
                   side=side, cover_error=float(max(p.cover_error for p in pieces)),
                   seconds=time.perf_counter() - start)


# ----------------------------------------------------------------------------------------------- jaw
def _snap_ranges(ranges, airs, half_width: float, wall: float, contains) -> list[tuple[float, float]]:
    """Grown Y ranges of the cut with no fin thinner than `wall` left along Y. A range ending closer than
    `wall` to a jaw face runs through the face. A run of material between two cuts lies between the end of
    one range a and the start of another b; when that gap is narrower than `wall`, the columns cut by both a
    and b that some part of the gap leaves uncut (no range covering that part cuts them) would hold a fin,
    and a is extended to b. contains(j, i): whether air j contains air i (see `_containment`)."""
    out = []
    for lo, hi in ranges:
        if lo < -half_width + wall:
            lo = -half_width - 1.0
        if hi > half_width - wall:
            hi = half_width + 1.0
        out.append([lo, hi])
    for _ in range(len(out)):
        changed = False
        for i, a in enumerate(out):
            for j, b in enumerate(out):
                if i != j and 0.0 < b[0] - a[1] < wall and _has_fin(i, j, out, airs, contains):
                    a[1] = b[0]
                    changed = True
        if not changed:
            break
    return [(lo, hi) for lo, hi in out]


def _has_fin(i: int, j: int, ranges, airs, contains) -> bool:
    """Whether columns cut by both ranges i and j keep material somewhere in the gap between them (see
    `_snap_ranges`)."""
    lo, hi = ranges[i][1], ranges[j][0]
    stops = sorted({lo, hi, *(v for r in ranges for v in r if lo < v < hi)})
    both = None
    for u, v in zip(stops[:-1], stops[1:], strict=True):
        covering = [k for k, r in enumerate(ranges) if k not in (i, j) and r[0] <= u and r[1] >= v]
        if any(contains(k, i) or contains(k, j) for k in covering):
            continue  # one air covering this part of the gap already cuts every column of i or of j
        if both is None:
            both = shapely.intersection(airs[i], airs[j])
            if _negligible(both, _CONTAIN_SLACK):
                return False
        left = shapely.difference(both, shapely.union_all([airs[k] for k in covering])) if covering else both
        if not _negligible(left, _CONTAIN_SLACK):
            return True
    return False


def _bands(ranges, half_width: float) -> list[tuple[float, float]]:
    """Consecutive Y bands of the jaw [-half_width, half_width], cut at every range end inside it."""
    stops = sorted({-half_width, half_width, *(v for r in ranges for v in r if -half_width < v < half_width)})
    merged = [stops[0]]
    for s in stops[1:]:
        if s - merged[-1] > _MIN_BAND:
            merged.append(s)
    merged[-1] = half_width
    return list(zip(merged[:-1], merged[1:], strict=True))


def _essential(indices, airs: list, contains) -> tuple:
    """The airs of `indices` that no other one of them contains, largest first (a contained air adds nothing
    to the union and would only perturb its boundary numerically), as a sorted tuple of indices."""
    keep = []
    for i in sorted(indices, key=lambda k: -airs[k].area):
        if not any(contains(j, i) for j in keep):
            keep.append(i)
    return tuple(sorted(keep))


#: Slack (mm) of the containment, fin and equal-band tests: leftovers thinner than twice this are numerical
#: noise (kept apart, they would make slivers that float32 STL coordinates cannot represent).
_CONTAIN_SLACK = tol.band_contain_slack


def _negligible(geom, slack: float) -> bool:
    """geom (a leftover of a difference) is thinner than 2 slack mm everywhere: empty, or its largest
    inscribed circle has a radius <= slack."""
    pieces = _polygons(geom)
    if not pieces:
        return True
    pieces = np.array(pieces, dtype=object)
    # a piece at most 2 slack thick has an area of at most slack x its perimeter: a cheap test first
    if np.any(shapely.area(pieces) > slack * shapely.length(pieces)):
        return False
    radii = shapely.length(shapely.maximum_inscribed_circle(pieces, slack / 4))
    return bool(np.max(radii) <= slack)


def _containment(airs: list, slack: float = _CONTAIN_SLACK):
    """contains(j, i): air j contains air i up to `slack` mm (memoised over one jaw)."""
    memo = {}

    def contains(j: int, i: int) -> bool:
        if (j, i) not in memo:
            memo[(j, i)] = _negligible(shapely.difference(airs[i], airs[j]), slack)
        return memo[(j, i)]

    return contains


def _split_negligible(geom, slack: float):
    """(the polygons of geom that are not negligible, the negligible ones), each as one geometry."""
    big, small = [], []
    for poly in _polygons(geom):
        (small if _negligible(poly, slack) else big).append(poly)
    return shapely.union_all(big) if big else Polygon(), shapely.union_all(small) if small else Polygon()


def _columns(stack, slack: float = _CONTAIN_SLACK) -> list:
    """The stacked bands [(y0, y1, material)] as disjoint XZ regions, each with the sorted band indices that
    hold material there: [(region, [k, ...]), ...]. Built band by band (each region split into its parts
    inside and outside the next band's material); a sliver thinner than 2 slack is given to its sibling, so
    that a band's boundary lying within slack of a region boundary snaps onto it (changing the material by at
    most slack) instead of leaving a step that float32 STL coordinates cannot hold."""
    regions = []
    for k, (_, _, material) in enumerate(stack):
        new, rest = [], material
        for region, bands in regions:
            inside, inside_small = _split_negligible(shapely.intersection(region, material), slack)
            outside, outside_small = _split_negligible(shapely.difference(region, material), slack)
            inside = shapely.union(inside, outside_small)
            outside = shapely.union(outside, inside_small)
            if not inside.is_empty and inside.area > 0:
                new.append((inside, bands + [k]))
            if not outside.is_empty and outside.area > 0:
                new.append((outside, bands))
            rest = shapely.difference(rest, region)
        rest, _ = _split_negligible(rest, slack)
        if not rest.is_empty and rest.area > 0:
            new.append((rest, [k]))
        regions = new
    return regions


def _stack_solid(stack) -> manifold3d.Manifold:
    """The union of the bands [(y0, y1, material)] extruded along Y (consecutive bands, y1 of one = y0 of the
    next), as one Manifold. Built directly as a mesh (`_stack_mesh`); if that mesh is not 2-manifold (material
    of two columns touching only along an edge), by a union of the columns' prisms instead."""
    columns = _columns(stack)
    mesh = _stack_mesh(stack, columns)
    if mesh is not None:
        return mesh
    solids = []
    for region, bands in columns:
        start = bands[0]
        for prev, k in zip(bands, bands[1:] + [None], strict=True):
            if k is not None and k == prev + 1:
                continue
            solids.append(_extrude_band(region, stack[start][0], stack[prev][1]))
            start = k
    return _tree_union(solids)


def _stack_mesh(stack, columns):
    """The stacked bands as a closed triangle mesh, or None when it would not be manifold.

    The columns' boundaries are noded and polygonized into faces, each holding material in a set of
    bands. Caps (triangulated faces) close every run of bands; walls (quads, one per noded edge and band)
    stand where the two faces beside an edge differ in that band. Every vertex is shared exactly, so no
    boolean is needed (a union of prisms sharing walls and caps spends most of its time on their
    coincident faces). Returns a Manifold."""
    levels = [stack[0][0]] + [yb for _, yb, _ in stack]
    faces = _noded_faces(columns)
    if faces is None:
        return None
    n_bands = len(stack)
    flags = _face_bands(faces, columns, n_bands)
    vid: dict = {}
    verts: list = []

    def vertex(xz, level):
        key = (xz[0], xz[1], level)
        if key not in vid:
            vid[key] = len(verts)
            verts.append((xz[0], levels[level], xz[1]))
        return vid[key]

    tris = []
    left_of: dict = {}
    for i, face in enumerate(faces):
        contours = [np.asarray(face.exterior.coords)[:-1]] + [
            np.asarray(r.coords)[:-1] for r in face.interiors
        ]
        for c in contours:
            for p, q in zip(c, np.roll(c, -1, axis=0), strict=True):
                left_of[(p[0], p[1], q[0], q[1])] = i
        row = flags[i]
        if not row.any():
            continue
        pts = np.vstack(contours)
        local = manifold3d.triangulate([np.ascontiguousarray(c) for c in contours])
        for k in range(n_bands + 1):
            below = row[k - 1] if k > 0 else False
            above = row[k] if k < n_bands else False
            if below == above:
                continue
            ids = [vertex(pt, k) for pt in pts]
            for t in local:
                a, b, c = ids[t[0]], ids[t[1]], ids[t[2]]
                tris.append((a, b, c) if above else (a, c, b))  # counter-clockwise in (x, z) faces -Y
    outside = len(faces)
    for (px, pz, qx, qz), i in left_of.items():
        j = left_of.get((qx, qz, px, pz), outside)
        if j < i and j != outside:
            continue  # each inner edge once
        for k in range(n_bands):
            if flags[i, k] == flags[j, k]:
                continue
            a0, b0 = vertex((px, pz), k), vertex((qx, qz), k)
            a1, b1 = vertex((px, pz), k + 1), vertex((qx, qz), k + 1)
            if flags[i, k]:  # material on the left of p -> q: the wall faces right
                tris += [(a0, b1, b0), (a0, a1, b1)]
            else:
                tris += [(a0, b0, b1), (a0, b1, a1)]
    return _closed_manifold(verts, tris)


def _noded_faces(columns) -> list | None:
    """The faces (counter-clockwise polygons of positive area, mm) the columns' region boundaries cut the
    XZ plane into (noded and polygonized), or None when the columns have no region."""
    rings = []
    for region, _ in columns:
        for poly in _polygons(region):
            rings.append(poly.exterior)
            rings.extend(poly.interiors)
    if not rings:
        return None
    faces = [orient(f, 1.0) for f in shapely.get_parts(shapely.polygonize_full(
        [shapely.node(MultiLineString([np.asarray(r.coords) for r in rings]))])[0])]
    return [f for f in faces if f.area > 0]


def _face_bands(faces: list, columns, n_bands: int) -> np.ndarray:
    """(len(faces) + 1, n_bands) bool: the bands in which each face holds material (that of the column whose
    region covers the face's representative point); the last row, outside every face, holds none."""
    regions = np.array([r for r, _ in columns], dtype=object)
    flags = np.zeros((len(faces) + 1, n_bands), dtype=bool)
    tree = shapely.STRtree(regions)
    for i, face in enumerate(faces):
        probe = face.representative_point()
        hits = [h for h in tree.query(probe) if regions[h].covers(probe)]
        if hits:
            flags[i, columns[hits[0]][1]] = True
    return flags


def _closed_manifold(verts: list, tris: list):
    """A manifold3d.Manifold of the triangles `tris` (vertex ids) over `verts` (x, y, z mm), or None when
    they are no closed 2-manifold (an edge not shared by exactly two triangles, or manifold3d rejects it)."""
    if not tris:
        return None
    tri = np.asarray(tris, dtype=np.int64)
    edges = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    if (np.unique(edges, axis=0, return_counts=True)[1] != 2).any():
        return None  # columns touching only along an edge: not a 2-manifold (trimesh would call it open)
    try:
        solid = manifold3d.Manifold(manifold3d.Mesh64(np.ascontiguousarray(verts, dtype=np.float64),
                                                      np.ascontiguousarray(tris, dtype=np.uint64)))
    except Exception:  # noqa: BLE001 - manifold3d rejects a non-manifold mesh; the caller falls back
        return None
    if solid.status().name != "NoError" or solid.is_empty():
        return None
    return solid


def tooth_zones(teeth, spec):
    """Union of the discs (XZ) of `profiles.tooth_zone_radius` about each tooth: the material that belongs to
    the teeth (disc, neck root, fillets), excluded from the body clearance checks."""
    return shapely.union_all([disc(t.centre, tooth_zone_radius(t, spec)) for t in teeth])


def swept3d_jaw(
    profile2d_block, sweep: Sweep3D, inputs, style: str = "swept", *, bands_out: list | None = None
):
    """A jaw solid cut from the 3D sweep (jaw frame, mm; manifold3d.Manifold).

    profile2d_block: the 2D JawProfile of the same jaw and style
    (`profiles.swept_profile(inputs)`): its `block`,
        `teeth`, `mount`, `holes`, `width`, `base_width` and the material of its teeth are reused.
        sweep: the `sweep3d` of the same side. inputs: the side's JawInputs (gripper parameters). style:
        "swept" or "tips" (must be the profile's).
    The jaw is the block extruded over the profile's width, minus the sweep grown by the clearance: each
    prism's machinable 2D air (`profiles.machinable_air`, which contains its sweep ⊕ clearance) over its Y
    range grown by the clearance (a cylinder contains the ball). Y is cut into bands at those ranges; in
    each band the material is the 2D profile pipeline: block minus the airs present, opening by wall_min/2,
    the 2D profile's teeth (its material within `profiles.tooth_zone_radius` of each tooth or outside the
    block: discs and necks) added, closing by the tool radius, nothing below table_gap. A range ending
    within wall_min of a jaw face runs through it and gaps narrower than wall_min that would leave a fin
    are closed (`_snap_ranges`), so no fin thinner than wall_min is left along Y. The stack becomes one
    closed mesh (`_stack_solid`), the mounting features of `solids.jaw_solid` are added, and the largest
    connected body is kept (a detached tooth raises).
    bands_out: if a list is given, (y0, y1, shapely material) of every band is appended (for tests and DXF).
    """
    _check_swept3d_arguments(profile2d_block, sweep, inputs, style)
    prof = profile2d_block
    spec = inputs.spec
    x0, z0, x1, z1 = prof.block
    block = box(x0, z0, x1, z1)
    # the teeth as the 2D profile made them: its material in the tooth zones and outside the block (the necks
    # of the "tips" style cross free space to the block); the bands rebuild the rest
    teeth2d = prof.polygon.difference(block.difference(tooth_zones(prof.teeth, spec)))
    airs, bands, actives = _band_airs(sweep, prof.width / 2, spec)
    stack = _band_materials(bands, actives, airs, block, teeth2d, spec)
    if bands_out is not None:
        bands_out.extend(stack)
    body = _stack_solid(stack)
    expected = sum((yb - ya) * m.area for ya, yb, m in stack)
    if not abs(body.volume() - expected) <= tol.stack_volume_rel * expected + tol.stack_volume_rel:
        raise RuntimeError(
            f"{inputs.side} jaw (3D sweep): the stacked bands have {body.volume():.6f} mm^3, their "
            f"profiles {expected:.6f} mm^3 (a failed union; please report this part)"
        )
    solid = _main_body(cut_key_groove(mount_features(body, prof), prof, inputs.spec.interface), prof,
                       inputs.side)
    solid.num_tri()
    return solid


def _check_swept3d_arguments(prof, sweep, inputs, style: str) -> None:
    """Raise ValueError unless `swept3d_jaw`'s profile, sweep (of prisms) and inputs are of one jaw and
    style (a caller's mistake, not the part's)."""
    if not isinstance(prof, JawProfile):
        raise ValueError(f"profile2d_block must be a JawProfile, got {type(prof).__name__}")
    if not isinstance(sweep, Sweep3D):
        raise ValueError(f"sweep must be a Sweep3D, got {type(sweep).__name__}")
    if any(region is None for region in sweep.regions):
        raise ValueError("swept3d_jaw needs a sweep of prisms: build it with sweep3d(..., method='auto')")
    if style != prof.style:
        raise ValueError(f"style {style!r} does not match the profile's style {prof.style!r}")
    if prof.side != inputs.side or sweep.side != inputs.side:
        raise ValueError(
            f"profile ({prof.side}), sweep ({sweep.side}) and inputs ({inputs.side}) must be the same jaw"
        )


def _band_airs(sweep: Sweep3D, half: float, spec) -> tuple:
    """(airs, bands, actives) of a 3D jaw of half-width `half` (mm): each prism's machinable 2D air (its
    sweep ⊕ clearance, `profiles.machinable_air`), the Y bands (y0, y1) the prisms' ranges (grown by the
    clearance, snapped by `_snap_ranges`) cut [−half, half] into, and per band the indices of the airs
    present there (only the essential ones; neighbouring bands with the same airs merged)."""
    c, tool, wall = spec.clearance, spec.tool_radius, spec.wall_min
    airs, ranges = [], []
    for piece, region in zip(sweep.pieces, sweep.regions, strict=True):
        poly = shapely.simplify(region.polygon.buffer(2 * SWEEP_SIMPLIFY, quad_segs=4), SWEEP_SIMPLIFY)
        airs.append(machinable_air(poly, c, tool))
        ranges.append((piece.y0 - Y_OVERLAP - c, piece.y1 + Y_OVERLAP + c))
    contains = _containment(airs)
    ranges = _snap_ranges(ranges, airs, half, wall, contains)
    bands, actives = [], []
    for ya, yb in _bands(ranges, half):
        active = _essential(
            [i for i, (lo, hi) in enumerate(ranges)
             if lo < yb - tol.band_overlap_min and hi > ya + tol.band_overlap_min],
            airs, contains
        )
        if bands and actives[-1] == active:
            bands[-1] = (bands[-1][0], yb)  # same air: one band (stacked equal prisms only slow the union)
        else:
            bands.append((ya, yb))
            actives.append(active)
    return airs, bands, actives


def _band_materials(bands, actives, airs, block, teeth2d, spec) -> list:
    """[(y0, y1, material)] of a 3D jaw: in each band the 2D profile pipeline (the block minus the band's
    airs, opened by wall_min/2, the 2D profile's teeth `teeth2d` added, closed by the tool radius, nothing
    below table_gap, the block's bottom); neighbouring bands of the same material (within
    `_CONTAIN_SLACK`) merged."""
    wall, tool = spec.wall_min, spec.tool_radius
    above = box(-1e9, block.bounds[1], 1e9, 1e9)
    stack = []  # (y0, y1, material)
    for (ya, yb), active in zip(bands, actives, strict=True):
        body = block.difference(shapely.union_all([airs[i] for i in active])) if active else block
        body = profiles.opening(body, wall / 2)  # `opening` is the corridors' length elsewhere here
        material = shapely.intersection(closing(shapely.union(body, teeth2d), tool), above)
        if stack and _negligible(shapely.symmetric_difference(stack[-1][2], material), _CONTAIN_SLACK):
            stack[-1] = (stack[-1][0], yb, stack[-1][2])  # the same material as the band below: one band
        else:
            stack.append((ya, yb, material))
    return stack


def _main_body(solid, prof, side: str):
    """The largest connected body of a 3D jaw `solid` (islands no band connects to the body: the 2D profile
    drops them too); raise RuntimeError when a tooth of `prof` is not in it."""
    parts = solid.decompose()
    if len(parts) <= 1:
        return solid
    solid = max(parts, key=lambda m: m.volume())
    for tooth in prof.teeth:
        cube = manifold3d.Manifold.cube([tol.tooth_probe] * 3, True).translate(
            [tooth.centre[0], 0.0, tooth.centre[1]]
        )
        if (solid ^ cube).volume() <= 0:
            raise RuntimeError(f"{side} jaw (3D sweep): tooth {tooth.name} is detached from the body")
    return solid


# ---------------------------------------------------------------------------------------------- glue
def build_3d_swept_jaws(design, inputs, *, tol: float | None = None, profiles_2d: dict | None = None,
                        details: dict | None = None) -> dict:
    """{side: Manifold} swept-style jaws cut from the 3D sweep of the design's part (canonical jaw frames,
    mm, the frames of `Built.solids`; mirror them for a mirrored part as build_and_check does).

    design: `jawgen.design(part)` result; inputs: `build.jaw_inputs(design)`. profiles_2d: optional
    {side: swept JawProfile} already built (else `profiles.swept_profile(inputs[side])`). tol: certified sweep
    error (default build.SWEEP_TOL). details: if a dict is given, it receives {side: {"sweep": Sweep3D,
    "profile": JawProfile, "seconds": float}}.
    """
    tol = SWEEP_TOL if tol is None else tol
    mesh = planar_mesh(design.part)
    traj = design.best.traj
    out = {}
    for side in ("right", "left"):
        start = time.perf_counter()
        prof = (profiles_2d or {}).get(side) or profiles.swept_profile(inputs[side])
        sw = sweep3d(mesh, traj, side, tol, opening=jaw_opening(design.part))
        out[side] = swept3d_jaw(prof, sw, inputs[side], "swept")
        if details is not None:
            details[side] = {"sweep": sw, "profile": prof, "seconds": time.perf_counter() - start}
    return out


def clearance_gaps_3d(solid, mesh_planar, traj, side: str, thetas, clearance: float, *, teeth=(), spec=None,
                      opening: float | None = None, corridor_samples: int = 4, progress=None) -> tuple:
    """(gaps (m,), angles (m,)): the distance (mm) between the jaw solid with its teeth removed and the posed
    mesh at each sampled pose, and the pose's angle (rad); what `checks.check_clearance_3d` judges.

    solid: the jaw (jaw frame). mesh_planar, traj, side: as for `sweep3d`. thetas: angles (rad) in [0, θd].
    clearance: mm, the gap the jaw body must keep. teeth: the profile's teeth (`JawProfile.teeth`); the
    discs of `profiles.tooth_zone_radius` about them (through the whole jaw along Y) are removed before
    measuring, as in `checks.check_body_clearance`. spec: GripperSpec for the zone radius (default inputs'
    defaults). opening: mm; when given, `corridor_samples` poses along each of the approach and release
    corridors follow the thetas'. Uses manifold3d `min_gap` with a search length of clearance +
    `GAP_SEARCH` (a farther pose reports that length; the pass/fail outcome is that of an unlimited search,
    and min_gap's cost grows fast with the length).
    progress: optional callable, called with no argument after each pose is measured.
    """
    spec = profiles.gripper_spec(spec)
    g = traj.geometry
    V, F = canonical_mesh(mesh_planar, g)
    part = _manifold(V, F)
    body = solid
    if teeth:
        lo, hi = solid.bounding_box()[1] - 1.0, solid.bounding_box()[4] + 1.0
        zones = _extrude_band(tooth_zones(teeth, spec), lo, hi)
        body = solid - zones
    poses = [(float(t), pose_matrix(traj, side, float(t))) for t in np.atleast_1d(np.asarray(thetas, float))]
    if opening is not None and corridor_samples > 0:
        _, trans = jaw_motion(traj, side, float(opening))
        for corridor in trans:
            for f in np.linspace(0.0, 1.0, int(corridor_samples)):
                X = corridor.x_from + f * (corridor.x_to - corridor.x_from)
                poses.append((corridor.theta, _rot_matrix(corridor.theta, corridor.pivot, X)))
    search = float(clearance) + GAP_SEARCH
    gaps = []
    for _, T in poses:
        gaps.append(body.min_gap(part.transform(T), search))
        if progress is not None:
            progress()
    return np.array(gaps), np.array([theta for theta, _ in poses])
