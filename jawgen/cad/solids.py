"""Jaw solids: a profile extruded along Y plus a mounting base (jawgen issue 4, item 2).

The profile (XZ, mm) is extruded over the part thickness plus a finger margin each side, centred on y = 0.
The mount strip at the top of the profile (above every part pose) carries two counterbored bolt holes along
Y: the jaw is screwed flat against the side face of the gripper's jaw slide (the +Y face of the mount strip),
with socket-head screws entering from the -Y face, whose heads sit in the counterbores. Where the finger is
thinner than ``mount_base_thickness`` the strip is thickened to that width (centred on y = 0), so the
counterbore always leaves at least ``wall_min`` under the screw head.

manifold3d extrudes along +Z; ``rotate([90, 0, 0])`` maps the section's (u, v) to (x, z) with the extrusion
along -Y, then a translation centres it. Circles use segments for a chord sagitta of at most ``CHORD_TOL``.

Without a thickened strip the jaw is meshed directly as a stepped extrusion (`_stepped_mesh`: caps, step
annuli and walls sharing every vertex, no boolean; about a third of the boolean construction's time); with
one, or when that mesh cannot be built, by booleans (`_boolean_solid`). Both give the same solid up to the
triangulation and the boolean path's simplification (< SIMPLIFY_TOL).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry.polygon import orient

from jawgen.cad.profiles import JawInputs, JawProfile

from ..constants import tol
from ..errors import InfeasibleGeometry

#: Largest chord sagitta (mm) of a mount hole circle.
CHORD_TOL = tol.hole_chord


def circle_segments(radius: float, chord_tol: float = CHORD_TOL) -> int:
    """Segments for a circle of radius (mm) whose chords stay within chord_tol of it:
    a multiple of 4, >= 32."""
    if radius <= chord_tol:
        return 32
    n = math.ceil(math.pi / math.acos(1.0 - chord_tol / radius))
    return max(32, 4 * math.ceil(n / 4))


def _section(polygon):
    """CrossSection of a shapely polygon: exterior counter-clockwise, holes clockwise (Positive fill rule)."""
    import manifold3d

    polygon = orient(polygon, 1.0)
    contours = [np.asarray(polygon.exterior.coords)[:-1]]
    contours += [np.asarray(ring.coords)[:-1] for ring in polygon.interiors]
    return manifold3d.CrossSection([np.ascontiguousarray(c, dtype=np.float64) for c in contours])


def extrude_xz(polygon, width: float):
    """A shapely XZ polygon (mm) extruded along Y over [-width/2, width/2] as a manifold3d.Manifold."""
    import manifold3d

    if width <= 0:
        raise ValueError(f"width must be > 0 mm, got {width}")
    solid = manifold3d.Manifold.extrude(_section(polygon), float(width))
    return solid.rotate([90.0, 0.0, 0.0]).translate([0.0, width / 2, 0.0])


def _circle_xz(centre, radius: float) -> np.ndarray:
    """The vertices (n, 2) of `_circle`, counter-clockwise, x and z in mm."""
    n = circle_segments(radius)
    a = 2 * np.pi * np.arange(n) / n
    return np.column_stack([centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a)])


def _circle(centre, radius: float):
    """The XZ section (shapely Polygon, mm) of `y_cylinder`: the circle's inscribed polygon with
    `circle_segments(radius)` vertices."""
    return shapely.Polygon(_circle_xz(centre, radius))


def y_cylinder(centre, radius: float, y0: float, y1: float):
    """Cylinder along Y from y0 to y1 through the XZ point centre (mm), a manifold3d.Manifold whose section is
    `_circle(centre, radius)` (`circle_segments(radius)` sides: its chords' sagitta is at most CHORD_TOL)."""
    import manifold3d

    cyl = manifold3d.Manifold.cylinder(y1 - y0, radius, radius, circle_segments(radius), False)
    # rotate([90, 0, 0]) sends +Z to -Y: the cylinder spans y in [-(y1 - y0), 0]
    return cyl.rotate([90.0, 0.0, 0.0]).translate([float(centre[0]), y1, float(centre[1])])


#: mm, manifold3d simplification tolerance applied to a jaw solid built with booleans (`_boolean_solid`)
SIMPLIFY_TOL = tol.solid_simplify
#: mm, consecutive profile vertices closer than this (or than 4 float32 steps of the largest
#: coordinate) are merged before the direct mesh is built: a binary STL stores float32, which
#: would merge them and break watertightness
MERGE_TOL = tol.profile_vertex_merge
#: Vertices of the polygon around each hole that splits the cap triangulation (`_stepped_mesh`).
_SPLIT_SEGMENTS = 16


def _drop_close(ring: np.ndarray, tol: float) -> np.ndarray:
    """A closed ring (n, 2) without the vertices closer than tol (mm) to the previous vertex kept."""
    while True:
        close = np.hypot(*(ring - np.roll(ring, 1, axis=0)).T) < tol  # vertex k within tol of vertex k - 1
        if not close.any():
            return ring
        # the first of each run (its predecessor stays); the rest is seen again
        first = close & ~np.roll(close, 1)
        if not first.any():
            return ring[:1]  # every vertex within tol of the next: nothing left
        ring = ring[~first]


def _float32_distinct(xz: np.ndarray) -> bool:
    """True when no two points (n, 2) of one plane become equal in float32 (what an
    STL reader would merge)."""
    key = np.ascontiguousarray(xz, dtype=np.float32) + np.float32(0.0)  # -0.0 -> 0.0
    key = key.view(np.uint64).ravel()
    return len(np.unique(key)) == len(key)


def _triangulate(polygons) -> np.ndarray:
    """manifold3d.triangulate of XZ polygons (counter-clockwise outer, clockwise holes): (k, 3) int64 indices
    into their points in order, triangles counter-clockwise."""
    import manifold3d

    return np.asarray(manifold3d.triangulate([np.ascontiguousarray(p) for p in polygons]), dtype=np.int64)


def _ring_between(outer: np.ndarray, outer_start: float, inner: np.ndarray, inner_start: float) -> np.ndarray:
    """Triangles (k, 3) of the region between two concentric regular polygons, both counter-clockwise,
    vertex j of a ring with n vertices at the angle start + 2 pi j / n (rad, 0 <= start < 2 pi / n)
    about the common centre; indices into the outer vertices followed by the inner ones,
    counter-clockwise. The rings are zipped in the order of their edges' mid-angles. For concentric
    regular polygons, the inner one inside the outer's incircle, every triangle is valid: an outer edge
    has every inner vertex on its inner side, and the outer vertex joined to an inner edge is within
    half an outer step of it in angle, hence beyond its line. Should a triangle not be strictly
    counter-clockwise (rings not as described), the region is ear-clipped instead."""
    import manifold3d

    m, n = len(outer), len(inner)
    mids = np.concatenate([outer_start + 2 * np.pi * (np.arange(m) + 0.5) / m,
                           inner_start + 2 * np.pi * (np.arange(n) + 0.5) / n])
    # per step: advance along the outer ring, else the inner one
    step_outer = np.argsort(mids, kind="stable") < m
    o = np.cumsum(step_outer) - step_outer
    i = np.cumsum(~step_outer) - ~step_outer
    tri = np.where(step_outer[:, None],
                   np.column_stack([o % m, (o + 1) % m, m + i % n]),
                   np.column_stack([m + (i + 1) % n, m + i % n, o % m]))
    pts = np.vstack([outer, inner])
    a, b, c = pts[tri[:, 0]], pts[tri[:, 1]], pts[tri[:, 2]]
    if np.all((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]) > 0):
        return tri
    tri = np.asarray(manifold3d.triangulate([np.ascontiguousarray(outer), np.ascontiguousarray(inner[::-1])]),
                     dtype=np.int64)
    return np.where(tri < m, tri, m + (n - 1) - (tri - m))  # the hole was passed clockwise


