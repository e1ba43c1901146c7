"""STEP export of the jaws with exact geometry (jawgen issue 18, item 1). Needs OCP: the `[cad]` extra.

A jaw is described by construction primitives (`JawFeatures`), taken from the same `JawProfile` data the DXF
and the STL are made from (no second copy of the jaw construction):

* `Slab`: a region of the XZ plane (shapely polygon, mm, with its exact tooth arcs) extruded along Y over
  [y0, y1]. The 2D jaw is one slab (plus the thickened mount strip when there is one); a jaw cut from the 3D
  sweep is a stack of slabs, one per band along Y (`sweep3d.swept3d_jaw(..., bands_out=...)`).
* `Bore`: a cylinder along Y removed from the slabs (bolt holes, counterbores).

New jaw features plug in as further slabs (material added) or bores (removed). `step_shape` turns the
primitives into one OCP solid: each ring of a slab's polygon becomes a wire of edges, the segments that
follow a tooth circle (the DXF's bulges, `profiles.segment_bulges`) as exact circular arcs, runs of
short, gently turning segments (the sampled sweep envelope) as B-spline curves through their vertices
within `fit_tol` (the sweep's certified error), all other segments as lines; slabs are prisms fused into
one solid, bores exact cylinders cut from it, and coplanar faces merged. `step_bytes` writes it as AP214
in millimetres; the header's time stamp comes from SOURCE_DATE_EPOCH (`jawgen.reproducible.source_date`),
so identical input gives identical bytes.
"""

from __future__ import annotations

import math
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from shapely.geometry import Polygon, box
from shapely.geometry.polygon import orient

from .. import constants, step_mesh
from ..errors import InfeasibleGeometry, JawgenError
from ..reproducible import source_date
from .profiles import JawProfile, segment_bulges, tip_arcs
from .solids import WEB_OVERLAP, web_pieces, web_y_range

__all__ = ["StepWriteError", "Slab", "Bore", "JawFeatures", "jaw_features", "step_shape", "step_bytes",
           "write_step", "available", "STEP_SCHEMA", "FIT_TOL", "SAMPLED_MAX", "SMOOTH_TURN"]

#: the application protocol written: AP214 (automotive design; every CAM package reads it), unit millimetre
STEP_SCHEMA = "AP214IS"
#: mm, default largest distance of a profile vertex from the B-spline fitted through its run: SWEEP_TOL,
#: the sweep's certified error (the pipeline passes the sweep's own certified error)
FIT_TOL = constants.tol.sweep_certified
#: mm, segments at most this long may be a sampled curve; longer ones stay lines
SAMPLED_MAX = 1.0
#: rad, largest turn between consecutive segments inside a sampled run (a sharper vertex is a corner)
SMOOTH_TURN = math.radians(12.0)
#: fewest segments a run needs to become a B-spline (shorter runs stay lines)
MIN_RUN = 4
#: mm, a segment shorter than this is dropped with its first vertex (as
#: solids.MERGE_TOL drops it from the STL)
MIN_EDGE = constants.tol.profile_vertex_merge
#: mm, a line segment shorter than this that doubles back (a spike of no area) loses the vertex at its tip
SPIKE_EDGE = constants.tol.step_spike_edge
#: relative (to max(1 mm, radius)): two arcs' centres and radii this close are one circle
SAME_CIRCLE_REL = constants.tol.step_same_circle_rel
#: mm, a fitted B-spline's ends are at most this far from its run's end vertices
SPLINE_END = constants.tol.step_spline_end


@dataclass(frozen=True, eq=False)
class Slab:
    """Material: polygon (XZ, mm; exterior and interior rings) extruded along Y over y0 < y1 (mm). arcs: the
    profiles.TipArc runs of the exterior that follow a tooth circle exactly (written as circular arcs)."""

    polygon: Polygon
    arcs: tuple
    y0: float
    y1: float


