"""Two-dimensional jaw profiles in a jaw's XZ frame (jawgen issue 4, item 1).

Each jaw is a plate extruded along Y, so its shape is a planar profile. Two styles:

* ``tips``  -- a finger (a rectangular block) carrying the jaw's two tips as rounded teeth: a disc of the tip
  radius at the tip centre with a neck back to the block. Everything that is not a tooth keeps the clearance
  from the part's sweep.
* ``swept`` -- the paper's Figure 11: a block reaching over the part minus the sweep dilated by the
  clearance, with the two teeth left standing so that they reach through the clearance band and touch. The
  cut follows the part along its whole path, so the jaw guides it.

Jaw frame (a contract): millimetres, z = 0 the table, y = 0 the part's mid-plane, x = 0 where the jaw's first
tip (A on the right jaw, A' on the left) touches the part at theta = 0. The right jaw's body lies to +x of
its tips and closes towards -x; the left jaw is its mirror image. A left jaw is built by mirroring its inputs
in x, building a right jaw and mirroring the result back, so both sides share one code path.

Machinability: the removed air is made a union of tool-radius discs (``machinable_air``; every concave corner
of the material is filleted with at least the tool radius), the block starts at ``table_gap`` above the
table, and material thinner than ``wall_min`` is opened away before the teeth are added.

Polygons approximate circles with ``QUAD_SEGS`` segments per quarter turn; dilations use the circumscribed
radius so that a buffered polygon contains the exact dilation (the clearance is never undercut by chords).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field, fields
from functools import cached_property

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Point, Polygon, box
from shapely.geometry.polygon import orient
from shapely.ops import nearest_points

from .. import constants
from ..constants import tol
from ..errors import InfeasibleGeometry
from ..grasp.motion import JAW_GAP
from ..grasp.search import DEFLECTION_FRACTION, nose_radius
from ..part import Gripper

#: Segments per quarter circle for every buffer: chord sagitta r (1 - cos(pi/64)) = 1.2e-3 r (1.2 µm on
#: the default 1 mm tool radius), always on the side of more air (dilations use the circumscribed
#: radius).  32 halved no check's margin that matters and cost 1.5x the jaw build time (2026-12-14: 0.87
#: → 0.56 s CPU for the lever's four jaws).
QUAD_SEGS = 16
#: Half the angle subtended by one chord of a buffered circle (rad).
_HALF_STEP = math.pi / (4 * QUAD_SEGS)
#: A vertex this close (relative to max(1, r)) to a tooth circle lies on it (buffers
#: keep disc vertices exact).
ON_CIRCLE_TOL = tol.on_circle_rel
#: mm, the conservative simplification of the input sweep: dilate by 2 SWEEP_SIMPLIFY, simplify by
#: SWEEP_SIMPLIFY (solids.SIMPLIFY_TOL simplifies solids)
SWEEP_SIMPLIFY = tol.profile_sweep_simplify
STYLES = ("tips", "swept")
SIDES = ("right", "left")


# ----------------------------------------------------------------------------------------------- inputs
def _as_point(value, name: str) -> np.ndarray:
    arr = np.array(value, dtype=np.float64).reshape(-1)
    if arr.shape != (2,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be two finite numbers (x, z) in mm, got {value!r}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class Tip:
    """One gripper tip in its jaw's frame.

    name: "A", "B" (right jaw) or "A_prime", "B_prime" (left jaw).
    centre: (2,) disc centre (x, z), mm.  radius: mm; 0 is the paper's point tip (the profile then uses a
    machinable nose, see ``effective_teeth``).  contact: (2,) contact point on the part at the
    final angle, mm.  touches_from: angle (rad) from which the tip may touch (0 for A/A', theta_d for B/B').
    """

    name: str
    centre: np.ndarray
    radius: float
    contact: np.ndarray
    touches_from: float = 0.0

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"Tip.name must be a non-empty string, got {self.name!r}")
        object.__setattr__(self, "centre", _as_point(self.centre, f"Tip {self.name}: centre"))
        object.__setattr__(self, "contact", _as_point(self.contact, f"Tip {self.name}: contact"))
        radius = float(self.radius)
        if not math.isfinite(radius) or radius < 0:
            raise ValueError(f"Tip {self.name}: radius must be a finite number >= 0 mm, got {self.radius!r}")
        object.__setattr__(self, "radius", radius)
        touches_from = float(self.touches_from)
        if not math.isfinite(touches_from):
            raise ValueError(f"Tip {self.name}: touches_from must be a finite angle in rad")
        object.__setattr__(self, "touches_from", touches_from)


#: the gripper and machining parameters are the part model's (one definition, validated there)
GripperSpec = Gripper


def gripper_spec(gripper) -> GripperSpec:
    """Read the gripper attributes from any object (None: all defaults), falling back
    to GripperSpec defaults."""
    if isinstance(gripper, GripperSpec):
        return gripper
    if gripper is None:
        return GripperSpec()
    values = {}
    for f in fields(GripperSpec):
        value = gripper.get(f.name) if isinstance(gripper, dict) else getattr(gripper, f.name, None)
        if value is not None:
            values[f.name] = value
    return GripperSpec(**values)


@dataclass(frozen=True, eq=False)
class JawInputs:
    """Everything one jaw's profile is built from, in that jaw's frame (mm, rad).

    side: "right" (body to +x of its tips, closes towards -x) or "left" (mirror).  tips: the jaw's tips,
    the first one (A or A') defining x = 0.  sweep: a conservative region containing every point the
    part occupies relative to this jaw over approach, motion and release.  poses: ((theta, Polygon),
    ...) dense sampled part poses in the jaw frame.  final_theta: theta_d.  thickness: part thickness
    along Y.  travel: jaw travel open -> closed.
    gripper: any object with GripperSpec's attributes (missing ones take the defaults).  certified_error: mm,
    how far the sweep may exceed the part's true swept region (`grasp.sweep.SweptRegion.certified_error`; the
    STEP export fits its splines to it), None when unknown.
    """

    side: str
    tips: tuple
    sweep: Polygon
    poses: tuple
    final_theta: float
    thickness: float
    travel: float
    gripper: object = None
    certified_error: float | None = None

    def __post_init__(self):
        if self.side not in SIDES:
            raise ValueError(f"JawInputs.side must be 'right' or 'left', got {self.side!r}")
        tips = tuple(self.tips)
        if not tips or not all(isinstance(t, Tip) for t in tips):
            raise ValueError("JawInputs.tips must be a non-empty sequence of Tip")
        if len({t.name for t in tips}) != len(tips):
            raise ValueError("JawInputs.tips must have distinct names")
        object.__setattr__(self, "tips", tips)
        if (
            not isinstance(self.sweep, (Polygon, MultiPolygon))
            or self.sweep.is_empty
            or not self.sweep.is_valid
        ):
            raise ValueError(
                "JawInputs.sweep must be a valid, non-empty shapely Polygon (fix it with make_valid)"
            )
        poses = tuple((float(theta), poly) for theta, poly in self.poses)
        if not poses or not all(isinstance(p, Polygon) and not p.is_empty for _, p in poses):
            raise ValueError("JawInputs.poses must be a non-empty sequence of (theta, shapely Polygon)")
        object.__setattr__(self, "poses", poses)
        for name in ("final_theta", "thickness", "travel"):
            value = float(getattr(self, name))
            if not math.isfinite(value):
                raise ValueError(f"JawInputs.{name} must be finite")
            object.__setattr__(self, name, value)
        if self.thickness <= 0:
            raise ValueError(f"JawInputs.thickness must be > 0 mm, got {self.thickness}")
        if self.travel < 0:
            raise ValueError(f"JawInputs.travel must be >= 0 mm, got {self.travel}")

    @property
    def spec(self) -> GripperSpec:
        """The gripper parameters with defaults filled in."""
        return gripper_spec(self.gripper)

    @cached_property
    def mirrored(self) -> "JawInputs":
        """`mirror_inputs(self)`, made once (both jaw styles of a left jaw are built from it)."""
        return mirror_inputs(self)

    @cached_property
    def air(self):
        """The machinable air about the sweep (`machinable_air` of the conservatively simplified sweep, with
        the spec's clearance and tool radius), made once for both jaw styles."""
        spec = self.spec
        # Conservative simplification: the dilated sweep contains the sweep even after Douglas-Peucker.
        sweep = shapely.simplify(self.sweep.buffer(2 * SWEEP_SIMPLIFY, quad_segs=4), SWEEP_SIMPLIFY)
        return machinable_air(sweep, spec.clearance, spec.tool_radius)


# ---------------------------------------------------------------------------------------------- outputs
@dataclass(frozen=True, eq=False)
class TipArc:
    """A run of the profile's exterior that follows a tooth circle exactly (for DXF bulges).

    centre (2,), radius (mm); start, end (rad, from +x): the arc runs counter-clockwise from start to end, the
    same direction as the profile's counter-clockwise exterior.
    """

    tip: str
    centre: np.ndarray
    radius: float
    start: float
    end: float


@dataclass(frozen=True, eq=False)
class MountHole:
    """A hole through the jaw along Y; centre (2,) (x, z) mm; a counterbore (cbore_diameter > 0) is on the -Y
    face. An interface hole (`jawgen.part.InterfaceHole`, named in `name`) may be blind: `depth` mm from the
    +Y mounting face (None: through); `interface` is that InterfaceHole (thread, fit, its callout)."""

    centre: np.ndarray
    diameter: float
    cbore_diameter: float
    cbore_depth: float
    name: str = ""
    kind: str = "counterbored"
    depth: float | None = None
    interface: object = None


@dataclass(frozen=True, eq=False)
class JawProfile:
    """A jaw's material in its XZ frame, ready to extrude, export and check.

    polygon: material, counter-clockwise exterior, no mount holes (they are
    ``holes``).  style: "tips"/"swept".
    side: "right"/"left".  arcs: tooth-circle runs of the exterior.  holes: mount holes.  bbox: (xmin, zmin,
    xmax, zmax) of polygon.  teeth: the tips as machined (a point tip becomes a machinable nose).
    block: (x0, z0, x1, z1) stock block the profile was cut from.  mount: (x0, z0, x1, z1) strip holding the
    bolt holes (above the sweep).  width: finger width along Y; base_width: width of the mount strip along Y.
    clearance, tool_radius, table_gap, wall_min: the values the profile was built for (mm).
    """

    polygon: Polygon
    style: str
    side: str
    arcs: tuple
    holes: tuple
    bbox: tuple
    teeth: tuple
    block: tuple
    mount: tuple
    width: float
    base_width: float
    clearance: float
    tool_radius: float
    table_gap: float
    wall_min: float
    dimensions: dict = field(default_factory=dict)
    #: teeth the part's sweep cuts off the body in the XZ plane (issue 15, item 1): each an island of material
    #: (a Polygon) in the finger slab, carried by the web, a plate beside the slab (y beyond the finger width
    #: on the right jaw's -Y face, the left jaw's +Y face) whose XZ outline is ``web`` and whose thickness is
    #: ``web_thickness`` (mm); the part stays in |y| <= thickness / 2 in every pose, so it never meets the web
    carried: tuple = ()
    web: object = None
    web_thickness: float = 0.0

    @property
    def material(self):
        """Everything of the jaw in the finger slab (XZ, mm): the profile and the carried teeth's islands."""
        return shapely.union_all([self.polygon, *self.carried]) if self.carried else self.polygon


# --------------------------------------------------------------------------------------------- geometry

#: mm, the margin (beyond the buffer chords) by which `machinable_air` may exceed the clearance along the
#: sweep's flat and gently curved stretches, so that their vertices get no tool-radius bumps
AIR_EPS = tol.air_excess


def circumscribed(radius: float) -> float:
    """Buffer distance whose QUAD_SEGS polygon contains the exact disc of ``radius``
    (chords touch the circle)."""
    return radius / math.cos(_HALF_STEP)


def disc(centre, radius: float) -> Polygon:
    """Polygon inscribed in the circle (centre (2,), radius mm), 4 QUAD_SEGS segments."""
    return Point(float(centre[0]), float(centre[1])).buffer(radius, quad_segs=QUAD_SEGS)


def tooth_disc(tooth) -> Polygon:
    """The polygon of a tooth (a Tip: centre (2,), radius, contact (2,); mm) as the profile carries it: the
    circle's inscribed 4 QUAD_SEGS-gon turned so that one vertex lies exactly on the circle in the direction
    of the designed contact.  A tooth then reaches its contact whatever its radius (an unturned polygon falls
    short by up to the chord sagitta r (1 - cos(pi/64)), 1.2 µm per mm of radius, where the contact falls
    between two vertices); the other vertices stay on the circle, so the arcs are still exact for the DXF."""
    centre = np.asarray(tooth.centre, dtype=np.float64)
    d = np.asarray(tooth.contact, dtype=np.float64) - centre
    start = math.atan2(d[1], d[0]) if np.hypot(*d) > 0 else 0.0
    angles = start + np.arange(4 * QUAD_SEGS) * (2 * math.pi / (4 * QUAD_SEGS))
    return Polygon(centre + tooth.radius * np.column_stack([np.cos(angles), np.sin(angles)]))


def mirror_x(geom):
    """Geometry mirrored in x (x -> -x); orientation flips, validity is kept."""
    return shapely.transform(geom, lambda xy: xy * np.array([-1.0, 1.0]))


def signed_distance(points, polygon: Polygon) -> np.ndarray:
    """Signed distance (mm) from points (N, 2) to polygon: positive outside, negative inside. Shape (N,)."""
    pts = np.atleast_2d(np.asarray(points, dtype=np.float64))
    geoms = shapely.points(pts)
    dist = shapely.distance(geoms, polygon)
    inside = shapely.contains_xy(polygon, pts[:, 0], pts[:, 1])
    if np.any(inside):
        dist[inside] = -shapely.distance(geoms[inside], polygon.exterior)
    return dist


def tip_distances(tip_centre, tip_radius: float, polygons) -> np.ndarray:
    """Signed distance (mm) from a disc tip to each polygon (M,), negative = penetration depth. Shape (M,)."""
    polys = np.asarray(polygons, dtype=object)
    centre = shapely.points(np.asarray(tip_centre, dtype=np.float64))
    dist = shapely.distance(centre, polys)
    inside = shapely.contains_xy(polys, float(tip_centre[0]), float(tip_centre[1]))
    if np.any(inside):
        dist[inside] = -shapely.distance(centre, shapely.get_exterior_ring(polys[inside]))
    return dist - tip_radius


def opening(geom, radius: float):
    """Morphological opening (erode then dilate by radius, mm): the union of radius-discs inside geom."""
    return geom.buffer(-radius, quad_segs=QUAD_SEGS).buffer(radius, quad_segs=QUAD_SEGS)


def closing(geom, radius: float):
    """Morphological closing (dilate then erode by radius, mm): fills concave corners with radius fillets."""
    return geom.buffer(radius, quad_segs=QUAD_SEGS).buffer(-radius, quad_segs=QUAD_SEGS)


def machinable_air(sweep, clearance: float, tool_radius: float):
    """Smallest convenient union of tool discs containing sweep dilated by clearance (mm).

    With tool_radius <= clearance, sweep + clearance already is a union of tool discs.  Otherwise, with d =
    tool_radius − clearance, core = sweep eroded by d and G = the buffer polygon of the core by a reach ρ =
    d + e slightly above d, the discs' centres are S = (core + e) ∪ (sweep − G): a sweep point inside G lies
    within ρ of the core, so its clearance disc is inside core + e + tool_radius, and every other sweep
    point is a centre itself.  So the air S + tool_radius covers sweep + clearance and is a union of tool
    discs.  e (twice the buffer chords' error at d plus AIR_EPS, with the circumscribed factor: 1.9 µm at d
    = 0.5 mm, ~3.8e-3·d) lets the vertices of a finely sampled curve fall inside G, so flat and gently
    curved stretches keep the clearance + e, and only corners sharper than about 2·acos(d / ρ) (10°) keep a
    sliver of centres and stand up to tool_radius off the sweep.  (With e = 0 every vertex of a curved sweep
    kept a sliver and a tool-radius bump: a quarter of the lever's air boundary stood up to tool_radius off
    the part, and the buffer of ~180 pieces took 30 ms.)
    """
    if tool_radius <= clearance:
        return sweep.buffer(circumscribed(clearance), quad_segs=QUAD_SEGS)
    d = tool_radius - clearance
    core = sweep.buffer(-d, quad_segs=QUAD_SEGS)
    if core.is_empty:
        return sweep.buffer(circumscribed(tool_radius), quad_segs=QUAD_SEGS)
    reach = circumscribed(d + 2.0 * (circumscribed(d) - d) + AIR_EPS)
    # buffer polygons lie inside the exact offset of their distance: G ⊂ core ⊕ reach, and the circumscribed
    # (reach − d) polygon contains core ⊕ (reach − d)
    slivers = sweep.difference(core.buffer(reach, quad_segs=QUAD_SEGS))
    centres = shapely.union(core.buffer(circumscribed(reach - d), quad_segs=QUAD_SEGS), slivers)
    return centres.buffer(circumscribed(tool_radius), quad_segs=QUAD_SEGS)


def _polygons(geom) -> list:
    if geom.is_empty:
        return []
    if isinstance(geom, Polygon):
        return [geom]
    return [g for g in getattr(geom, "geoms", []) if isinstance(g, Polygon) and not g.is_empty]


def outward_normal(polygon: Polygon, point) -> np.ndarray:
    """Unit outward normal (2,) of polygon's exterior at its boundary point nearest
    to point (vertex: bisector)."""
    ring = np.asarray(orient(polygon, 1.0).exterior.coords)
    a, b = ring[:-1], ring[1:]
    edge = b - a
    length = np.hypot(edge[:, 0], edge[:, 1])
    keep = length > 0
    a, edge, length = a[keep], edge[keep], length[keep]
    p = np.asarray(point, dtype=np.float64)
    t = np.clip(np.einsum("ij,ij->i", p - a, edge) / length**2, 0.0, 1.0)
    dist = np.hypot(*(a + t[:, None] * edge - p).T)
    near = dist <= dist.min() + tol.tie_rel * max(1.0, float(length.max()))
    normals = np.column_stack([edge[:, 1], -edge[:, 0]]) / length[:, None]
    n = normals[near].sum(axis=0)
    return n / np.linalg.norm(n)


def grasp_pose(inputs: JawInputs) -> tuple:
    """(index, theta, polygon) of the pose at theta_d where the tips touch best
    (release poses share theta_d)."""
    thetas = np.array([theta for theta, _ in inputs.poses])
    same = tol.tie_rel * max(1.0, abs(inputs.final_theta))
    final = np.flatnonzero(np.abs(thetas - inputs.final_theta) <= same)
    if final.size == 0:
        final = np.array([int(np.argmin(np.abs(thetas - inputs.final_theta)))])
    polys = np.array([inputs.poses[i][1] for i in final], dtype=object)
    worst = np.zeros(final.size)
    for tip in inputs.tips:
        worst = np.maximum(worst, np.abs(tip_distances(tip.centre, tip.radius, polys)))
    best = int(final[int(np.argmin(worst))])
    return best, inputs.poses[best][0], inputs.poses[best][1]


def effective_teeth(inputs: JawInputs, spec: GripperSpec | None = None) -> tuple:
    """The tips as machined: a point tip (radius 0) becomes a nose (`grasp.search.nose_radius`: the tool
    radius, at least 0.75 wall_min) tangent to the part at theta_d, centred at contact + nose radius * n (n
    the part's outward normal at the contact). Others unchanged.
    """
    spec = spec or inputs.spec
    _, _, final = grasp_pose(inputs)
    teeth = []
    for tip in inputs.tips:
        if tip.radius > 0:
            teeth.append(tip)
            continue
        normal = outward_normal(final, tip.contact)
        nose = nose_radius(spec)
        teeth.append(Tip(tip.name, tip.contact + nose * normal, nose, tip.contact, tip.touches_from))
    return tuple(teeth)


def tooth_zone_radius(tooth: Tip, spec: GripperSpec) -> float:
    """Radius (mm) about a tooth centre inside which material belongs to the tooth (disc, neck root, fillets):
    tooth radius + clearance + 2 tool radii. Outside it every point of the jaw keeps the clearance."""
    return tooth.radius + spec.clearance + 2.0 * spec.tool_radius


# ---------------------------------------------------------------------------------------------- mirrors
def _mirror_tip(tip: Tip) -> Tip:
    flip = np.array([-1.0, 1.0])
    return Tip(tip.name, tip.centre * flip, tip.radius, tip.contact * flip, tip.touches_from)


def mirror_inputs(inputs: JawInputs) -> JawInputs:
    """The same jaw seen in a mirror x -> -x, with the side swapped (a left jaw becomes a right one)."""
    return JawInputs(
        side="right" if inputs.side == "left" else "left",
        tips=tuple(_mirror_tip(t) for t in inputs.tips),
        sweep=mirror_x(inputs.sweep),
        # every pose mirrored in one shapely call
        poses=tuple(zip((theta for theta, _ in inputs.poses),
                        mirror_x(np.array([p for _, p in inputs.poses], dtype=object)), strict=True)),
        final_theta=inputs.final_theta,
        thickness=inputs.thickness,
        travel=inputs.travel,
        gripper=inputs.gripper,
        certified_error=inputs.certified_error,
    )


def _mirror_box(b):
    x0, z0, x1, z1 = b
    return (-x1, z0, -x0, z1)


# ---------------------------------------------------------------------------------------------- profile
def tips_profile(inputs: JawInputs) -> JawProfile:
    """The "tips" jaw: a block behind the deepest tooth carrying both tips as rounded teeth (disc + neck).

    The block's front face passes through the deepest tooth centre; the block and the necks are cut by the
    machinable air around the sweep, so only the tooth discs come closer than the clearance.
    """
    return _profile(inputs, "tips")


def swept_profile(inputs: JawInputs) -> JawProfile:
    """The "swept" jaw (paper Figure 11): a block from the final pose's centroid outwards,
    minus the machinable air around the sweep (sweep + clearance, a union of tool discs),
    with the teeth left standing to touch."""
    return _profile(inputs, "swept")


def _profile(inputs: JawInputs, style: str) -> JawProfile:
    if not isinstance(inputs, JawInputs):
        raise ValueError(f"inputs must be a JawInputs, got {type(inputs).__name__}")
    spec = inputs.spec
    if inputs.side == "right":
        return _right_profile(inputs, style, spec, "right")
    return mirror_profile(_right_profile(inputs.mirrored, style, spec, "left"))


def mirror_profile(profile: JawProfile) -> JawProfile:
    """The profile mirrored in x (x -> -x) with its side swapped: a right jaw becomes a left one and back."""
    flip = np.array([-1.0, 1.0])
    polygon = orient(mirror_x(profile.polygon), 1.0)
    teeth = tuple(_mirror_tip(t) for t in profile.teeth)
    holes = tuple(dataclasses.replace(h, centre=h.centre * flip) for h in profile.holes)
    return JawProfile(
        polygon=polygon,
        style=profile.style,
        side="left" if profile.side == "right" else "right",
        arcs=tip_arcs(polygon, teeth),
        holes=holes,
        bbox=tuple(polygon.bounds),
        teeth=teeth,
        block=_mirror_box(profile.block),
        mount=_mirror_box(profile.mount),
        width=profile.width,
        base_width=profile.base_width,
        clearance=profile.clearance,
        tool_radius=profile.tool_radius,
        table_gap=profile.table_gap,
        wall_min=profile.wall_min,
        dimensions=_mirror_dimensions(profile.dimensions, teeth),
        carried=tuple(orient(mirror_x(p), 1.0) for p in profile.carried),
        web=None
        if profile.web is None
        else shapely.orient_polygons(mirror_x(profile.web), exterior_cw=False),
        web_thickness=profile.web_thickness,
    )


def _mirror_dimensions(dims: dict, teeth) -> dict:
    out = dict(dims)
    for key in ("x_front", "x_back", "x_split"):
        if out.get(key) is not None:
            out[key] = -out[key]
    out["tips"] = _tip_dimensions(teeth)
    return out


def _tip_dimensions(teeth) -> dict:
    return {t.name: {"centre": [float(v) for v in t.centre], "radius": t.radius,
                     "contact": [float(v) for v in t.contact]} for t in teeth}


def _right_profile(inputs: JawInputs, style: str, spec: GripperSpec, side: str) -> JawProfile:
    """Build a right-side profile (body to +x of the tips); side names the jaw in error
    messages (a left jaw is built mirrored)."""
    c, tool, wall = spec.clearance, spec.tool_radius, spec.wall_min
    teeth = effective_teeth(inputs, spec)
    _check_teeth_above_table(teeth, spec)
    air = inputs.air
    extent = _block_extent(inputs, style, spec, teeth)
    x0, z0, x1, z1 = extent.block
    mount = extent.mount
    holes = mount_holes(spec, mount)
    z_hole = float(np.mean([h.centre[1] for h in holes]))

    body = box(*extent.block).difference(air)
    body = opening(body, wall / 2)  # no material thinner than the minimum wall
    tab = box(*mount)
    pieces = [p for p in _polygons(body) if p.intersects(tab)]
    if not pieces:
        raise InfeasibleGeometry(f"{side} jaw ({style}): the sweep cuts through the whole block; widen the "
                                 "stroke or move the tips")
    body = max(pieces, key=lambda p: p.area)
    grown = [body] + [_tooth_with_neck(tooth, body, inputs, spec, extent.block) for tooth in teeth]
    material = shapely.union_all(grown)
    material = closing(material, tool)  # tool-radius fillets in every concave corner
    material = material.intersection(box(-1e9, z0, 1e9, 1e9))
    material = _drop_thin_lobes(material, teeth, wall, tool)
    parts = _polygons(material)
    main = max(parts, key=lambda p: p.area)
    islands = [p for p in parts if p is not main and any(p.contains(Point(*t.centre)) for t in teeth)]
    carried, web = (), None
    if islands:  # the sweep cuts these teeth off in XZ: a web beside the slab carries them (issue 15, item 1)
        web = carrying_web(main, islands, (z0, mount[1]), wall)
        carried = tuple(orient(_snap_to_circles(p, teeth, tool, z0), 1.0) for p in islands)
    polygon = orient(_snap_to_circles(main, teeth, tool, z0), 1.0)
    check_holes_in_material(holes, polygon, air, teeth, wall, f"{side} jaw ({style})")
    width = inputs.thickness + 2 * spec.finger_margin
    base_width = max(width, spec.mount_base_thickness, spec.mount_cbore_depth + wall)
    dims = {
        "x_front": x0, "x_back": x1, "x_split": extent.x_split if style == "swept" else None,
        "z_bottom": z0, "z_top": z1, "mount_z": z_hole, "mount_spacing": spec.mount_spacing,
        "part_top": extent.part_top, "tips": _tip_dimensions(teeth),
    }
    return JawProfile(
        polygon=polygon,
        style=style,
        side="right",
        arcs=tip_arcs(polygon, teeth),
        holes=holes,
        bbox=tuple(polygon.bounds),
        teeth=teeth,
        block=extent.block,
        mount=mount,
        width=width,
        base_width=base_width,
        clearance=c,
        tool_radius=tool,
        table_gap=spec.table_gap,
        wall_min=wall,
        dimensions=dims,
        carried=carried,
        web=web,
        web_thickness=web_thickness(inputs.thickness, spec) if web is not None else 0.0,
    )


def _check_teeth_above_table(teeth, spec: GripperSpec) -> None:
    """Raise InfeasibleGeometry when a tooth's contact, or its disc (a point tip's nose), reaches below the
    gripper's table gap (mm; equal within `tol.limit_rel` passes)."""
    for tooth in teeth:
        if tooth.contact[1] < spec.table_gap:
            raise InfeasibleGeometry(
                f"tip {tooth.name}: contact at z = {tooth.contact[1]:.3f} mm is below gripper.table_gap = "
                f"{spec.table_gap} mm; raise the tip or lower table_gap")
        if tooth.centre[1] - tooth.radius < spec.table_gap * (1 - tol.limit_rel) - tol.limit_rel:
            raise InfeasibleGeometry(
                f"tip {tooth.name}: its tooth (radius {tooth.radius:.3g} mm, the nose of a point tip) "
                f"reaches down to z = {tooth.centre[1] - tooth.radius:.3f} mm, below gripper.table_gap = "
                f"{spec.table_gap} mm; "
                "raise the tip, lower table_gap or use disc tips (tip_radius > 0)"
            )


@dataclass(frozen=True)
class _BlockExtent:
    """Where a right jaw's block and mount lie (jaw frame, mm): block (x0, z0, x1, z1) the rectangle the
    body is cut from, mount (x0, z0, x1, z1) the mounting tab at its back top, x_split the x past which the
    other jaw's block lies, part_top the top of the air the part sweeps over the block (−inf if none)."""
    block: tuple
    mount: tuple
    x_split: float
    part_top: float


def _block_extent(inputs: JawInputs, style: str, spec: GripperSpec, teeth) -> _BlockExtent:
    """The block and mount of a right jaw of `style` ("tips": the block starts behind the teeth; "swept": at
    the split between the jaws) for its effective `teeth`: the block reaches past everything the part sweeps
    and past the teeth by a wall, and up to the mount's heights (`mount_heights`)."""
    wall = spec.wall_min
    _, _, final = grasp_pose(inputs)
    centres = np.array([t.centre for t in teeth])
    radii = np.array([t.radius for t in teeth])
    # a swept block starts half a jaw gap past the final pose's centroid, so the two jaws' blocks, which
    # start from the same point, keep JAW_GAP between them at θd (the teeth may still reach across)
    x_split = float(final.centroid.x) + JAW_GAP / 2
    # the swept block never crosses the split (it would meet the other jaw's block);
    # teeth beyond it reach back
    x0 = float(centres[:, 0].max()) if style == "tips" else x_split
    tab_len, tab_h = mount_size(spec)
    # the block reaches past everything the part sweeps (and past the teeth) by a wall, so the body behind
    # every tooth is whole material and the necks have something to join
    air = inputs.air
    x1 = max(x0 + tab_len, float((centres[:, 0] + radii).max()) + 2 * wall, float(air.bounds[2]) + 2 * wall)
    z0 = spec.table_gap
    over = shapely.intersection(air, box(x0, -1e9, x1, 1e9))  # the air over the block
    part_top = over.bounds[3] if not over.is_empty else -math.inf
    z_tab = max(part_top, float((centres[:, 1] + radii).max()), z0) + wall
    z_tab, z1 = mount_heights(spec, z_tab)
    return _BlockExtent(block=(x0, z0, x1, z1), mount=(x1 - tab_len, z_tab, x1, z1), x_split=x_split,
                        part_top=part_top)


#: degrees, the neck directions tried from a tooth back to the body, in order: straight back first; where the
#: sweep wraps round the tip (a corner of the part passes just above or below it), slanted necks and one
#: straight up to the mount reach the body through the free air instead
_NECK_ANGLES_DEG = (0.0, 20.0, -20.0, 40.0, -40.0, 60.0, -60.0, 90.0)


def _tooth_with_neck(tooth, body: Polygon, inputs: JawInputs, spec: GripperSpec, block: tuple):
    """A tooth's disc and the neck that joins it to the jaw's `body` (mm): the first of `_NECK_ANGLES_DEG`
    whose neck (a hull of the disc and a disc `reach` back, clear of the air, inside the block (x0, z0, x1,
    z1)) joins the body, else the straight one.  The neck's half-width is at least 0.55 wall_min and the
    tooth radius, and stiff enough (`neck_half_width`)."""
    x0, z0, x1, z1 = block
    r, c, wall, air = tooth.radius, spec.clearance, spec.wall_min, inputs.air
    tip_disc = tooth_disc(tooth)
    best = None
    for angle in _NECK_ANGLES_DEG:
        a = math.radians(angle)
        half_width = max(r, 0.55 * wall)  # neck half-width: at least the minimum wall ...
        reach = max(x0 - tooth.centre[0], 0.0) / max(math.cos(a), 0.3) + r + c + 2 * half_width
        if angle == 90.0:
            reach = max(z1 - tooth.centre[1], 0.0) + half_width
        # ... and stiff
        half_width = max(half_width, neck_half_width(reach, inputs.thickness + 2 * spec.finger_margin, spec))
        back = disc(tooth.centre + reach * np.array([math.cos(a), math.sin(a)]), half_width)
        neck = shapely.convex_hull(shapely.union(tip_disc, back)).difference(air)
        neck = neck.intersection(box(-1e9, z0, x1, z1))  # the neck ends inside the block, never behind it
        piece = shapely.union(tip_disc, neck)
        if len(_polygons(shapely.union(piece, body))) == 1:
            return piece
        if best is None:
            best = piece
    return best


# ---- the mount: the shorthand `mount_*` keys or the gripper's `[gripper.interface]` (jawgen.part.Interface)

def mount_size(spec: GripperSpec) -> tuple:
    """(length along x, height along z) of the mount strip, mm: the interface's mounting face, or the
    shorthand's two counterbored bolts `mount_spacing` apart with `wall_min` round their counterbores."""
    if spec.interface is not None:
        return spec.interface.length, spec.interface.height
    return (
        spec.mount_spacing + spec.mount_cbore_dia + 2 * spec.wall_min,
        spec.mount_cbore_dia + 2 * spec.wall_min,
    )


def mount_heights(spec: GripperSpec, z_free: float) -> tuple:
    """(bottom, top) of the mount strip, mm above the table: the interface's fixed `top` when it gives one,
    otherwise the strip stands on `z_free` (a wall above everything the part sweeps and every tooth)."""
    _, height = mount_size(spec)
    top = spec.interface.top if spec.interface is not None else None
    return (top - height, top) if top is not None else (z_free, z_free + height)


def mount_holes(spec: GripperSpec, mount) -> tuple:
    """The MountHoles of a right jaw's mount strip (x0, z0, x1, z1), mm.  An interface hole
    at (u, v) on the mounting face (origin at its top back corner, u towards the part, v
    down) sits at x = x1 - u, z = z1 - v."""
    x0, z0, x1, z1 = mount
    if spec.interface is None:
        z_hole = (z0 + z1) / 2
        x_hole = x1 - spec.wall_min - spec.mount_cbore_dia / 2
        return tuple(
            MountHole(np.array([x, z_hole]), spec.mount_bolt, spec.mount_cbore_dia, spec.mount_cbore_depth)
            for x in (x_hole - spec.mount_spacing, x_hole)
        )
    return tuple(
        MountHole(
            np.array([x1 - h.u, z1 - h.v]),
            h.diameter,
            h.cbore_diameter,
            h.cbore_depth,
            name=h.name,
            kind=h.kind,
            depth=h.depth,
            interface=h,
        )
        for h in spec.interface.holes
    )


def check_holes_in_material(holes, polygon: Polygon, air, teeth, wall: float, label: str) -> None:
    """Raise InfeasibleGeometry naming the first interface hole that has less than `wall` (mm) of jaw
    material round it: one the part's sweep (`air`) or a tooth (its disc) comes within the wall of, or one
    off the jaw.  The interface is the gripper's and does not move, so such a design cannot be mounted."""
    for h in holes:
        if not h.name:
            continue
        radius = max(h.diameter, h.cbore_diameter) / 2
        ring = disc(h.centre, radius + wall)
        where = f"{label}: interface {h.name} at x = {h.centre[0]:.4g}, z = {h.centre[1]:.4g} mm"
        if ring.intersects(air):
            raise InfeasibleGeometry(
                f"{where} cuts the part's sweep (the part passes within {wall:.4g} mm wall "
                f"of it); the interface is the gripper's: raise its `top` or choose other tips"
            )
        for t in teeth:
            if ring.intersects(disc(t.centre, t.radius + wall)):
                raise InfeasibleGeometry(
                    f"{where} cuts the support of tooth {t.name}; raise the interface's `top`"
                )
        if not polygon.buffer(tol.coincident).contains(ring):
            raise InfeasibleGeometry(f"{where} has less than the {wall:.4g} mm wall of jaw material round it")


def neck_half_width(length: float, width: float, spec: GripperSpec) -> float:
    """Half-width (mm) at the root of a tooth's neck of this length (mm) and finger width (mm, along Y) for
    which a uniform cantilever of twice it deflects by DEFLECTION_FRACTION x clearance under the grip force
    (the tooth_deflection check's limit): h³ = 4 F L³ / (E W δ), halved, with 25 % more for the neck's taper
    (it narrows to the tooth's diameter)."""
    if length <= 0:
        return 0.0
    modulus, _ = spec.elastic
    allowed = DEFLECTION_FRACTION * spec.clearance
    if allowed <= 0:
        return 0.0
    full = (4.0 * float(spec.grip_force) * length ** 3 / (modulus * width * allowed)) ** (1.0 / 3.0)
    return 1.25 * full / 2


def _drop_thin_lobes(material, teeth, wall: float, tool: float):
    """material without the lobes joined to it by a neck thinner than wall (mm): the closing by the tool
    radius (and the table-gap cut after it) can bridge two parts of the body by such a neck.  A lobe is a
    piece of the material eroded by wall / 2 that holds no tooth (no tooth centre within its radius + wall /
    2) and is not the largest; the material within wall / 2 (+ 1 µm) of it goes, a union of discs of at least
    the tool radius when wall / 2 >= tool radius, so the corners left keep it."""
    core = material.buffer(-wall / 2, quad_segs=QUAD_SEGS)
    pieces = _polygons(core)
    if len(pieces) <= 1:
        return material
    main = max(pieces, key=lambda p: p.area)
    lobes = [p for p in pieces if p is not main
             and all(p.distance(Point(*t.centre)) > t.radius + wall / 2 for t in teeth)]
    if not lobes:
        return material
    reach = circumscribed(max(wall / 2, tool)) + tol.lobe_cut_margin
    cut = shapely.union_all(lobes).buffer(reach, quad_segs=QUAD_SEGS)
    return material.difference(cut)


def web_thickness(thickness: float, spec: GripperSpec) -> float:
    """Thickness (mm) along Y of the web that carries teeth cut off in XZ: two minimum walls,
    at least 2 mm and half the part's thickness (the tooth's cantilever over the finger width
    then stays short against its support)."""
    return max(2.0 * spec.wall_min, 2.0, thickness / 2)


def carrying_web(body: Polygon, islands, z_range, wall_min: float):
    """XZ outline (mm) of the web that joins teeth islands to the body beside the slab: for each
    island the convex hull of it and of the body within 2 wall_min + the island's size of the
    nearest body point, all unioned and kept between the table gap and the mount strip (z_range =
    (z0, z1)); convex pieces, so every corner of the web is convex and any end mill cuts its
    outline.  A Polygon or MultiPolygon, counter-clockwise."""
    pieces = []
    for island in islands:
        near_body, _ = nearest_points(body, island)
        span = 2 * wall_min + math.sqrt(island.area)
        anchor = body.intersection(near_body.buffer(span, quad_segs=QUAD_SEGS))
        pieces.append(shapely.convex_hull(shapely.union(island, anchor)))
    web = shapely.union_all(pieces).intersection(box(-1e9, z_range[0], 1e9, z_range[1]))
    return shapely.orient_polygons(web, exterior_cw=False)


def trim_clear_of(profile: JawProfile, other, gap: float) -> JawProfile:
    """``profile`` with its material within ``gap`` (mm) of ``other`` (the other jaw's material at θd, shapely
    geometry in this jaw's frame) cut away, its teeth kept: the jaws that would meet at θd are trimmed by
    construction (issue 15, item 2).

    The cut is other dilated by max(gap, tool radius) (a union of tool discs, so every concave corner it
    makes keeps the tool radius); the rest is opened by wall_min / 2 (no wall thinner than the minimum), the
    tooth discs are put back, concave corners closed by the tool radius, and the piece carrying the mount is
    kept.  Only material facing the other jaw is removed: the part never comes there at θd (the other jaw
    holds that space), so the guiding surfaces the part touches elsewhere stay; a tooth the cut detaches from
    the body is carried by a web beside the slab (`carrying_web`), as a tooth the sweep cuts off."""
    reach = circumscribed(max(gap, profile.tool_radius)) + tol.slab_cut_margin
    cut = other.buffer(reach, quad_segs=QUAD_SEGS)
    material = opening(profile.material.difference(cut), profile.wall_min / 2)
    material = shapely.union_all([material] + [tooth_disc(t) for t in profile.teeth])
    material = closing(material, profile.tool_radius)
    material = material.intersection(box(-1e9, profile.table_gap, 1e9, 1e9))
    tab = box(*profile.mount)
    pieces = [p for p in _polygons(material) if p.intersects(tab)]
    if not pieces:
        raise InfeasibleGeometry(
            f"{profile.side} jaw ({profile.style}): trimming it clear of the other jaw cuts its mount"
        )
    main = max(pieces, key=lambda p: p.area)
    islands = [p for p in _polygons(material)
               if p is not main and any(p.contains(Point(*t.centre)) for t in profile.teeth)]
    web = (
        carrying_web(main, islands, (profile.table_gap, profile.mount[1]), profile.wall_min)
        if islands
        else None
    )

    def snap(piece):
        return orient(_snap_to_circles(Polygon(piece.exterior), profile.teeth, profile.tool_radius,
                                      profile.table_gap), 1.0)

    polygon = snap(main)
    dims = {**profile.dimensions, "trimmed_for_jaw_gap": float(gap)}
    return dataclasses.replace(
        profile,
        polygon=polygon,
        arcs=tip_arcs(polygon, profile.teeth),
        bbox=tuple(polygon.bounds),
        dimensions=dims,
        carried=tuple(snap(p) for p in islands),
        web=web,
        web_thickness=profile.web_thickness if islands else 0.0,
    )


def _snap_to_circles(polygon: Polygon, teeth, tool_radius: float, z_min: float = -math.inf) -> Polygon:
    """Project vertices that closing regenerated next to a tooth circle back onto it (exact arcs for DXF).

    Closing by the tool radius R moves a disc's vertices radially by at most R (1/cos(h) - 1), h half a
    buffer step (1.5e-4 mm for R = 0.5); only vertices that close are moved, so fillet vertices stay where
    they are, and none is moved below z_min (mm, the table-gap cut).
    """
    tol = 1.25 * tool_radius * (1.0 / math.cos(_HALF_STEP) - 1.0) + constants.tol.circle_snap_slack

    def snap(coords):
        xy = np.array(coords, dtype=np.float64)
        for tooth in teeth:
            d = xy - tooth.centre
            rho = np.hypot(d[:, 0], d[:, 1])
            near = (np.abs(rho - tooth.radius) <= tol) & (rho > 0)
            snapped = tooth.centre + d[near] * (tooth.radius / rho[near])[:, None]
            # never below the table-gap cut (a vertex of that cut stays)
            low = snapped[:, 1] < z_min
            near[np.flatnonzero(near)[low]] = False
            xy[near] = snapped[~low]
        return xy

    snapped = Polygon(snap(polygon.exterior.coords), [snap(r.coords) for r in polygon.interiors])
    return snapped if snapped.is_valid else polygon


def tip_arcs(polygon: Polygon, teeth) -> tuple:
    """Runs of the exterior whose vertices lie on a tooth circle with chord steps of
    at most one buffer segment.

    Returns TipArc tuples, each running counter-clockwise (the exterior is counter-clockwise).
    """
    ring = np.asarray(orient(polygon, 1.0).exterior.coords)[:-1]
    n = len(ring)
    arcs = []
    max_step = 2 * _HALF_STEP * 1.05  # one 2*pi/(4*QUAD_SEGS) chord, with slack
    for tooth in teeth:
        d = ring - tooth.centre
        on = np.abs(np.hypot(d[:, 0], d[:, 1]) - tooth.radius) <= ON_CIRCLE_TOL * max(1.0, tooth.radius)
        ang = np.arctan2(d[:, 1], d[:, 0])
        step = np.mod(np.roll(ang, -1) - ang, 2 * np.pi)
        seg = on & np.roll(on, -1) & (step > 0) & (step <= max_step)
        if not seg.any():
            continue
        if seg.all():
            arcs.append(TipArc(tooth.name, tooth.centre, tooth.radius, 0.0, 2 * np.pi))
            continue
        start = int(np.flatnonzero(~seg)[0])  # begin scanning just after a non-arc segment
        i = 0
        while i < n:
            k = (start + i) % n
            if seg[k]:
                j = i
                while j < n and seg[(start + j) % n]:
                    j += 1
                a = (start + i) % n
                sweep_angle = float(step[[(start + m) % n for m in range(i, j)]].sum())
                arcs.append(TipArc(tooth.name, tooth.centre, tooth.radius, float(ang[a]),
                                   float(ang[a]) + sweep_angle))
                i = j
            else:
                i += 1
    return tuple(arcs)


def segment_bulges(polygon: Polygon, arcs) -> np.ndarray:
    """DXF bulge per exterior segment (N,) of the counter-clockwise exterior: tan(angle / 4) where the segment
    follows one of the tooth arcs, else 0."""
    ring = np.asarray(orient(polygon, 1.0).exterior.coords)[:-1]
    bulges = np.zeros(len(ring))
    nxt = np.roll(ring, -1, axis=0)
    for arc in arcs:
        d0, d1 = ring - arc.centre, nxt - arc.centre
        tol = ON_CIRCLE_TOL * max(1.0, arc.radius)
        on = (np.abs(np.hypot(*d0.T) - arc.radius) <= tol) & (np.abs(np.hypot(*d1.T) - arc.radius) <= tol)
        a0 = np.arctan2(d0[:, 1], d0[:, 0])
        step = np.mod(np.arctan2(d1[:, 1], d1[:, 0]) - a0, 2 * np.pi)
        rel = np.mod(a0 - arc.start, 2 * np.pi)
        inside = rel + step <= (arc.end - arc.start) + constants.tol.angle_tie
        hit = on & inside & (step > 0) & (step < np.pi / 2)
        bulges[hit] = np.tan(step[hit] / 4)
    return bulges


# --------------------------------------------------------------------------------------- synthetic inputs
def _touch_x(polygon: Polygon, height: float, radius: float, side: float) -> float:
    """x (mm) of a disc centre at ``height`` touching convex ``polygon`` from side +1 (right) or -1 (left).

    Exact: the boundary of polygon + radius is made of the edges offset outwards by radius and the vertex
    arcs; the extreme point of its cut with the line z = height lies on one of those pieces.
    """
    ring = np.asarray(orient(polygon, 1.0).exterior.coords)
    a, b = ring[:-1], ring[1:]
    edge = b - a
    length = np.hypot(edge[:, 0], edge[:, 1])
    normal = np.column_stack([edge[:, 1], -edge[:, 0]]) / np.where(length > 0, length, 1.0)[:, None]
    p, q = a + radius * normal, b + radius * normal
    dz = q[:, 1] - p[:, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (height - p[:, 1]) / dz
    crossing = (dz != 0) & (t >= 0) & (t <= 1)
    xs = [p[crossing, 0] + t[crossing] * (q[crossing, 0] - p[crossing, 0])]
    flat = (dz == 0) & (p[:, 1] == height)
    xs += [p[flat, 0], q[flat, 0]]
    dh = height - a[:, 1]
    reach = np.abs(dh) <= radius
    half = np.sqrt(np.maximum(radius**2 - dh[reach] ** 2, 0.0))
    xs += [a[reach, 0] + half, a[reach, 0] - half]
    xs = np.concatenate(xs)
    if xs.size == 0:
        raise InfeasibleGeometry(
            f"a tip of radius {radius} mm at z = {height} mm cannot touch the part: move the tip"
        )
    return float(xs.max() if side > 0 else xs.min())


def synthetic_inputs(outline, final_theta: float, tips, *, side: str = "right", gripper=None,
                     thickness: float = 6.0, n_poses: int = 181, opening: float | None = None) -> JawInputs:
    """Exact inputs for tests and examples: a convex part rotating about a fixed pivot at the origin.

    outline: (N, 2) part outline in its resting pose, mm, pivot at (0, 0).  final_theta: rad, > 0
    counter-clockwise.  tips: ((name, centre_height, radius, touches_from), ...), the first one (A or A')
    rides the part throughout: the jaw translates along x so that it keeps touching; the others are placed to
    touch the final pose.  opening: approach/release distance (default the part's width).  The sweep is the
    union of convex hulls of consecutive poses plus the approach and release translations, dilated by twice
    the largest distance a mid-sample pose leaves it (so it is conservative).
    """
    from shapely import affinity

    s = 1.0 if side == "right" else -1.0
    part = orient(shapely.convex_hull(shapely.multipoints(np.asarray(outline, dtype=np.float64))), 1.0)
    thetas = np.linspace(0.0, final_theta, n_poses)
    name0, h0, r0, from0 = tips[0]
    world = [affinity.rotate(part, t, origin=(0, 0), use_radians=True) for t in thetas]
    x_tip = np.array([_touch_x(p, h0, r0, s) for p in world])
    q0 = nearest_points(world[0], Point(x_tip[0], h0))[0] if r0 > 0 else Point(x_tip[0], h0)
    shift = -(x_tip - (x_tip[0] - q0.x))  # jaw frame x = world x + shift(theta)
    poses = [affinity.translate(p, dx) for p, dx in zip(world, shift, strict=True)]
    final = poses[-1]
    made = []
    for k, (name, height, radius, touches_from) in enumerate(tips):
        cx = x_tip[0] - q0.x if k == 0 else _touch_x(final, height, radius, s)
        centre = np.array([cx, height])
        contact = nearest_points(final, Point(*centre))[0] if radius > 0 else Point(*centre)
        made.append(Tip(name, centre, radius, np.array([contact.x, contact.y]), touches_from))
    opening = float(part.bounds[2] - part.bounds[0]) if opening is None else float(opening)
    back = -s * opening  # approach: the part arrives from the open side; release: it leaves the same way
    hulls = [shapely.convex_hull(shapely.union(a, b)) for a, b in zip(poses[:-1], poses[1:], strict=True)]
    hulls.append(shapely.convex_hull(shapely.union(poses[0], affinity.translate(poses[0], back))))
    hulls.append(shapely.convex_hull(shapely.union(final, affinity.translate(final, back))))
    sweep = shapely.union_all(hulls)
    mids = 0.5 * (thetas[:-1] + thetas[1:])
    mid_world = [affinity.rotate(part, t, origin=(0, 0), use_radians=True) for t in mids]
    mid_shift = -(np.array([_touch_x(p, h0, r0, s) for p in mid_world]) - (x_tip[0] - q0.x))
    mid_pts = np.vstack(
        [
            np.asarray(affinity.translate(p, dx).exterior.coords)
            for p, dx in zip(mid_world, mid_shift, strict=True)
        ]
    )
    err = float(np.max(shapely.distance(shapely.points(mid_pts), sweep))) if len(mid_pts) else 0.0
    sweep = sweep.buffer(2 * err + tol.approach_sweep_allowance, quad_segs=QUAD_SEGS)
    steps = [affinity.translate(poses[0], back * f) for f in (1.0, 0.5, 0.1)]
    release = [affinity.translate(final, back * f) for f in (0.1, 0.5, 1.0)]
    pose_list = ([(0.0, p) for p in steps] + [(float(t), p) for t, p in zip(thetas, poses, strict=True)]
                 + [(float(final_theta), p) for p in release])
    travel = opening + abs(float(shift[-1] - shift[0]))
    return JawInputs(side=side, tips=tuple(made), sweep=sweep, poses=tuple(pose_list),
                     final_theta=float(final_theta), thickness=thickness, travel=travel, gripper=gripper)