def _stepped_mesh(profile: JawProfile):
    """The jaw of a profile with base_width <= width, meshed directly (no boolean); a manifold3d.Manifold, or
    None when the mesh cannot be built this way (a counterbore not strictly inside the profile, counterbores
    too close, vertices an STL would merge, ...): the caller then uses `_boolean_solid`.

    The solid is the profile (XZ, mm) extruded over y in [-w/2, w/2], w = profile.width, minus each bolt
    circle and, over [-w/2, -w/2 + cbore_depth], minus the counterbore circle: the circles of `_circle`, so
    the geometry is the boolean construction's up to the triangulation (and profile vertices within
    MERGE_TOL, or 4 float32 steps, of the previous one dropped). Faces: the cap at y = -w/2 (profile minus
    counterbores), the cap at +w/2 (profile minus bolts), the step annulus of each hole (counterbore minus
    bolt, facing -Y), the walls of the profile's rings over the whole width, of each counterbore over its
    depth and of each bolt hole over the rest; every vertex is shared between the faces that meet there. A
    counter-clockwise triangle in (x, z) faces -Y (`extrude_xz` maps the section's (u, v) to (x, z)).
    """
    polygon = profile.polygon
    if not isinstance(polygon, shapely.Polygon) or polygon.is_empty:
        return None
    width = float(profile.width)
    y0, y1 = -width / 2, width / 2
    # exterior counter-clockwise, interiors clockwise: material left of every edge
    polygon = orient(polygon, 1.0)
    rings, merge = _stl_rings(polygon)
    if rings is None:
        return None
    margin = 10 * merge  # circles stay this far from the profile's edges and from each other
    holes = _stepped_holes(profile, polygon, margin)
    if holes is None:
        return None

    verts: list = []
    count = 0

    def block(xz, y):
        """Vertex ids of the XZ points (k, 2) at height y."""
        nonlocal count
        verts.append(np.column_stack([xz[:, 0], np.full(len(xz), y), xz[:, 1]]))
        count += len(xz)
        return np.arange(count - len(xz), count)

    lo = [block(r, y0) for r in rings]
    hi = [block(r, y1) for r in rings]
    walls = list(zip(lo, hi, strict=True))
    tris = []

    # A regular polygon around each hole, between the counterbore and the room left about it, splits each
    # cap: the profile's long rings are then ear-clipped once for both caps (ear clipping dominates the
    # cost), and the rest of each cap lies between concentric rings (`_ring_between`).
    cos = math.cos(math.pi / _SPLIT_SEGMENTS)
    split = all((h.cbore_radius + margin) / cos < h.room - margin for h in holes)
    holes_lo, holes_hi = [], []  # (clockwise hole polygon, its vertex ids) in each cap's triangulation

    def between(outer, outer_start, inner, inner_start, ids, up):
        t = np.concatenate(ids)[_ring_between(outer, outer_start, inner, inner_start)]
        tris.append(t[:, ::-1] if up else t)

    for hole in holes:
        centre, room = hole.centre, hole.room
        # counter-clockwise, vertex 0 at angle 0
        cb, bolt = _circle_xz(centre, hole.cbore_radius), _circle_xz(centre, hole.bolt_radius)
        cb_lo, cb_step = block(cb, y0), block(cb, hole.step_y)
        bolt_step, bolt_hi = block(bolt, hole.step_y), block(bolt, y1)
        # the material is outside the circles: their walls run clockwise
        walls += [(cb_lo[::-1], cb_step[::-1]), (bolt_step[::-1], bolt_hi[::-1])]
        between(cb, 0.0, bolt, 0.0, [cb_step, bolt_step], False)  # the step annulus faces -Y
        if split:
            ring = _split_ring(centre, ((hole.cbore_radius + margin) / cos + room - margin) / 2)
            ring_lo, ring_hi = block(ring, y0), block(ring, y1)
            between(ring, np.pi / _SPLIT_SEGMENTS, cb, 0.0, [ring_lo, cb_lo], False)
            between(ring, np.pi / _SPLIT_SEGMENTS, bolt, 0.0, [ring_hi, bolt_hi], True)
            holes_lo.append((ring[::-1], ring_lo[::-1]))
            holes_hi.append((ring[::-1], ring_hi[::-1]))
        else:
            holes_lo.append((cb[::-1], cb_lo[::-1]))
            holes_hi.append((bolt[::-1], bolt_hi[::-1]))
    tris += _cap_faces(rings, lo, hi, holes_lo, holes_hi, split)
    tris += _wall_faces(walls)
    return _manifold_of(verts, tris)