@dataclass(frozen=True, eq=False)
class Bore:
    """A cylinder along Y removed from the material: centre (x, z) mm, radius mm, over y0 < y1 (mm)."""

    centre: tuple
    radius: float
    y0: float
    y1: float


@dataclass(frozen=True, eq=False)
class JawFeatures:
    """A jaw as primitives: the union of `slabs` minus the union of `bores` (jaw frame, mm)."""

    slabs: tuple
    bores: tuple


def jaw_features(profile: JawProfile, bands=None) -> JawFeatures:
    """The primitives of the jaw `solids.jaw_solid(profile)` (bands None) or `sweep3d.swept3d_jaw` (bands: its
    `bands_out`, (y0, y1, shapely material) per band) builds, in the profile's frame (mm).

    The profile (or each band's material) over its Y range; the teeth the sweep cuts off (`profile.carried`)
    over the finger width and the web that carries them (`_web_slabs`); the mount strip over base_width where
    that is wider than the finger; per mount hole the bolt cylinder through everything and the counterbore
    from the -Y face to cbore_depth (the faces of `solids.jaw_solid`)."""
    if not isinstance(profile, JawProfile):
        raise ValueError(f"profile must be a JawProfile, got {type(profile).__name__}")
    half = profile.width / 2
    if bands is None:
        slabs = [Slab(profile.polygon, profile.arcs, -half, half)]
    else:
        slabs = [Slab(poly, tip_arcs(poly, profile.teeth), float(y0), float(y1))
                 for y0, y1, material in bands for poly in getattr(material, "geoms", [material])
                 if isinstance(poly, Polygon) and not poly.is_empty]
    slabs += _web_slabs(profile)
    face = max(profile.width, profile.base_width) / 2  # the -Y face the counterbores are machined from
    if profile.base_width > profile.width:
        slabs.append(Slab(box(*profile.mount), (), -face, face))
    bores = []
    for hole in profile.holes:
        centre = (float(hole.centre[0]), float(hole.centre[1]))
        bores.append(Bore(centre, hole.diameter / 2, -face - 1.0, face + 1.0))
        bores.append(Bore(centre, hole.cbore_diameter / 2, -face - 1.0, -face + hole.cbore_depth))
    return JawFeatures(tuple(slabs), tuple(bores))


def _web_slabs(profile: JawProfile) -> list:
    """Slabs of the teeth a profile carries by a web (issue 15, docs/jaws.md): each island over the
    finger width (its tooth arcs found again), and the web's outline (`solids.web_pieces`) over
    `solids.web_y_range`, reaching WEB_OVERLAP into the finger as `solids.with_web` does, so that the
    STEP holds the STL's material exactly."""
    if not profile.carried:
        return []
    half = profile.width / 2
    out = [Slab(island, tip_arcs(island, profile.teeth), -half, half) for island in profile.carried]
    y0, y1 = web_y_range(profile)
    y0, y1 = (y0, y1 + WEB_OVERLAP) if profile.side == "right" else (y0 - WEB_OVERLAP, y1)
    out += [Slab(piece, (), float(y0), float(y1)) for piece in web_pieces(profile)]
    return out


# ------------------------------------------------------------------------------------------- ring edges
def _arc_circles(ring: np.ndarray, bulges: np.ndarray) -> tuple:
    """(centres (n, 2), radii (n,)) of the circle each segment k (ring[k] -> ring[k+1]) follows by its DXF
    bulge b = tan(angle / 4) (counter-clockwise for b > 0); NaN where b = 0. The centre lies left of the
    chord at c (1 - b²) / (4 b) from its midpoint, the radius is c (1 + b²) / (4 b) (c the chord length)."""
    nxt = np.roll(ring, -1, axis=0)
    chord = nxt - ring
    length = np.hypot(*chord.T)
    with np.errstate(divide="ignore", invalid="ignore"):
        left = np.column_stack([-chord[:, 1], chord[:, 0]]) / length[:, None]
        offset = length * (1 - bulges**2) / (4 * bulges)
        radii = length * (1 + bulges**2) / (4 * np.abs(bulges))
        centres = (ring + nxt) / 2 + left * offset[:, None]
    none = bulges == 0
    centres[none], radii[none] = np.nan, np.nan
    return centres, radii


