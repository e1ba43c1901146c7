"""Checks on jaw profiles and solids, with structured results for checks.json (jawgen issue 4, item 4).

Every check returns a ``Check(name, ok, value, limit, where, message)``; ``check_jaw`` gathers them into
a ``CheckReport``. Distances are in mm, angles in ``where`` in degrees. A failed check names the jaw,
the angle and the point where it failed.

Clearance checks measure against the sampled part poses (not the sweep), exactly with shapely's polygon
distances; a disc tip's distance is the exact centre-to-polygon distance minus its radius. The searches for
the closest pose (body_clearance) and the deepest uncut point (tool_radius) skip only what a bound proves
cannot be the extreme, so they give the plain computation's value and first index (``_min_pose_distance``,
``_max_line_distance``); the STL round trip reads the written bytes back without a second parse when they are
the mesh's own float32 triangles (``_mesh_stl_roundtrip``). Tolerances:

* ``TOL`` (1e-3 mm): numerical tolerance for contact and clearance (the profile's circles are polygons with a
  chord sagitta of 1.2e-3 r, the sweep is simplified by 1e-4 mm);
* tool radius: the uncut air may leave at most ``TOOL_DEPTH_TOL`` (5e-3 mm) of material and an area of
  (``TOOL_AREA_TOL`` (1e-4 mm) + twice the buffer chords' sagitta) times the profile's perimeter.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import shapely
import shapely.ops
from shapely.geometry import Point, Polygon, box

from jawgen import constants
from jawgen.cad import sweep3d
from jawgen.cad.export import stl_bytes
from jawgen.cad.profiles import (
    DEFLECTION_FRACTION,
    QUAD_SEGS,
    JawInputs,
    JawProfile,
    disc,
    grasp_pose,
    opening,
    tip_distances,
    tooth_disc,
    tooth_zone_radius,
)
from jawgen.cad.solids import to_trimesh
from jawgen.part import jaw_density

#: mm, numerical tolerance of contact and clearance (`constants.tol.jaw_check`)
TOL = constants.tol.jaw_check
#: mm, material the uncut air may leave (tool-radius check)
TOOL_DEPTH_TOL = constants.tol.tool_depth
#: mm, the tool-radius check's area allowance per mm of perimeter
TOOL_AREA_TOL = constants.tol.tool_area
#: a measured value equal to its limit within this relative amount passes: no check fails on its own rounding
REL_TOL = constants.tol.limit_rel


def at_most(value: float, limit: float) -> bool:
    """value <= limit, where a value equal to the limit within REL_TOL (relative to the larger
    magnitude, at least 1 mm) counts as equal."""
    return bool(value <= limit + REL_TOL * max(1.0, abs(limit), abs(value)))


def at_least(value: float, limit: float) -> bool:
    """value >= limit, a value equal to it within REL_TOL (relative, as in `at_most`) counting as equal."""
    return at_most(-value, -limit)


@dataclass(frozen=True)
class Check:
    """One check: name, pass/fail, the measured value and its limit (mm unless the name says otherwise),
    where it was worst (jaw, angle in degrees, point) and a message a user can act on."""

    name: str
    ok: bool
    value: float | None
    limit: float | None
    where: dict | None
    message: str

    def to_dict(self) -> dict:
        """JSON-ready dict (floats, lists, None)."""
        return {
            "name": self.name,
            "ok": bool(self.ok),
            "value": _json(self.value),
            "limit": _json(self.limit),
            "where": _json(self.where),
            "message": self.message,
        }


@dataclass(frozen=True)
class CheckReport:
    """All checks of one or more jaws; ok is True when every check passed."""

    ok: bool
    checks: tuple

    @classmethod
    def of(cls, checks) -> "CheckReport":
        checks = tuple(checks)
        return cls(ok=all(c.ok for c in checks), checks=checks)

    def failed(self) -> tuple:
        """The checks that failed."""
        return tuple(c for c in self.checks if not c.ok)

    def to_dict(self) -> dict:
        """JSON-ready dict for checks.json: {"ok": bool, "checks": [...]}."""
        return {"ok": bool(self.ok), "checks": [c.to_dict() for c in self.checks]}


def _json(value):
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, dict):
        return {str(k): _json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_json(v) for v in value]
    if isinstance(value, (int, np.integer)):
        return int(value)
    value = float(value)
    return value if math.isfinite(value) else None


def _label(profile: JawProfile | None, inputs: JawInputs) -> dict:
    where = {"jaw": inputs.side}
    if profile is not None:
        where["style"] = profile.style
    return where


def _pt(geom) -> list:
    return [float(geom.x), float(geom.y)]


def _ends(line):
    """The two end points of a shortest line (equal when the geometries touch or overlap)."""
    a, b = shapely.get_coordinates(line)[[0, -1]]
    return Point(*a), Point(*b)


def _poses(inputs: JawInputs):
    thetas = np.array([t for t, _ in inputs.poses])
    polys = np.array([p for _, p in inputs.poses], dtype=object)
    return thetas, polys


# ------------------------------------------------------------------------------------------- clearance
#: _min_pose_distance: exact distances on every _STRIDE-th pose first; gaps of at
#: most _DIRECT poses are done whole
_STRIDE = 16
_DIRECT = 4
#: ... and when at least this fraction of the unmeasured poses is still open, all of those at once
_DENSE = 0.5
#: rounding slack of the distance bounds, relative to the coordinates' magnitude
#: (GEOS and numpy err by ~1e-15)
_SLACK = constants.tol.pose_distance_slack_rel


def _pose_vertices(polys):
    """(n, m, 2) coordinates of polygons that all have m coordinates and no holes (vertex j of one
    corresponds to vertex j of every other), else None."""
    counts = shapely.get_num_coordinates(polys)
    if counts.size == 0 or np.any(counts != counts[0]) or np.any(shapely.get_num_interior_rings(polys) != 0):
        return None
    return shapely.get_coordinates(polys).reshape(len(polys), int(counts[0]), 2)


def _min_pose_distance(geom, polys) -> tuple:
    """(k, d): the first index k of the smallest of ``shapely.distance(geom, polys)`` and
    that distance d, the same as that full computation, with GEOS distances for only part of
    the polygons when the minimum stands out.

    The bound: for two polygons P, Q whose rings correspond vertex by vertex (the poses: one outline moved),
    |dist(G, P) - dist(G, Q)| <= delta, the largest distance between corresponding vertices. Move each point
    of P's ring along the straight interpolation of its edge's end points: it moves by at most delta, so every
    point of one ring is within delta of the other; and a point farther than delta from Q's ring keeps its
    winding number (so its inside/outside) from P's ring to Q's, which covers GEOS's 0 for overlapping
    geometries. No convexity or rigidity is needed. So: exact distances on every _STRIDE-th polygon; then,
    while some polygon's bound from its nearest measured neighbours (distance - delta) can still reach the
    running minimum (plus a rounding slack), exact distances at the middles of such gaps (short gaps whole;
    all such polygons when they are most of the rest). The polygons left out are farther than the minimum, so
    neither it nor its first index can change.

    A jaw that keeps the clearance over a long stretch of the motion (a swept jaw) needs most poses anyway:
    then this costs about what the full computation does."""
    polys = np.asarray(polys, dtype=object)
    n = len(polys)
    verts = _pose_vertices(polys) if n > 2 * _STRIDE else None
    box_ = np.asarray(shapely.bounds(geom), dtype=np.float64)
    if verts is None or not np.all(np.isfinite(box_)):
        dist = shapely.distance(geom, polys)
        k = int(np.argmin(dist))
        return k, float(dist[k])
    slack = _SLACK * max(1.0, float(np.max(np.abs(verts))), float(np.max(np.abs(box_))))
    dist = np.full(n, np.inf)
    known = np.zeros(n, dtype=bool)
    new = np.unique(np.r_[np.arange(0, n, _STRIDE), n - 1])
    while new.size:
        dist[new] = shapely.distance(geom, polys[new])
        known[new] = True
        if np.isnan(dist[new]).any():  # not a plain distance (NaN): keep the full computation's semantics
            dist = shapely.distance(geom, polys)
            k = int(np.argmin(dist))
            return k, float(dist[k])
        measured, todo = np.flatnonzero(known), np.flatnonzero(~known)
        lo = measured[np.searchsorted(measured, todo) - 1]     # nearest measured poses on either side
        hi = measured[np.searchsorted(measured, todo)]
        reach = np.maximum(dist[lo] - _displacement(verts[todo], verts[lo]),
                           dist[hi] - _displacement(verts[todo], verts[hi]))
        open_ = reach <= float(np.min(dist)) + slack
        if not open_.any():
            break
        if np.count_nonzero(open_) >= _DENSE * todo.size:
            new = todo[open_]
            continue
        lo, hi = lo[open_], hi[open_]
        short = hi - lo <= _DIRECT
        new = np.unique(np.r_[todo[open_][short], (lo[~short] + hi[~short]) // 2])
    k = int(np.argmin(dist))
    return k, float(dist[k])


def _displacement(a, b):
    """(n,) largest distance between corresponding vertices of a[i] and b[i], both (n, m, 2)."""
    return np.sqrt(np.max(np.sum((a - b) ** 2, axis=-1), axis=-1))


def material_depth(material, polygon: Polygon) -> float:
    """How deep (mm) material reaches into polygon: the thickness of their overlap, twice the radius of the
    largest circle inscribed in any piece of it (a lens of depth d or a strip of width d gives d). 0 when they
    only touch or are apart."""
    inter = shapely.intersection(material, polygon)
    pieces = [g for g in getattr(inter, "geoms", [inter]) if isinstance(g, Polygon) and g.area > 0]
    if not pieces:
        return 0.0
    # GEOS refines the circle to within the tolerance; 1e-4 mm keeps the depth within 2e-4 mm of the truth
    radii = shapely.length(shapely.maximum_inscribed_circle(np.array(pieces, dtype=object),
                                                            constants.tol.inscribed_circle))
    return float(2.0 * np.max(radii))


def check_body_clearance(profile: JawProfile, inputs: JawInputs, *, tol: float = TOL) -> Check:
    """Distance from the jaw with its teeth removed (discs of ``tooth_zone_radius`` about each tooth) to every
    sampled pose must be at least clearance - tol. Reports the minimum, its angle and the jaw point."""
    spec = inputs.spec
    zones = shapely.union_all([disc(t.centre, tooth_zone_radius(t, spec)) for t in profile.teeth])
    body = profile.material.difference(zones)
    thetas, polys = _poses(inputs)
    k, value = _min_pose_distance(body, polys)
    jaw_pt, part_pt = _ends(shapely.shortest_line(body, polys[k]))
    limit = spec.clearance - tol
    where = {**_label(profile, inputs), "theta_deg": math.degrees(thetas[k]), "pose_index": k,
             "point": _pt(jaw_pt), "part_point": _pt(part_pt)}
    ok = at_least(value, limit)
    msg = (f"{inputs.side} jaw ({profile.style}): minimum clearance {value:.4f} mm at theta = "
           f"{math.degrees(thetas[k]):.2f} deg, jaw point ({jaw_pt.x:.3f}, {jaw_pt.y:.3f})")
    if not ok:
        msg += f" is below the clearance {spec.clearance} mm: the jaw body comes too close to the part"
    return Check("body_clearance", ok, value, limit, where, msg)


def _excluded_radius(tooth, design_tip, inputs) -> float:
    """Material about a tooth that the penetration check leaves to the tip checks: the disc itself, or for a
    point tip machined as a nose the nose and its fillets (nose radius + 2 tool radii; see check_nose)."""
    if design_tip.radius > 0:
        return tooth.radius + constants.tol.tooth_disc_margin
    return tooth.radius + 2 * inputs.spec.tool_radius


def check_material_penetration(profile: JawProfile, inputs: JawInputs, *, tol: float = TOL) -> Check:
    """No jaw material except the tooth discs themselves may enter any pose deeper
    than tol (necks, fillets)."""
    design = {t.name: t for t in inputs.tips}
    discs = shapely.union_all(
        [disc(t.centre, _excluded_radius(t, design[t.name], inputs)) for t in profile.teeth]
    )
    rest = profile.material.difference(discs)
    thetas, polys = _poses(inputs)
    shapely.prepare(rest)                                  # one geometry against hundreds of poses
    hits = np.flatnonzero(shapely.intersects(rest, polys))
    depth = np.zeros(len(polys))
    for i in hits:
        depth[i] = material_depth(rest, polys[i])
    k = int(np.argmax(depth))
    where = {**_label(profile, inputs), "theta_deg": math.degrees(thetas[k]), "pose_index": k}
    if depth[k] > 0:
        inter = shapely.intersection(rest, polys[k])
        where["point"] = _pt(inter.representative_point())
    ok = at_most(depth[k], tol)
    msg = (
        f"{inputs.side} jaw ({profile.style}): deepest non-tooth material inside the part {depth[k]:.4f} mm"
        + (
            ""
            if ok
            else f" at theta = {math.degrees(thetas[k]):.2f} deg, point {where.get('point')}: the jaw "
            "collides with the part"
        )
    )
    return Check("material_penetration", ok, float(-depth[k]), -tol, where, msg)


def check_tips(inputs: JawInputs, *, tol: float = TOL, profile: JawProfile | None = None) -> tuple:
    """Tip checks against the sampled poses, with the design tips (a radius-0 tip is the paper's point):

    * tip_penetration: every tip's signed distance to every pose >= -tol;
    * tip_access: a tip with touches_from > 0 (B, B') keeps distance > tol at every pose with
      theta < touches_from - angle_tol;
    * tip_touch: at the grasp pose (theta_d) every tip's |distance| <= tol.
    """
    thetas, polys = _poses(inputs)
    label = _label(profile, inputs)
    worst_pen, worst_access = _worst_tip_distances(inputs, thetas, polys, tol)
    return (_tip_penetration(inputs, worst_pen, thetas, label, tol),
            _tip_access(inputs, worst_access, thetas, polys, label, tol),
            _tip_touch(inputs, label, tol))


def _worst_tip_distances(inputs: JawInputs, thetas, polys, tol: float) -> tuple:
    """((distance mm, tip, pose index) of the smallest tip-to-pose distance of any tip, (distance, tip, pose
    index, first touch θ rad or None) of the smallest before touches_from − angle_tol of a tip with
    touches_from > 0, tip None when there is none): the worst cases of `check_tips`."""
    angle_tol = inputs.spec.angle_tol
    worst_pen = (math.inf, None, None)
    worst_access = (math.inf, None, None, None)
    for tip in inputs.tips:
        dist = tip_distances(tip.centre, tip.radius, polys)
        k = int(np.argmin(dist))
        if dist[k] < worst_pen[0]:
            worst_pen = (float(dist[k]), tip, k)
        if tip.touches_from > 0:
            early = thetas < tip.touches_from - angle_tol
            if early.any():
                idx = np.flatnonzero(early)
                j = int(idx[np.argmin(dist[idx])])
                hit = idx[dist[idx] <= tol]
                first = float(np.min(thetas[hit])) if hit.size else None
                if dist[j] < worst_access[0]:
                    worst_access = (float(dist[j]), tip, j, first)
    return worst_pen, worst_access


def _tip_penetration(inputs: JawInputs, worst, thetas, label: dict, tol: float) -> Check:
    """`check_tips`' tip_penetration: the smallest tip-to-part distance `worst` (mm, tip, pose index) is at
    least −tol."""
    value, tip, k = worst
    where = {**label, "tip": tip.name, "theta_deg": math.degrees(thetas[k]), "pose_index": k,
             "point": [float(v) for v in tip.centre]}
    ok = at_least(value, -tol)
    return Check(
        "tip_penetration",
        ok,
        value,
        -tol,
        where,
        f"{inputs.side} jaw: smallest tip-to-part distance {value:.4f} mm (tip {tip.name}, theta = "
        f"{math.degrees(thetas[k]):.2f} deg)" + ("" if ok else ": the tip penetrates the part"),
    )


def _tip_access(inputs: JawInputs, worst, thetas, polys, label: dict, tol: float) -> Check:
    """`check_tips`' tip_access: the smallest early distance `worst` (mm, tip, pose index, first touch) of a
    tip with touches_from > 0 exceeds tol (passes when no tip has touches_from > 0)."""
    value, tip, k, first = worst
    if tip is None:
        return Check("tip_access", True, None, tol, label,
                     f"{inputs.side} jaw: no tip with touches_from > 0, nothing to check")
    ok = at_least(value, tol)
    where = {**label, "tip": tip.name, "theta_deg": math.degrees(thetas[k]), "pose_index": k,
             "point": _pt(_ends(shapely.shortest_line(Point(*tip.centre), polys[k]))[1]),
             "first_touch_deg": None if first is None else math.degrees(first)}
    return Check(
        "tip_access",
        ok,
        value,
        tol,
        where,
        f"{inputs.side} jaw: tip {tip.name} keeps {value:.4f} mm from the part before "
        "theta_d - angle_tol"
        + (
            ""
            if ok
            else f"; it first touches at theta = {where['first_touch_deg']:.2f} deg, worst at "
            f"{math.degrees(thetas[k]):.2f} deg, part point {where['point']}: it is not accessible, "
            "move it"
        ),
    )


def _tip_touch(inputs: JawInputs, label: dict, tol: float) -> Check:
    """`check_tips`' tip_touch: at the grasp pose (θd) every tip's |distance| to the part is at most tol."""
    k, theta_d, final = grasp_pose(inputs)
    dists = {t.name: float(tip_distances(t.centre, t.radius, [final])[0]) for t in inputs.tips}
    name = max(dists, key=lambda n: abs(dists[n]))
    ok = at_most(abs(dists[name]), tol)
    return Check(
        "tip_touch", ok, dists[name], tol, {**label, "tip": name, "theta_deg": math.degrees(theta_d),
                                            "pose_index": k, "distances": dists},
        f"{inputs.side} jaw: at theta_d the tips' distances to the part are "
        + ", ".join(f"{n} {d:+.4f}" for n, d in dists.items()) + " mm"
        + ("" if ok else f"; tip {name} does not touch within {tol} mm"))


def check_teeth_reach(profile: JawProfile, inputs: JawInputs, *, tol: float = TOL) -> Check:
    """The profile's material reaches each tip's contact at theta_d: the profile's distance to the contact
    point <= tol and it contains the tooth disc (up to the polygon's chords)."""
    worst = (0.0, None)
    for tooth in profile.teeth:
        gap = float(profile.material.distance(Point(*tooth.contact)))
        missing = tooth_disc(tooth).difference(profile.material).area
        # a missing sliver of area ~ chord x depth counts by its depth: area over the tooth's diameter
        gap = max(gap, missing / (2 * tooth.radius))
        if gap >= worst[0]:
            worst = (gap, tooth)
    gap, tooth = worst
    ok = at_most(gap, tol)
    where = {**_label(profile, inputs), "tip": tooth.name, "point": [float(v) for v in tooth.contact]}
    return Check("teeth_reach", ok, gap, tol, where,
                 f"{inputs.side} jaw ({profile.style}): the teeth reach their contacts within {gap:.2e} mm"
                 + ("" if ok else f"; tooth {tooth.name} is short of its contact, or cut"))


def check_nose(profile: JawProfile, inputs: JawInputs, *, tol: float = TOL) -> Check | None:
    """For point tips (radius 0) machined as noses: how deep the nose and its fillets (material within nose
    radius + 2 tool radii of its centre) reach into the point-tip poses. The part is pushed aside by that
    much, so it must stay below the clearance. None when no tip is a point."""
    design = {t.name: t for t in inputs.tips}
    noses = [t for t in profile.teeth if design[t.name].radius == 0]
    if not noses:
        return None
    thetas, polys = _poses(inputs)
    worst = (0.0, noses[0], 0)
    for nose in noses:
        zone = profile.material.intersection(
            disc(nose.centre, _excluded_radius(nose, design[nose.name], inputs))
        )
        for k in np.flatnonzero(shapely.intersects(zone, polys)):
            depth = material_depth(zone, polys[k])
            if depth > worst[0]:
                worst = (depth, nose, int(k))
    depth, nose, k = worst
    limit = inputs.spec.clearance
    ok = at_most(depth, limit)
    return Check(
        "nose_deviation",
        ok,
        depth,
        limit,
        {**_label(profile, inputs), "tip": nose.name, "theta_deg": math.degrees(thetas[k])},
        f"{inputs.side} jaw: point tip {nose.name} is machined as a {nose.radius} mm nose, which overlaps "
        f"the point-tip poses by up to {depth:.4f} mm (theta = {math.degrees(thetas[k]):.2f} deg)"
        + ("" if ok else ": more than the clearance, plan the motion for disc tips instead"),
    )


# -------------------------------------------------------------------------------------- machinability
def check_table_gap(profile: JawProfile, inputs: JawInputs) -> Check:
    """No material below z = table_gap (lowest vertex of the profile)."""
    gap = inputs.spec.table_gap
    zmin = float(profile.material.bounds[1])
    ring = shapely.get_coordinates(profile.material)
    low = ring[int(np.argmin(ring[:, 1]))]
    ok = at_least(zmin, gap)
    return Check("table_gap", ok, zmin, gap, {**_label(profile, inputs), "point": [float(v) for v in low]},
                 f"{inputs.side} jaw ({profile.style}): lowest material at z = {zmin:.4f} mm"
                 + ("" if ok else f", below table_gap {gap} mm: the jaw would rub the table"))


def check_wall(profile: JawProfile, inputs: JawInputs) -> Check:
    """Minimum wall: the profile minus the counterbores, eroded by wall_min / 2, stays one piece (and so does
    each carried tooth's island, which its web holds), and the eroded cores reach within (tooth radius +
    wall_min / 2) of every tooth centre (the teeth stay attached)."""
    w = inputs.spec.wall_min
    solid = profile.polygon
    for hole in profile.holes:
        solid = solid.difference(disc(hole.centre, hole.cbore_diameter / 2))
    where = _label(profile, inputs)
    cores = []
    for piece_of_jaw in (solid, *profile.carried):
        core = piece_of_jaw.buffer(-w / 2, quad_segs=QUAD_SEGS)
        # pieces of (numerically) zero area are erosion remnants of features exactly
        # wall_min thick, not islands
        remnant = constants.tol.erosion_remnant_rel * w * w
        pieces = [] if core.is_empty else [p for p in getattr(core, "geoms", [core]) if p.area > remnant]
        if len(pieces) != 1:
            if pieces:
                small = min(pieces, key=lambda p: p.area)
                where["point"] = _pt(small.representative_point())
            return Check("wall_min", False, float(len(pieces)), 1.0, where,
                         f"{inputs.side} jaw ({profile.style}): eroding by wall_min/2 = {w / 2} mm leaves "
                         f"{len(pieces)} pieces: a wall is thinner than {w} mm near {where.get('point')}")
        cores.append(pieces[0])
    core = shapely.union_all(cores)
    reach = {t.name: float(core.distance(Point(*t.centre))) - (t.radius + w / 2) for t in profile.teeth}
    name = max(reach, key=reach.get)
    ok = at_most(reach[name], 0.0)
    where.update(tip=name)
    return Check(
        "wall_min",
        ok,
        reach[name],
        0.0,
        where,
        f"{inputs.side} jaw ({profile.style}): walls are at least {w} mm and the teeth stay attached"
        if ok
        else f"{inputs.side} jaw ({profile.style}): tooth {name} hangs on a neck thinner than {w} mm",
    )


def _max_line_distance(coords, lines) -> tuple:
    """(i, d): the first index i of the largest of ``shapely.distance(shapely.points(coords), lines)`` and
    that distance d, the same as that full computation, with GEOS distances for only a few points.

    Each point's numpy distance to the segments at its two nearest vertices of lines bounds its distance
    to lines from above (any segment of lines does). The point with the largest bound gets its exact
    distance d0; only points whose bound (plus a rounding slack) reaches d0 can be the farthest or tie
    with it, and only those are measured exactly."""
    parts = [g for g in shapely.get_parts(lines) if len(g.coords) >= 2]
    if len(coords) < 64 or not parts or any(g.geom_type not in ("LineString", "LinearRing") for g in parts):
        d = shapely.distance(shapely.points(coords), lines)
        i = int(np.argmax(d))
        return i, float(d[i])
    from scipy.spatial import cKDTree  # loaded with trimesh anyway

    starts, verts, before, after = [], [], [], []
    offset = 0
    for g in parts:
        c = shapely.get_coordinates(g)
        m = len(c) - 1                                          # segments c[j] -> c[j + 1]
        starts.append(c)
        j = np.arange(m + 1)
        if m > 1 and np.array_equal(c[0], c[-1]):               # a closed ring: its last vertex is its first
            j = j[:-1]
            before.append(offset + (j - 1) % m)
        else:
            before.append(offset + np.maximum(j - 1, 0))
        after.append(offset + np.minimum(j, m - 1))
        verts.append(c[j])
        offset += m + 1                                         # segment s runs from point s to point s + 1
    ends = np.concatenate(starts)
    verts = np.concatenate(verts)
    before, after = np.concatenate(before), np.concatenate(after)
    k = min(2, len(verts))
    near = cKDTree(verts).query(coords, k=k)[1].reshape(len(coords), k)
    segs = np.concatenate([before[near], after[near]], axis=1)  # (n, 2k) segment indices
    ax, ay = ends[segs, 0], ends[segs, 1]
    bx, by = ends[segs + 1, 0] - ax, ends[segs + 1, 1] - ay
    px, py = coords[:, 0:1] - ax, coords[:, 1:2] - ay
    len2 = bx * bx + by * by
    t = np.clip(np.divide(px * bx + py * by, len2, out=np.zeros_like(len2), where=len2 > 0), 0.0, 1.0)
    upper = np.sqrt(np.min((px - t * bx) ** 2 + (py - t * by) ** 2, axis=1))
    slack = _SLACK * max(1.0, float(np.max(np.abs(coords))), float(np.max(np.abs(verts))))
    i0 = int(np.argmax(upper))
    d0 = float(shapely.distance(shapely.points(coords[i0]), lines))
    if not math.isfinite(d0):
        d = shapely.distance(shapely.points(coords), lines)
        i = int(np.argmax(d))
        return i, float(d[i])
    # holds i0; in order, so argmax finds the first
    cand = np.flatnonzero(upper + slack >= d0)
    d = shapely.distance(shapely.points(coords[cand]), lines)
    j = int(np.argmax(d))
    return int(cand[j]), float(d[j])


def check_tool_radius(profile: JawProfile, inputs: JawInputs) -> Check:
    """Every concave corner of the material has at least the tool radius: the air around the profile must
    equal its opening by the tool radius. Fails when the uncut residue is deeper than TOOL_DEPTH_TOL or
    larger than TOOL_AREA_TOL x the air boundary length; reports the worst residue's location."""
    tool = inputs.spec.tool_radius
    material = profile.material
    x0, z0, x1, z1 = material.bounds
    margin = 4 * tool + 1.0
    frame = box(x0 - margin, z0 - margin, x1 + margin, z1 + margin)
    air = frame.difference(material)
    cut = opening(air, tool)
    residue = air.difference(cut).intersection(material.buffer(tool, quad_segs=QUAD_SEGS))
    parts = shapely.get_parts(residue)
    areas = shapely.area(parts)
    keep = ~shapely.is_empty(parts) & (areas > 0)
    pieces = parts[keep]
    area = float(sum(areas[keep].tolist()))  # summed in order, as a loop over the pieces would
    depth, where_pt = 0.0, None
    if pieces.size:
        # the residue vertex farthest from the cut boundary (the first deepest point wins, as a loop
        # over the pieces in order would find it)
        coords = shapely.get_coordinates(pieces)
        i, d = _max_line_distance(coords, cut.boundary)
        if d > 0.0:
            depth, where_pt = d, [float(v) for v in coords[i]]
    # buffer chords (sagitta s = R (1 - cos(pi / 4 QUAD_SEGS))) leave slivers of about 2 s per unit length
    sagitta = tool * (1.0 - math.cos(math.pi / (4 * QUAD_SEGS)))
    area_limit = (TOOL_AREA_TOL + 2 * sagitta) * float(shapely.length(shapely.boundary(material)))
    ok = at_most(depth, TOOL_DEPTH_TOL) and at_most(area, area_limit)
    where = {**_label(profile, inputs), "point": where_pt, "area": area, "area_limit": area_limit}
    return Check(
        "tool_radius",
        ok,
        depth,
        TOOL_DEPTH_TOL,
        where,
        f"{inputs.side} jaw ({profile.style}): a {tool} mm tool leaves {depth:.2e} mm ({area:.2e} mm^2)"
        + ("" if ok else f" uncut at {where_pt}: a concave corner is sharper than the tool radius"),
    )


# ------------------------------------------------------------------------------------------- strength
#: sections sampled along a tooth's neck, from the tooth centre to its root in the body
_NECK_SECTIONS = 12


def _second_moment(polygon: Polygon, direction) -> tuple:
    """(I, c): second moment of area (mm⁴) of a polygon about its centroidal axis perpendicular to the unit
    direction (2,) — I = ∫ ((p − centroid)·direction)² dA, by Green's theorem on the exterior (holes
    subtracted) — and the largest |(p − centroid)·direction| of its vertices (mm)."""
    cx, cz = polygon.centroid.x, polygon.centroid.y
    u = np.asarray(direction, dtype=np.float64)

    def ring_moment(coords):
        p = np.asarray(coords, dtype=np.float64) - [cx, cz]
        s = p @ u                                           # coordinate along the direction
        t = p @ np.array([-u[1], u[0]])                     # and across it
        s0, s1, t0, t1 = s[:-1], s[1:], t[:-1], t[1:]
        cross = s0 * t1 - s1 * t0
        return float(np.sum(cross * (s0 * s0 + s0 * s1 + s1 * s1)) / 12.0)

    ext = shapely.geometry.polygon.orient(polygon, 1.0)
    inertia = abs(ring_moment(ext.exterior.coords)) - sum(abs(ring_moment(r.coords)) for r in ext.interiors)
    verts = np.asarray(ext.exterior.coords) - [cx, cz]
    return inertia, float(np.max(np.abs(verts @ u)))


def _chord_width(material, point, axis) -> float:
    """Width (mm) of the material's chord through point (2,) perpendicular to the unit axis (2,): the length
    of the piece of that line inside the material that holds the point (0 when the point is outside)."""
    normal = np.array([-axis[1], axis[0]])
    far = 1e4
    line = shapely.LineString([point - far * normal, point + far * normal])
    pieces = shapely.get_parts(shapely.intersection(material, line))
    here = Point(*point)
    widths = [float(g.length) for g in pieces if g.distance(here) < constants.tol.coincident]
    return max(widths, default=0.0)


def _neck_width(material, point, axis) -> float:
    """`_chord_width` at point, or where the straight axis leaves a bent neck (the point in the air), at the
    material's point nearest to it."""
    width = _chord_width(material, point, axis)
    if width > 0:
        return width
    near, _ = shapely.ops.nearest_points(material, Point(*point))
    return _chord_width(material, np.array([near.x, near.y]), axis)


def tooth_beams(profile: JawProfile, inputs: JawInputs) -> list:
    """Beam model of each tooth under the grip force F (N, `[gripper] grip_force`, all of
    it on the one tooth, along its contact normal into the jaw): [{tip, kind, deflection
    (mm), stress (MPa), length (mm), section}].

    * a tooth in the slab ("neck"): a cantilever of the finger width W from its root — the nearest point of
      the body that stays after eroding the material by the neck's half-width max(r, 0.55 wall_min) — to the
      contact. At sections s along that axis (from the root, `_NECK_SECTIONS` of them) the actual chord width
      h(s) of the material gives I = W h³ / 12 and A = W h; the force's component across the axis F_t bends
      it (moment F_t (a − s), a the contact's distance along the axis), along it F_a compresses it: stress =
      max_s 6 F_t (a − s) / (W h²) + F_a / (W h); deflection = ∫ F_t (a − s)² / (E I(s)) ds + ∫ F_a / (E A)
      ds (Euler–Bernoulli, trapezoidal in s; shear deflection neglected).
    * a tooth carried by the web ("web"): its island is a cantilever along Y from the web face to the load's
      resultant at y = 0 (a = W / 2), of the island's own XZ section: I about the centroidal axis across the
      force, c the farthest fibre: deflection F a³ / (3 E I), stress F a c / I.
    E and the yield are the `[gripper] material`'s (`Gripper.elastic`)."""
    spec = inputs.spec
    force = float(spec.grip_force)
    modulus, _ = spec.elastic
    width = profile.width
    beams = []
    for tooth in profile.teeth:
        into = np.asarray(tooth.centre) - np.asarray(tooth.contact)  # the part pushes the tooth this way
        n_into = float(np.hypot(*into))
        f_dir = into / n_into if n_into > 0 else np.array([1.0, 0.0])
        island = next((p for p in profile.carried if p.contains(Point(*tooth.centre))), None)
        if island is not None:
            inertia, fibre = _second_moment(island, f_dir)
            arm = width / 2
            beams.append({"tip": tooth.name, "kind": "web", "length": arm, "inertia_mm4": inertia,
                          "deflection": force * arm ** 3 / (3 * modulus * inertia),
                          "stress": force * arm * fibre / inertia})
            continue
        half = max(tooth.radius, 0.55 * spec.wall_min)
        body = profile.polygon.buffer(-1.01 * half, quad_segs=QUAD_SEGS)
        root = (np.array(shapely.get_coordinates(shapely.shortest_line(body, Point(*tooth.centre)))[0])
                if not body.is_empty else np.asarray(tooth.centre))
        axis = np.asarray(tooth.contact) - root
        a = float(np.hypot(*axis))
        if a <= constants.tol.coincident:
            beams.append({"tip": tooth.name, "kind": "neck", "length": 0.0, "deflection": 0.0, "stress": 0.0})
            continue
        axis = axis / a
        f_t = force * abs(float(f_dir[0] * axis[1] - f_dir[1] * axis[0]))
        f_a = force * abs(float(f_dir @ axis))
        reach = min(a, float(np.hypot(*(np.asarray(tooth.centre) - root))))  # sections up to the tooth centre
        s = np.linspace(0.0, reach, _NECK_SECTIONS)
        h = np.array([_neck_width(profile.polygon, root + si * axis, axis) for si in s])
        h = np.maximum(h, constants.tol.neck_width_floor)
        inertia = width * h ** 3 / 12
        stress = float(np.max(6 * f_t * (a - s) / (width * h ** 2) + f_a / (width * h)))
        bend = np.trapezoid(f_t * (a - s) ** 2 / (modulus * inertia), s) if reach > 0 else 0.0
        axial = np.trapezoid(f_a / (modulus * width * h), s) if reach > 0 else 0.0
        beams.append({"tip": tooth.name, "kind": "neck", "length": a, "min_section_mm": float(h.min()),
                      "deflection": float(bend + axial), "stress": stress})
    return beams


def check_tooth_strength(profile: JawProfile, inputs: JawInputs) -> tuple:
    """tooth_deflection: every tooth's deflection at its contact under the grip force (`tooth_beams`) is at
    most DEFLECTION_FRACTION of the clearance; tooth_stress: its largest bending + axial stress stays below
    the yield of `[gripper] material`.  Both report the worst tooth."""
    spec = inputs.spec
    beams = tooth_beams(profile, inputs)
    _, yield_mpa = spec.elastic
    label = _label(profile, inputs)
    worst_d = max(beams, key=lambda b: b["deflection"])
    worst_s = max(beams, key=lambda b: b["stress"])
    limit_d = DEFLECTION_FRACTION * spec.clearance
    ok_d, ok_s = at_most(worst_d["deflection"], limit_d), at_most(worst_s["stress"], yield_mpa)
    where = lambda b: {**label, "tip": b["tip"], "kind": b["kind"], "length": b["length"],  # noqa: E731
                       "grip_force_n": spec.grip_force, "material": spec.material}
    return (
        Check(
            "tooth_deflection",
            ok_d,
            worst_d["deflection"],
            limit_d,
            where(worst_d),
            f"{inputs.side} jaw ({profile.style}): tooth {worst_d['tip']} ({worst_d['kind']}) deflects "
            f"{worst_d['deflection']:.2e} mm at its contact under {spec.grip_force:g} N"
            + (
                ""
                if ok_d
                else f", more than {DEFLECTION_FRACTION:g} x the clearance ({limit_d:.3g} mm): "
                "raise tip_radius or wall_min, or lower grip_force"
            ),
        ),
        Check(
            "tooth_stress",
            ok_s,
            worst_s["stress"],
            yield_mpa,
            where(worst_s),
            f"{inputs.side} jaw ({profile.style}): tooth {worst_s['tip']} ({worst_s['kind']}) is stressed to "
            f"{worst_s['stress']:.3g} MPa under {spec.grip_force:g} N ({spec.material}: yield "
            f"{yield_mpa:g} MPa)"
            + (
                ""
                if ok_s
                else ": it would yield; raise tip_radius or wall_min, a stronger material, or lower "
                "grip_force"
            ),
        ),
    )


def check_stroke(inputs: JawInputs) -> Check:
    """The jaw travel the grasp needs fits the gripper stroke (always ok without a stroke limit).

    `stroke` is the total opening.  The jaws are built for an approach from stroke / 2 away
    (grasp.motion.jaw_opening), so 2 (`inputs.travel` - stroke / 2) is what the grasp itself closes
    between the jaws, plus the clearance to start clear of the part.  With the symmetric drive each jaw
    closes half of that within half the stroke; with a fixed drive the moving jaw closes all of it within
    the whole stroke (`Gripper.stroke_per_jaw`)."""
    spec = inputs.spec
    share = spec.stroke_per_jaw()
    if share is None:
        return Check("stroke", True, inputs.travel, None, {"jaw": inputs.side},
                     f"{inputs.side} jaw travels {inputs.travel:.3f} mm, no stroke limit")
    closing = 2 * (inputs.travel - spec.stroke / 2)             # between the jaws, while the part turns
    fixed = share == spec.stroke
    need = (closing if fixed else closing / 2) + spec.clearance
    ok = at_most(need, share)
    who = f"the moving jaw ({spec.drive})" if fixed else f"{inputs.side} jaw"
    return Check(
        "stroke",
        ok,
        need,
        share,
        {"jaw": inputs.side, "by": max(need - share, 0.0)},
        f"{who} needs {need:.3f} mm of travel (the grasp's closing plus the clearance) of the {share:.4g} mm "
        f"{'the whole' if fixed else 'its half of the'} gripper.stroke = {spec.stroke:.4g} mm gives"
        + ("" if ok else f": short by {need - share:.3f} mm; choose a gripper with a longer stroke"),
    )


# ---- the gripper's datasheet limits (issue 21): finger length, finger mass, moment at the jaw guide

def finger_length(profile: JawProfile) -> float:
    """The finger's length (mm): from the mounting face's top edge down to the jaw's lowest point."""
    return float(profile.mount[3] - profile.bbox[1])


def check_finger_length(profile: JawProfile, inputs: JawInputs) -> Check | None:
    """The finger is no longer than the datasheet's `max_finger_length` (None when no limit is given)."""
    limit = inputs.spec.max_finger_length
    if limit is None:
        return None
    length = finger_length(profile)
    ok = at_most(length, limit)
    return Check(
        "finger_length",
        ok,
        length,
        limit,
        {**_label(profile, inputs), "by": max(length - limit, 0.0)},
        f"{inputs.side} jaw ({profile.style}) is {length:.3f} mm long from its mounting face's top edge "
        f"(gripper.max_finger_length {limit:.4g} mm)"
        + (
            ""
            if ok
            else f": {length - limit:.3f} mm too long; mount the gripper lower (the interface's "
            f"`top`) or choose a gripper that takes longer fingers"
        ),
    )


def check_finger_mass(profile: JawProfile, inputs: JawInputs, solid) -> Check | None:
    """The finger's mass (kg: the solid's volume times `jaw_density`) is within `max_finger_mass`."""
    limit = inputs.spec.max_finger_mass
    if limit is None or solid is None:
        return None
    density = jaw_density(inputs.spec)
    mass = float(solid.volume()) * density * 1e-6        # mm³ · g/cm³ = 1e-3 g = 1e-6 kg
    ok = at_most(mass, limit)
    return Check(
        "finger_mass",
        ok,
        mass,
        limit,
        {**_label(profile, inputs), "by": max(mass - limit, 0.0), "density_g_cm3": density},
        f"{inputs.side} jaw ({profile.style}) weighs {mass * 1000:.4g} g at {density} g/cm³ "
        f"(gripper.max_finger_mass {limit * 1000:.4g} g)"
        + ("" if ok else f": {(mass - limit) * 1000:.4g} g too heavy; a lighter material or a shorter jaw"),
    )


def guide_moment(profile: JawProfile, inputs: JawInputs) -> float:
    """The static moment (N·m) at the jaw guide under the gripping force: grip_force times the
    lever from the guide (`guide_offset` mm above the mounting face's top edge, 0 when not
    given) down to the lowest tip contact."""
    spec = inputs.spec
    guide_z = profile.mount[3] + (spec.guide_offset or 0.0)
    lowest = min(float(t.contact[1]) for t in profile.teeth)
    return spec.grip_force * (guide_z - lowest) * 1e-3


def check_guide_moment(profile: JawProfile, inputs: JawInputs) -> Check | None:
    """The moment at the jaw guide is within the datasheet's `max_moment` (None when no limit is given)."""
    limit = inputs.spec.max_moment
    if limit is None:
        return None
    moment = guide_moment(profile, inputs)
    ok = at_most(moment, limit)
    return Check(
        "guide_moment",
        ok,
        moment,
        limit,
        {**_label(profile, inputs), "by": max(moment - limit, 0.0)},
        f"{inputs.side} jaw ({profile.style}): {inputs.spec.grip_force:.4g} N at the lowest tip makes "
        f"{moment:.4g} N·m at the jaw guide (gripper.max_moment {limit:.4g} N·m)"
        + ("" if ok else f": {moment - limit:.4g} N·m too much; a shorter finger or a lower grip_force"),
    )


def limit_checks(profile: JawProfile, inputs: JawInputs, solid=None) -> tuple:
    """The datasheet-limit checks that apply (those whose limit the part file gives)."""
    found = (check_finger_length(profile, inputs), check_guide_moment(profile, inputs),
             check_finger_mass(profile, inputs, solid))
    return tuple(c for c in found if c is not None)


# ----------------------------------------------------------------------------------------------- mesh
def check_mesh(solid, *, jaw: str = "") -> tuple:
    """Mesh checks of a jaw solid (manifold3d.Manifold or trimesh.Trimesh): manifold status
    clean, watertight, consistent winding, positive volume, one connected body, and an STL
    written and read back still watertight."""
    label = {"jaw": jaw} if jaw else {}
    checks = []
    if hasattr(solid, "status"):
        status = solid.status()
        ok = status.name == "NoError"
        checks.append(Check("manifold_status", ok, None, None, label, f"manifold3d status {status.name}"))
        mesh = to_trimesh(solid)
    else:
        mesh = solid
    checks.append(Check("watertight", bool(mesh.is_watertight), None, None, label,
                        "mesh is watertight" if mesh.is_watertight else "mesh has open edges"))
    checks.append(
        Check(
            "winding",
            bool(mesh.is_winding_consistent),
            None,
            None,
            label,
            "winding is consistent" if mesh.is_winding_consistent else "face winding is inconsistent",
        )
    )
    volume = float(mesh.volume)
    checks.append(Check("volume", volume > 0, volume, 0.0, label, f"volume {volume:.3f} mm^3"))
    bodies = int(mesh.body_count)
    checks.append(Check("one_body", bodies == 1, float(bodies), 1.0, label, f"{bodies} connected bodies"))
    checks.append(_mesh_stl_roundtrip(mesh, stl_bytes(mesh), jaw=jaw))
    return tuple(checks)


#: one triangle of a binary STL (what trimesh reads and writes)
_STL_RECORD = np.dtype([("normals", "<f4", (3,)), ("vertices", "<f4", (3, 3)), ("attributes", "<u2")])


def _mesh_stl_roundtrip(mesh, data: bytes, *, jaw: str = "") -> Check:
    """check_stl_roundtrip(data) for data = the binary STL of mesh, without parsing it into a second mesh
    when data holds exactly mesh's triangles in float32 (and nothing non-finite). trimesh.load would then
    read back one vertex per triangle corner, with mesh's float32 coordinates, and merge equal ones (by
    coordinates only): the same identification as trimesh merging mesh's own float32 vertices, so the
    read-back mesh has the same triangles, vertex labels aside. If that merge joins no two vertices, it is
    mesh itself. Otherwise (or for any other data) trimesh.load decides."""
    import trimesh

    faces = np.asarray(mesh.faces, dtype=np.int64)
    vertices = np.asarray(mesh.vertices, dtype=np.float32)
    n = len(faces)
    exact = (n > 0 and len(data) == 84 + _STL_RECORD.itemsize * n
             and int.from_bytes(data[80:84], "little") == n and bool(np.all(np.isfinite(vertices))))
    if exact:
        written = np.frombuffer(data, dtype=_STL_RECORD, offset=84)["vertices"]
        exact = bool(np.array_equal(written, vertices[faces]))
    if not exact:
        return check_stl_roundtrip(data, jaw=jaw)
    merged = trimesh.Trimesh(vertices=vertices, faces=faces, process=True)
    used = np.zeros(len(vertices), dtype=bool)
    used[faces] = True
    same = len(merged.vertices) == int(np.count_nonzero(used))
    return _stl_check(bool(mesh.is_watertight) if same else bool(merged.is_watertight), n, jaw)


def _stl_check(ok: bool, faces: int, jaw: str) -> Check:
    return Check("stl_roundtrip", ok, float(faces), None, {"jaw": jaw} if jaw else {},
                 f"STL read back: {faces} triangles, " + ("watertight" if ok else "NOT watertight"))


def check_stl_roundtrip(data: bytes, *, jaw: str = "") -> Check:
    """Binary STL bytes read back with trimesh.load (which merges vertices) must be watertight."""
    import io

    import trimesh

    mesh = trimesh.load(io.BytesIO(data), file_type="stl")
    return _stl_check(bool(mesh.is_watertight), len(mesh.faces), jaw)


def check_stl_file(path, *, jaw: str = "") -> Check:
    """As check_stl_roundtrip, for an STL file on disk."""
    with open(path, "rb") as handle:
        return check_stl_roundtrip(handle.read(), jaw=jaw)


# ------------------------------------------------------------------------------------------------- 3D
def check_clearance_3d(solid, mesh_planar, traj, side: str, thetas, clearance: float, *, teeth=(), spec=None,
                       tol: float = TOL, opening: float | None = None, corridor_samples: int = 4,
                       label: str = "", progress=None) -> Check:
    """The jaw body's clearance to the part's 3D mesh, "body_clearance_3d": the smallest of
    `sweep3d.clearance_gaps_3d` (mm, the jaw solid with its teeth removed against the posed mesh
    at thetas (rad) and, with opening (mm), along the approach and release corridors; the
    arguments are its), ok when it is at least clearance - tol (mm).  where: the jaw, the angle
    (degrees) and index of the worst pose, and label."""
    gaps, angles = sweep3d.clearance_gaps_3d(solid, mesh_planar, traj, side, thetas, clearance, teeth=teeth,
                                             spec=spec, opening=opening, corridor_samples=corridor_samples,
                                             progress=progress)
    k = int(np.argmin(gaps))
    limit = float(clearance) - tol
    ok = at_least(float(gaps[k]), limit)             # a gap equal to the limit but for rounding passes
    theta_deg = math.degrees(angles[k])
    where = {"jaw": side, "theta_deg": theta_deg, "pose_index": k, "n_poses": len(gaps)}
    if label:
        where["label"] = label
    msg = (f"{side} jaw (3D sweep): minimum clearance {gaps[k]:.4f} mm to the mesh at theta = "
           f"{theta_deg:.2f} deg")
    if not ok:
        msg += f" is below the clearance {clearance} mm: the jaw body comes too close to the part"
    return Check("body_clearance_3d", ok, float(gaps[k]), limit, where, msg)


# ----------------------------------------------------------------------------------------------- all
def check_profile(profile: JawProfile, inputs: JawInputs, *, tol: float = TOL,
                  quick: CheckReport | None = None) -> tuple:
    """All 2D checks of one jaw profile against its inputs (clearance, tips, machinability, stroke).
    quick: this profile's `quick_checks` report (the same inputs and tol), whose checks are taken as they are
    instead of being made again (the pipeline makes them first, to fail fast)."""
    if profile.side != inputs.side:
        raise ValueError(f"profile.side {profile.side!r} does not match inputs.side {inputs.side!r}")
    if quick is None:
        quick = quick_checks(profile, inputs, tol=tol)
    reach, table_gap, wall, *strength = quick.checks
    checks = [
        check_body_clearance(profile, inputs, tol=tol),
        check_material_penetration(profile, inputs, tol=tol),
        *check_tips(inputs, tol=tol, profile=profile),
        reach,
        table_gap,
        wall,
        check_tool_radius(profile, inputs),
        check_stroke(inputs),
        *strength,
    ]
    nose = check_nose(profile, inputs, tol=tol)
    if nose is not None:
        checks.append(nose)
    return tuple(checks)


def quick_checks(profile: JawProfile, inputs: JawInputs, *, tol: float = TOL) -> CheckReport:
    """The cheap 2D checks of one jaw (teeth reach, table gap, wall, tooth strength; tens of ms), which a
    candidate's jaws must pass before their solids and the slow checks are made (issue 15, item 6: failing
    candidates fail fast).  Each is also part of `check_profile`, which takes a report made here by this
    order (teeth reach, table gap, wall, then the strength checks)."""
    return CheckReport.of([check_teeth_reach(profile, inputs, tol=tol), check_table_gap(profile, inputs),
                           check_wall(profile, inputs), *check_tooth_strength(profile, inputs)])


def check_jaw(profile: JawProfile, inputs: JawInputs, solid=None, *, tol: float = TOL,
              label: str | None = None, quick: CheckReport | None = None) -> CheckReport:
    """Every check of one jaw: the profile's, and the mesh checks when its solid is given. Each check's
    where["label"] is label (default "<side> jaw (<style>)"), so merged reports stay readable.  quick: as in
    `check_profile`."""
    label = label or f"{inputs.side} jaw ({profile.style})"
    checks = (list(check_profile(profile, inputs, tol=tol, quick=quick))
              + list(limit_checks(profile, inputs, solid)))
    if solid is not None:
        checks += check_mesh(solid, jaw=f"{inputs.side}/{profile.style}")
    return CheckReport.of(dataclasses.replace(c, where={**(c.where or {}), "label": label}) for c in checks)


def run_checks(profile: JawProfile, solid, inputs: JawInputs, *, label: str | None = None,
               tol: float = TOL, quick: CheckReport | None = None) -> CheckReport:
    """check_jaw with the pipeline's argument order (profile, solid, inputs)."""
    return check_jaw(profile, inputs, solid, tol=tol, label=label, quick=quick)


def merge_reports(reports) -> CheckReport:
    """One CheckReport holding the checks of several, in order."""
    return CheckReport.of(c for r in reports for c in r.checks)


def report_json(report: CheckReport) -> str:
    """checks.json text: report.to_dict() as indented JSON (stable key order, no NaN)."""
    import json

    return json.dumps(report.to_dict(), indent=2, allow_nan=False) + "\n"