def _manifold_of(verts: list, tris: list):
    """The manifold3d.Manifold of vertex blocks [(k, 3)] (mm) and triangle blocks [(t, 3)] of vertex ids into
    their concatenation; None when manifold3d refuses it (not a closed 2-manifold) or it is empty."""
    import manifold3d

    mesh = manifold3d.Mesh64(np.ascontiguousarray(np.vstack(verts)),
                             np.ascontiguousarray(np.vstack(tris), dtype=np.uint64))
    solid = manifold3d.Manifold(mesh)
    return None if solid.status() != manifold3d.Error.NoError or solid.is_empty() else solid


def _split_ring(centre, radius: float) -> np.ndarray:
    """(_SPLIT_SEGMENTS, 2) the counter-clockwise regular polygon (XZ, mm) about a hole that splits a cap of
    `_stepped_mesh`, its vertices at odd multiples of π / _SPLIT_SEGMENTS."""
    angle = np.pi * (2 * np.arange(_SPLIT_SEGMENTS) + 1) / _SPLIT_SEGMENTS
    return np.column_stack([centre[0] + radius * np.cos(angle), centre[1] + radius * np.sin(angle)])


def _stl_rings(polygon) -> tuple:
    """(rings, merge): the rings (k, 2) of an oriented profile polygon (exterior first, mm) with each vertex
    within `merge` of the previous one dropped, merge = max(MERGE_TOL, 4 float32 steps of the largest
    coordinate); (None, merge) when a ring collapses or two vertices would be one float32 point in an STL."""
    raw = [np.asarray(polygon.exterior.coords, dtype=np.float64)[:-1]]
    raw += [np.asarray(r.coords, dtype=np.float64)[:-1] for r in polygon.interiors]
    scale = max(float(np.abs(r).max()) for r in raw)
    merge = max(MERGE_TOL, 4 * float(np.finfo(np.float32).eps) * scale)
    rings = [_drop_close(r, merge) for r in raw]
    if any(len(r) < 3 for r in rings) or not _float32_distinct(np.vstack(rings)):
        return None, merge
    return rings, merge