def _turns(ring: np.ndarray) -> np.ndarray:
    """Turning angle (rad, >= 0) at each vertex of a closed ring (n, 2)."""
    into = ring - np.roll(ring, 1, axis=0)
    out = np.roll(ring, -1, axis=0) - ring
    cross = into[:, 0] * out[:, 1] - into[:, 1] * out[:, 0]
    dot = (into * out).sum(axis=1)
    return np.abs(np.arctan2(cross, dot))


def without_tiny_edges(ring: np.ndarray, bulges: np.ndarray) -> tuple:
    """(ring, bulges) without the segments shorter than MIN_EDGE (mm) and their first vertices:
    the segment before keeps its bulge and ends at the next vertex kept (moved by < MIN_EDGE);
    then without spikes (`_without_spikes`)."""
    length = np.hypot(*(np.roll(ring, -1, axis=0) - ring).T)
    keep = length >= MIN_EDGE
    ring, bulges = ring[keep], bulges[keep]
    return _without_spikes(ring, bulges)


def _without_spikes(ring: np.ndarray, bulges: np.ndarray) -> tuple:
    """(ring, bulges) without the tips of spikes: a line segment k shorter than SPIKE_EDGE followed by a line
    that turns back along it (their directions' dot product < 0) loses vertex k + 1 (segment k then ends where
    k + 1 ended); one that turns back along the line before it loses vertex k. Such a spike has no area (the
    profile is a valid polygon), but OCCT's wire check sees the two lines overlap and calls the face
    self-intersecting: a tooth vertex projected onto its arc just past its neighbour made three of bench part
    rand-008's point-tip jaws invalid solids."""
    while len(ring) > 3:
        seg = np.roll(ring, -1, axis=0) - ring
        length = np.hypot(*seg.T)
        nxt, prev = np.roll(np.arange(len(ring)), -1), np.roll(np.arange(len(ring)), 1)
        short = (length < SPIKE_EDGE) & (bulges == 0)
        ahead = short & (np.einsum("ij,ij->i", seg, seg[nxt]) < 0) & (bulges[nxt] == 0)    # tip: vertex k + 1
        behind = short & (np.einsum("ij,ij->i", seg, seg[prev]) < 0) & (bulges[prev] == 0)  # tip: vertex k
        if ahead.any():
            drop = (int(np.argmax(ahead)) + 1) % len(ring)
        elif behind.any():   # segment k - 1 (a line) then ends where segment k ended
            drop = int(np.argmax(behind))
        else:
            break
        ring, bulges = np.delete(ring, drop, axis=0), np.delete(bulges, drop)
    return ring, bulges