@dataclass(frozen=True)
class _StepHole:
    """A mount hole of a directly meshed jaw (`_stepped_mesh`): centre (2,) XZ mm, the counterbore's and the
    bolt's radii (mm), step_y the y (mm) where the counterbore ends, room the free radius (mm) about the
    centre (to the profile's boundary and half-way to the other holes)."""
    centre: np.ndarray
    cbore_radius: float
    bolt_radius: float
    step_y: float
    room: float


def _stepped_holes(profile: JawProfile, polygon, margin: float) -> list | None:
    """The `_StepHole`s of `profile`'s mount holes in its (oriented) `polygon`, or None when one cannot be
    meshed directly: a circle within `margin` (mm) of another circle, of the profile's boundary or of a cap
    (depth), or a centre outside the profile."""
    width = float(profile.width)
    boundary = polygon.boundary
    found = []  # (centre, cbore radius, bolt radius, step y, room)
    for hole in profile.holes:
        bolt_radius, cbore_radius, depth = hole.diameter / 2, hole.cbore_diameter / 2, hole.cbore_depth
        if not (bolt_radius > margin and cbore_radius > bolt_radius + margin
                and margin < depth < width - margin):
            return None
        centre = shapely.Point(float(hole.centre[0]), float(hole.centre[1]))
        room = boundary.distance(centre)
        if not (polygon.contains(centre) and room > cbore_radius + margin):
            return None
        found.append([np.asarray(hole.centre, dtype=np.float64), cbore_radius, bolt_radius,
                      -width / 2 + depth, room])
    for i, a in enumerate(found):
        for b in found[i + 1:]:
            gap = float(np.hypot(*(a[0] - b[0])))
            if not gap > a[1] + b[1] + margin:
                return None
            a[4] = min(a[4], gap / 2)
            b[4] = min(b[4], gap / 2)
    return [_StepHole(*hole) for hole in found]


def _cap_faces(rings, lo, hi, holes_lo, holes_hi, split: bool) -> list:
    """The triangles (vertex ids (t, 3)) of the caps at y = -w/2 (`lo`: the rings' ids there, facing -Y) and
    +w/2 (`hi`, facing +Y) of `_stepped_mesh`: the profile's rings minus the hole polygons of each cap
    (holes_lo, holes_hi: (clockwise polygon, its ids)); with `split` both caps share one triangulation."""
    faces = []
    if split:
        t = _triangulate(rings + [p for p, _ in holes_lo])
        faces.append(np.concatenate(lo + [i for _, i in holes_lo])[t])
        faces.append(np.concatenate(hi + [i for _, i in holes_hi])[t][:, ::-1])
    else:
        faces.append(
            np.concatenate(lo + [i for _, i in holes_lo])[_triangulate(rings + [p for p, _ in holes_lo])]
        )
        t = _triangulate(rings + [p for p, _ in holes_hi])
        faces.append(np.concatenate(hi + [i for _, i in holes_hi])[t][:, ::-1])
    return faces


def _wall_faces(walls) -> list:
    """The triangles of the walls between rings of vertex ids (a0 at one y, a1 at another): the material is
    left of each edge p -> q (p at a0, q at b0), so the wall faces right."""
    faces = []
    for a0, a1 in walls:
        b0, b1 = np.roll(a0, -1), np.roll(a1, -1)
        faces.append(np.column_stack([a0, b1, b0]))
        faces.append(np.column_stack([a0, a1, b1]))
    return faces