def ring_pieces(ring: np.ndarray, bulges: np.ndarray) -> list:
    """The edges of a closed ring (n, 2) (mm; bulges (n,) per segment) as pieces, in order: ("arc", i, j,
    centre, radius) for a run of segments i..j-1 on one circle (counter-clockwise for b > 0), ("spline", i,
    j) for a sampled run (>= MIN_RUN segments <= SAMPLED_MAX long turning <= SMOOTH_TURN at each inner
    vertex), ("line", i, i + 1) otherwise; indices mod n, vertex j of one piece the first of the next."""
    n = len(ring)
    centres, radii = _arc_circles(ring, bulges)
    length = np.hypot(*(np.roll(ring, -1, axis=0) - ring).T)
    turns = _turns(ring)
    kind = np.where(bulges != 0, 0, np.where(length <= SAMPLED_MAX, 1, 2))  # 0 arc, 1 short line, 2 long line

    def joins(k: int) -> bool:
        """Whether segment k continues the run of segment k - 1 (same circle, or both sampled and smooth)."""
        a, b = (k - 1) % n, k
        if kind[a] != kind[b] or kind[b] == 2:
            return False
        if kind[b] == 0:
            same = SAME_CIRCLE_REL * max(1.0, radii[b])
            return bool(np.hypot(*(centres[a] - centres[b])) <= same and abs(radii[a] - radii[b]) <= same
                        and np.sign(bulges[a]) == np.sign(bulges[b]))
        return bool(turns[b] <= SMOOTH_TURN)

    starts = [k for k in range(n) if not joins(k)]
    if not starts:  # one closed run: split it in two
        starts = [0, n // 2]
    pieces = []
    for s, e in zip(starts, starts[1:] + [starts[0] + n], strict=True):
        count = e - s
        if kind[s] == 0:
            # a run of arcs longer than a half turn is split, so that each arc is defined by three points
            parts = max(1, math.ceil(float(np.sum(4 * np.arctan(np.abs(bulges[[(s + m) % n for m in
                                                                               range(count)]])))) / 3.0))
            bounds = [s + round(count * p / parts) for p in range(parts + 1)]
            pieces += [
                ("arc", a, b, centres[s % n], float(radii[s % n]))
                for a, b in zip(bounds, bounds[1:], strict=False)
                if b > a
            ]
        elif kind[s] == 1 and count >= MIN_RUN:
            pieces.append(("spline", s, e))
        else:
            pieces += [("line", k, k + 1) for k in range(s, e)]
    return pieces


# ------------------------------------------------------------------------------------------- OCP solid
def available() -> bool:
    """Whether OCP (the `[cad]` extra) is installed, without importing it."""
    import importlib.util

    return importlib.util.find_spec("OCP") is not None


#: what `jawgen design` says once when OCP is missing
class StepWriteError(JawgenError, RuntimeError):
    """OCP's STEP writer failed on a solid it was given (transfer, write, or a header jawgen cannot stamp)."""


SKIPPED = "STEP files skipped: they need OCP (pip install -e '.[cad]')"


def _ocp():
    step_mesh.require_ocp("writing STEP files")


def _fitted_spline(points: np.ndarray, fit_tol: float):
    """A Geom_BSplineCurve through points (k, 3) (mm, in a plane y = const) from first to last, within
    fit_tol of the polyline both ways: every point within fit_tol of the curve, and the curve (sampled
    4 times a segment) within fit_tol of the polyline, so the solid stays within fit_tol of the
    profile the checks measured. None when the approximation misses that or fit_tol is None (the
    caller then splits the run or writes lines)."""
    if fit_tol is None:
        return None
    import shapely
    from OCP.collections import Array1_gp_Pnt
    from OCP.GeomAbs import GeomAbs_C2
    from OCP.GeomAPI import GeomAPI_PointsToBSpline, GeomAPI_ProjectPointOnCurve
    from OCP.gp import gp_Pnt

    array = Array1_gp_Pnt(1, len(points))
    for i, p in enumerate(points.tolist(), start=1):
        array.SetValue(i, gp_Pnt(*p))
    try:
        fit = GeomAPI_PointsToBSpline(array, 3, 8, GeomAbs_C2, fit_tol / 4)
    except Exception:  # noqa: BLE001 - OCCT raises Standard_Failure subclasses when it cannot approximate
        return None
    if not fit.IsDone():
        return None
    curve = fit.Curve()
    t0, t1 = curve.FirstParameter(), curve.LastParameter()
    if any(curve.Value(t).Distance(gp_Pnt(*points[k])) > SPLINE_END for t, k in ((t0, 0), (t1, -1))):
        return None
    # the curve's samples first: where a fit misses, it is almost always between the points (measured on the
    # lever: 193 of 252 fits, every one caught here), and this test costs a fraction of the projections
    ts = np.linspace(t0, t1, 4 * (len(points) - 1) + 1)
    polyline = shapely.LineString(points[:, [0, 2]])
    shapely.prepare(polyline)       # dwithin on a prepared line: an indexed distance, half the time
    # every 4th sample (~one a segment) before the others: a fit that misses usually misses there too, and is
    # then refused after a quarter of the evaluations (the same samples and verdict as testing all at once;
    # lever: the 252 fits' sample tests 0.11 -> 0.06 s)
    coarse = np.zeros(len(ts), bool)
    coarse[2::4] = True
    for chosen in (coarse, ~coarse):
        samples = [curve.Value(t) for t in ts[chosen].tolist()]
        if not shapely.dwithin(polyline, shapely.points([(q.X(), q.Z()) for q in samples]), fit_tol).all():
            return None
    for p in points[1:-1].tolist():
        projection = GeomAPI_ProjectPointOnCurve(gp_Pnt(*p), curve)
        if projection.NbPoints() == 0 or projection.LowerDistance() > fit_tol:
            return None
    return curve


def _spline_runs(points: np.ndarray, fit_tol: float, first: int) -> list:
    """[(i, j, curve or None)] covering the run of points (k, 3) with ring indices first..first + k -
    1: one B-spline where `_fitted_spline` succeeds, else the run halved (while each half keeps
    MIN_RUN segments), else lines (curve None)."""
    curve = _fitted_spline(points, fit_tol)
    last = first + len(points) - 1
    if curve is not None:
        return [(first, last, curve)]
    if fit_tol is None or len(points) - 1 < 2 * MIN_RUN:
        return [(first, last, None)]
    mid = (len(points) - 1) // 2
    return (_spline_runs(points[:mid + 1], fit_tol, first)
            + _spline_runs(points[mid:], fit_tol, first + mid))


def _wire(ring: np.ndarray, bulges: np.ndarray, y: float, fit_tol: float):
    """The OCP wire of a closed XZ ring (n, 2) at height y (mm), edges as `ring_pieces` gives them."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeVertex, BRepBuilderAPI_MakeWire
    from OCP.GC import GC_MakeArcOfCircle
    from OCP.gp import gp_Pnt

    ring, bulges = without_tiny_edges(ring, bulges)
    n = len(ring)
    xyz = np.column_stack([ring[:, 0], np.full(n, y), ring[:, 1]])
    vertices = {}

    def vertex(k: int):
        k %= n
        if k not in vertices:
            vertices[k] = BRepBuilderAPI_MakeVertex(gp_Pnt(*xyz[k])).Vertex()
        return vertices[k]

    wire = BRepBuilderAPI_MakeWire()
    for piece in ring_pieces(ring, bulges):
        kind, i, j = piece[:3]
        if kind == "arc":
            centre, radius = piece[3], piece[4]
            a0 = math.atan2(ring[i % n, 1] - centre[1], ring[i % n, 0] - centre[0])
            sweep = float(np.sum(4 * np.arctan(bulges[[k % n for k in range(i, j)]])))
            mid = (
                centre[0] + radius * math.cos(a0 + sweep / 2),
                y,
                centre[1] + radius * math.sin(a0 + sweep / 2),
            )
            curve = GC_MakeArcOfCircle(gp_Pnt(*xyz[i % n]), gp_Pnt(*mid), gp_Pnt(*xyz[j % n])).Value()
            wire.Add(BRepBuilderAPI_MakeEdge(curve, vertex(i), vertex(j)).Edge())
            continue
        runs = (_spline_runs(xyz[[k % n for k in range(i, j + 1)]], fit_tol, i) if kind == "spline"
                else [(i, j, None)])
        for a, b, curve in runs:
            if curve is not None:
                wire.Add(BRepBuilderAPI_MakeEdge(curve, vertex(a), vertex(b)).Edge())
                continue
            for k in range(a, b):  # lines (and runs no B-spline follows within fit_tol)
                wire.Add(BRepBuilderAPI_MakeEdge(vertex(k), vertex(k + 1)).Edge())
    if not wire.IsDone():
        raise InfeasibleGeometry("STEP: a profile ring did not close into a wire (please report this jaw)")
    return wire.Wire()


def _slab_solid(slab: Slab, fit_tol: float):
    """The prism of one slab: its polygon's face at y0 swept by y1 - y0 along +Y."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace
    from OCP.BRepPrimAPI import BRepPrimAPI_MakePrism
    from OCP.gp import gp_Vec

    polygon = orient(slab.polygon, 1.0)  # exterior counter-clockwise in (x, z), interiors clockwise
    exterior = np.asarray(polygon.exterior.coords)[:-1]
    maker = BRepBuilderAPI_MakeFace(
        _wire(exterior, segment_bulges(polygon, slab.arcs), slab.y0, fit_tol), True
    )
    for interior in polygon.interiors:
        ring = np.asarray(interior.coords)[:-1]
        maker.Add(_wire(ring, np.zeros(len(ring)), slab.y0, fit_tol))
    face = maker.Face()
    return _with_plane_pcurves(BRepPrimAPI_MakePrism(face, gp_Vec(0.0, slab.y1 - slab.y0, 0.0)).Shape())


def _with_plane_pcurves(shape):
    """The shape, each edge of its planar faces given its stored p-curve (2D curve in the plane's parameters).

    OCCT stores no p-curves on planes: every later `BRep_Tool::CurveOnSurface` (the cut, the validity check)
    projects the edge's 3D curve onto the plane again. Stored once here they are the same curves those calls
    computed (`BRepLib::BuildPCurveForEdgeOnPlane` stores `CurveOnPlane`'s), so the solid, its validity and
    the STEP bytes do not change; on the lever's four jaws the cut and the check take ~0.05 s less CPU."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepLib import BRepLib
    from OCP.Geom import Geom_Plane
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS

    faces = TopExp_Explorer(shape, TopAbs_FACE)
    while faces.More():
        face = TopoDS.Face(faces.Current())
        if isinstance(BRep_Tool.Surface_s(face), Geom_Plane):
            edges = TopExp_Explorer(face, TopAbs_EDGE)
            while edges.More():
                BRepLib.BuildPCurveForEdgeOnPlane_s(TopoDS.Edge(edges.Current()), face)
                edges.Next()
        faces.Next()
    return shape


def _bore_solid(bore: Bore):
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeCylinder
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt

    axis = gp_Ax2(gp_Pnt(bore.centre[0], bore.y0, bore.centre[1]), gp_Dir(0.0, 1.0, 0.0))
    return BRepPrimAPI_MakeCylinder(axis, bore.radius, bore.y1 - bore.y0).Shape()


def _boolean(kind, arguments: list, tools: list):
    """The fuse or cut (kind: BRepAlgoAPI_Fuse or _Cut) of the argument shapes with the tool shapes."""
    from OCP.collections import List_TopoDS_Shape

    args, tls = List_TopoDS_Shape(), List_TopoDS_Shape()
    for s in arguments:
        args.Append(s)
    for s in tools:
        tls.Append(s)
    op = kind()
    # the arguments and tools are prisms and cylinders made here, never inverted solids: OCCT's test for
    # those (a point classified against each whole solid) is skipped; no history is read (same result)
    op.SetCheckInverted(False)
    op.SetToFillHistory(False)
    op.SetArguments(args)
    op.SetTools(tls)
    op.Build()
    if not op.IsDone():
        raise InfeasibleGeometry("STEP: a boolean of the jaw's features failed (please report this jaw)")
    return op.Shape()


def _solid(features: JawFeatures, fit_tol):
    """(solid or None, number of solids, valid) of the features, B-splines fitted
    within fit_tol (None: lines)."""
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut, BRepAlgoAPI_Fuse
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.ShapeUpgrade import ShapeUpgrade_UnifySameDomain
    from OCP.TopAbs import TopAbs_SOLID
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS

    prisms = [_slab_solid(s, fit_tol) for s in features.slabs]
    shape = prisms[0] if len(prisms) == 1 else _boolean(BRepAlgoAPI_Fuse, prisms[:1], prisms[1:])
    if features.bores:
        shape = _boolean(BRepAlgoAPI_Cut, [shape], [_bore_solid(b) for b in features.bores])
    unify = ShapeUpgrade_UnifySameDomain(shape, True, True, False)
    unify.SetSafeInputMode(False)  # the boolean's result is this function's own: merged in place, not copied
    unify.Build()
    solids = []
    explorer = TopExp_Explorer(unify.Shape(), TopAbs_SOLID)
    while explorer.More():
        solids.append(TopoDS.Solid(explorer.Current()))
        explorer.Next()
    valid = len(solids) == 1 and BRepCheck_Analyzer(solids[0]).IsValid()
    return (solids[0] if valid else None), len(solids), valid


def step_shape(features: JawFeatures, fit_tol: float | None = FIT_TOL):
    """One OCP solid (TopoDS_Solid, mm) of the features: the fused slab prisms minus the bore cylinders,
    coplanar and co-cylindrical faces merged. Sampled runs are B-splines within fit_tol (mm); should that
    solid not pass BRepCheck, or fit_tol be None, they are written as the profile's lines (still exactly the
    DXF's geometry). Raises InfeasibleGeometry when OCCT cannot make one valid solid of them."""
    _ocp()
    if not features.slabs:
        raise InfeasibleGeometry("STEP: the jaw has no material (no slab)")
    for tol in ((fit_tol, None) if fit_tol is not None else (None,)):
        solid, count, valid = _solid(features, tol)
        if valid:
            return solid
    raise InfeasibleGeometry(f"STEP: the jaw's features give {count} solid(s), valid: {valid} (please report "
                             "this jaw)")


def _fixed_header(text: str, name: str) -> str:
    """The STEP text with FILE_NAME's name and time stamp fixed: name, and source_date()
    (SOURCE_DATE_EPOCH or reproducible.FIXED_EPOCH, never the clock); and the PRODUCT named name (OCCT
    appends a counter of the process's writes)."""
    stamp = source_date().strftime("%Y-%m-%dT%H:%M:%S")
    text, found = re.subn(
        r"FILE_NAME\('(?:[^']|'')*','[^']*'", f"FILE_NAME('{name}','{stamp}'", text, count=1
    )
    text, named = re.subn(r"PRODUCT\('[^']*','[^']*'", f"PRODUCT('{name}','{name}'", text, count=1)
    if not (found and named):
        raise StepWriteError("STEP: the writer's output has no FILE_NAME or PRODUCT (an OCP change?)")
    return text


def step_bytes(shape, name: str = "jaw") -> bytes:
    """AP214 STEP text (bytes, millimetres) of an OCP shape; product and file name `name`; deterministic."""
    _ocp()
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.Interface import Interface_Static
    from OCP.STEPControl import STEPControl_AsIs, STEPControl_Writer

    writer = STEPControl_Writer()
    Interface_Static.SetCVal_s("write.step.schema", STEP_SCHEMA)
    Interface_Static.SetCVal_s("write.step.unit", "MM")
    Interface_Static.SetCVal_s("write.step.product.name", name)
    if writer.Transfer(shape, STEPControl_AsIs) != IFSelect_RetDone:
        raise StepWriteError("STEP: OCP could not transfer the jaw solid")
    with tempfile.TemporaryDirectory(prefix="jawgen-step-") as tmp:
        path = Path(tmp) / "jaw.step"
        if writer.Write(str(path)) != IFSelect_RetDone:
            raise StepWriteError("STEP: OCP could not write the file")
        text = path.read_text(encoding="utf-8")
    return _fixed_header(text, name).encode("utf-8")


def write_step(path, features: JawFeatures, *, fit_tol: float = FIT_TOL) -> Path:
    """Write the STEP file of a jaw's features to exactly path (the product named after the file)."""
    path = Path(path)
    path.write_bytes(step_bytes(step_shape(features, fit_tol), path.stem))
    return path