def _boolean_solid(profile: JawProfile, *, simplify: bool = True):
    """The jaw of any profile built with manifold3d booleans (the thickened mount strip, or the fallback of
    `_stepped_mesh`), simplified by SIMPLIFY_TOL unless simplify is False. A manifold3d.Manifold (mm)."""
    # the bolt holes run along Y through the whole finger: cut them from the profile before extruding (two 3D
    # booleans fewer a jaw); only a base strip wider than the finger needs them cut in 3D as well
    through = [hole for hole in profile.holes if hole.depth is None]
    bolts = [_circle(hole.centre, hole.diameter / 2) for hole in through]
    section = profile.polygon.difference(shapely.union_all(bolts)) if bolts else profile.polygon
    solid = mount_features(extrude_xz(section, profile.width), profile, section_holes=True)
    # collapse sub-0.1 µm slivers the booleans leave (hole/extrusion intersections): an STL
    # stores float32, which would merge their vertices and break watertightness; surfaces move
    # by < SIMPLIFY_TOL, far below every check
    if simplify:
        solid = solid.simplify(SIMPLIFY_TOL)
    solid.num_tri()  # booleans are lazy: evaluate here so that errors and timings belong to this call
    return solid


def mount_features(solid, profile: JawProfile, *, section_holes: bool = False):
    """The solid (a manifold3d.Manifold, mm: the finger, extruded over profile.width along Y) with the
    mounting features of `jaw_solid`: the mount strip thickened to base_width, the through bolt holes along Y
    (only in the thickened strip when section_holes: the finger's section had them cut already), their
    counterbores on -Y and the blind interface holes (`cut_blind_holes`).  The one mount of the 2D
    (`_boolean_solid`) and the 3D (`sweep3d.swept3d_jaw`) jaws."""
    import manifold3d

    wb = profile.base_width
    through = [hole for hole in profile.holes if hole.depth is None]
    thickened = wb > profile.width
    if thickened:
        x0, z0, x1, z1 = profile.mount
        solid = solid + manifold3d.Manifold.cube([x1 - x0, wb, z1 - z0]).translate([x0, -wb / 2, z0])
    if thickened or not section_holes:
        for hole in through:
            solid = solid - y_cylinder(hole.centre, hole.diameter / 2, -wb / 2 - 1.0, wb / 2 + 1.0)
    for hole in profile.holes:
        if hole.cbore_diameter > 0:
            solid = solid - y_cylinder(hole.centre, hole.cbore_diameter / 2, -wb / 2 - 1.0,
                                       -wb / 2 + hole.cbore_depth)
    return cut_blind_holes(solid, profile)


def cut_blind_holes(solid, profile: JawProfile):
    """The solid minus each blind interface hole (a tapped hole's drill, a pin hole): a cylinder `depth` mm
    deep from the +Y mounting face (y = base_width / 2), along Y."""
    top = profile.base_width / 2
    for hole in profile.holes:
        if hole.depth is not None:
            depth = min(hole.depth, profile.base_width)
            solid = solid - y_cylinder(hole.centre, hole.diameter / 2, top - depth, top + 1.0)
    return solid


def jaw_solid(profile: JawProfile, inputs: JawInputs):
    """The jaw as a manifold3d.Manifold (mm): profile extruded over thickness + 2 finger_margin centred on
    y = 0, the mount strip thickened to base_width, minus two bolt holes along Y with counterbores on -Y.

    Without a thickened strip (base_width <= width) the mesh is built directly (`_stepped_mesh`:
    no boolean; the vertices are the profile's, near-duplicates within MERGE_TOL dropped, and
    those of `_circle`); otherwise, or when that mesh cannot be built, with booleans
    (`_boolean_solid`, simplified by SIMPLIFY_TOL)."""
    if not isinstance(profile, JawProfile):
        raise ValueError(f"profile must be a JawProfile, got {type(profile).__name__}")
    solid = _stepped_mesh(profile) if profile.base_width <= profile.width else None
    if solid is None:
        solid = _boolean_solid(profile, simplify=not profile.carried)
    if profile.carried:
        solid = with_web(solid, profile)
    return cut_key_groove(solid, profile, inputs.spec.interface)


#: mm, how far the web reaches into the finger slab so that their union is one body
WEB_OVERLAP = 1e-2


def web_y_range(profile: JawProfile) -> tuple:
    """(y0, y1), mm: where the web of a profile with carried teeth lies along Y: on the right
    jaw's -Y face, the left jaw's +Y face (so the two jaws' webs never meet), from the
    finger's face outwards by web_thickness."""
    face, p = profile.width / 2, profile.web_thickness
    return (-face - p, -face) if profile.side == "right" else (face, face + p)


#: mm, the web's outline is inset by this (mitred corners) in the solid and the STEP: its corners lie on the
#: body's boundary, and where the body is a 3D-cut band (a polygon ~1e-9 mm off the profile) the union left
#: two vertices 1e-8 mm apart that float32 merges (bench part rand-015, --sweep 3d: the STL did not read back
#: watertight); inset, the web's edges cross the body cleanly. Far below machining tolerance.
WEB_INSET = tol.web_inset


def web_pieces(profile: JawProfile) -> list:
    """The XZ polygons (mm) of the web of a profile with carried teeth, as the solid and the STEP extrude
    them: `JawProfile.web` inset by WEB_INSET."""
    web = profile.web.buffer(-WEB_INSET, join_style="mitre")
    return [p for p in getattr(web, "geoms", [web]) if p.geom_type == "Polygon" and not p.is_empty]


def with_web(solid, profile: JawProfile):
    """The jaw solid plus its carried teeth's islands (extruded over the finger width) and the
    web beside the slab that joins them to the body (issue 15, item 1), by manifold3d
    booleans, simplified by SIMPLIFY_TOL."""
    for island in profile.carried:
        solid = solid + extrude_xz(island, profile.width)
    y0, y1 = web_y_range(profile)
    y0, y1 = (y0, y1 + WEB_OVERLAP) if profile.side == "right" else (y0 - WEB_OVERLAP, y1)
    for piece in web_pieces(profile):
        solid = solid + extrude_xz(piece, y1 - y0).translate([0.0, (y0 + y1) / 2, 0.0])
    solid = solid.simplify(SIMPLIFY_TOL)
    solid.num_tri()
    return solid


def key_groove_box(profile: JawProfile, interface) -> tuple | None:
    """(x0, z0, x1, z1) of an interface's key groove in the jaw's XZ frame, mm (across the mounting face
    along u, centred key_v below its top edge), or None without one."""
    if interface is None or interface.key_width <= 0:
        return None
    x0, _, x1, z1 = profile.mount
    zc = z1 - interface.key_v
    return (x0, zc - interface.key_width / 2, x1, zc + interface.key_width / 2)


def cut_key_groove(solid, profile: JawProfile, interface):
    """The solid minus the interface's key groove: key_depth deep into the +Y mounting face (y = base_width /
    2), along the face's whole length, open at the jaw's back edge (cut 1 mm past it, so no skin is left)."""
    import manifold3d

    box_xz = key_groove_box(profile, interface)
    if box_xz is None:
        return solid
    x0, z0, x1, z1 = box_xz
    top = profile.base_width / 2
    if interface.key_depth >= profile.base_width - profile.wall_min:
        raise InfeasibleGeometry(
            f"the key groove ({interface.key_depth:.4g} mm deep) leaves less than wall_min "
            f"of the {profile.base_width:.4g} mm thick mount; make it shallower"
        )
    # the back edge (away from the part) is at +x on a right jaw, at -x on a left one
    if profile.side == "right":
        x1 += 1.0
    else:
        x0 -= 1.0
    cut = manifold3d.Manifold.cube([x1 - x0, interface.key_depth + 1.0, z1 - z0]).translate(
        [x0, top - interface.key_depth, z0])
    return solid - cut


def mirror_x(solid):
    """A Manifold mirrored in x (x -> -x): still a valid solid with positive volume
    (a left jaw from a right)."""
    return solid.mirror([1.0, 0.0, 0.0])


def part_solid(polygon, thickness: float):
    """A part pose (XZ polygon, mm) extruded over [-thickness/2, thickness/2] along Y, as a Manifold."""
    return extrude_xz(polygon, thickness)


def to_trimesh(solid):
    """manifold3d.Manifold -> trimesh.Trimesh with float64 vertices (mm), faces as manifold3d orders them."""
    import trimesh

    mesh = solid.to_mesh64()
    vertices = np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3]
    faces = np.asarray(mesh.tri_verts, dtype=np.int64)
    return trimesh.Trimesh(vertices=vertices, faces=faces, process=False)
