"""From a tip design to the jaws' inputs, profiles and solids (issue 4); `jawgen.jaws` checks and writes them.

`jaw_inputs(design)` builds, for each jaw, the certified swept region of the part
relative to that jaw (approach,
rotation, release: `grasp.motion.jaw_motion`, swept by `grasp.sweep`), dense sampled poses for the checks, and
the tips in the jaw frame.  `trimmed_pair` keeps the two jaws of a style clear of each other at θd,
`swept_jaw_3d` cuts a swept jaw from the part's 3D sweep, `convex_pieces` reads the swept jaws back for the
simulation.  `jawgen.jaws.build_and_check` runs these, every check, and the export.  Every length is in
millimetres, in its jaw's frame (z = 0 the table, y = 0 the part's mid-plane, x = 0 where the jaw's first tip
touches the part at θ = 0).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import shapely
import shapely.affinity

from ..constants import just_before, tol
from ..grasp.motion import SWEEP_TOL, check_angles, jaw_gap_need, jaw_motion, jaw_opening
from ..grasp.sweep import swept_region
from . import solids, sweep3d
from .profiles import JawInputs, Tip, trim_clear_of

__all__ = ["jaw_inputs", "trimmed_pair", "swept_jaw_3d", "convex_pieces", "SWEEP_TOL"]


def jaw_inputs(design, *, tol: float = SWEEP_TOL, pose_step: float = np.radians(0.1)) -> dict:
    """{side: JawInputs} for the design's best tips (canonical frame, mm): each jaw's swept region
    certified to `tol` mm (`grasp.motion.jaw_motion` over `jaw_opening`), the part's poses at
    `check_angles(θd, pose_step)` (pose_step rad), its two tips (A, B or A', B') with their contacts
    at θd, and the travel open -> closed."""
    t = design.best
    traj = t.traj
    g = design.part.geometry
    td = traj.theta_d
    opening = jaw_opening(design.part)
    th = check_angles(td, pose_step)
    sep = traj.left_in_right(th)
    out = {}
    for side, names in (("right", ("A", "B")), ("left", ("A_prime", "B_prime"))):
        segs, trans = jaw_motion(traj, side, opening)   # the rotation, the approach and release corridors
        Xd = float(traj.offset(side, [td])[0])
        region = swept_region(g.vertices, segs, trans, tol=tol)
        # one shapely call for every pose (the same polygons as one Polygon(v) each, ~20x sooner)
        poses = tuple(zip(th.tolist(), shapely.polygons(traj.part_vertices(side, th)), strict=True))
        tips = []
        for name in names:
            c = t.contacts[name]
            contact_jaw = np.asarray(c["point"]) + np.array([Xd, 0.0])
            tips.append(Tip(name, t.centres[name], t.tip_radius, contact_jaw,
                            0.0 if name in ("A", "A_prime") else td))
        travel = opening + abs(float(sep[0] - sep[-1])) / 2
        out[side] = JawInputs(side, tuple(tips), region.polygon, poses, td, g.thickness, travel,
                              design.part.gripper, certified_error=region.certified_error)
    return out


def trimmed_pair(design, right, left) -> tuple:
    """(right, left, gap, need): the two JawProfiles of one style, each trimmed clear of the other by
    `profiles.trim_clear_of` (both from the untrimmed pair, teeth kept) when they come closer than need =
    `grasp.motion.jaw_gap_need` at θd (issue 15, item 2), and their gap (mm) at θd after that.
    InfeasibleGeometry when a trim cuts a jaw's mount off."""
    aff, trim = shapely.affinity, trim_clear_of
    traj = design.best.traj
    shift = float(traj.left_in_right([just_before(traj.theta_d)])[0])
    need = jaw_gap_need(design.part.gripper)
    gap = float(right.material.distance(aff.translate(left.material, xoff=shift)))
    if gap < need:
        right, left = (trim(right, aff.translate(left.material, xoff=shift), need),
                       trim(left, aff.translate(right.material, xoff=-shift), need))
        gap = float(right.material.distance(aff.translate(left.material, xoff=shift)))
    return right, left, gap, need


def swept_jaw_3d(design, side: str, prof, inputs_side, mesh_planar, prisms=None, bands_out=None) -> tuple:
    """(solid, sweep, prisms): the swept jaw of `side` cut from the 3D sweep of
    `mesh_planar` ((V (n, 3) mm, F), the part in its planar frame: `sweep3d.planar_mesh`),
    with the web of `prof`'s carried teeth (issue 15).
    prof: that jaw's swept JawProfile; prisms: `sweep3d.mesh_prisms` of the mesh (made here when None,
    returned for the other jaw); bands_out: a list that receives the jaw's (y0, y1, material) bands.  The one
    route of `jaws.build_and_check` and `jawgen check`'s rebuild (docs/sweep3d.md)."""
    traj = design.best.traj
    if prisms is None:
        prisms = sweep3d.mesh_prisms(*sweep3d.canonical_mesh(mesh_planar, traj.geometry))
    sw = sweep3d.sweep3d(mesh_planar, traj, side, SWEEP_TOL, opening=jaw_opening(design.part),
                         pieces=prisms)
    solid = sweep3d.swept3d_jaw(prof, sw, inputs_side, "swept", bands_out=bands_out)
    if prof.carried:  # teeth the sweep cuts off: their islands and the web, as in 2D
        solid = solids.with_web(solid, prof)
    return solid, sw, prisms


def convex_pieces(folder: Path, *, keep: dict | None = None, mirrored: bool = False, simplify: float = 3e-3,
                  min_area: float = tol.sim_piece_min_area) -> dict:
    """Convex pieces of the swept jaws (jaw frames, mm) for `--simulate-with jaws`, from the DXF profiles.

    Returns {"right": [(k, 2) arrays], "left": [...]} for the canonical (solved) jaws: for a mirrored part
    the files' sides are swapped and x is negated back.  keep: optional {side: shapely geometry} in the
    canonical jaw frame; only the material inside it is kept (the part can touch nothing else).  The profile
    is simplified by `simplify` mm (the swept cut is densely sampled; MuJoCo needs few, well-shaped pieces)
    and decomposed into convex pieces by merging the triangles of a constrained triangulation while their
    union stays convex; slivers below min_area mm² are dropped (MuJoCo rejects meshes of tiny volume).
    """
    import ezdxf
    from shapely.geometry.polygon import orient

    out = {}
    for side in ("right", "left"):
        fside = {"right": "left", "left": "right"}[side] if mirrored else side
        path = Path(folder) / f"jaw_{fside}_swept.dxf"
        if not path.is_file():
            raise ValueError(f"no {path.name} in {folder}: run `jawgen design` with the swept jaws first")
        doc = ezdxf.readfile(path)
        rings = [np.array([p[:2] for p in e.get_points("xy")]) for e in doc.modelspace().query("LWPOLYLINE")
                 if e.dxf.layer == "PROFILE"]
        rings = [r for r in rings if len(r) >= 3]
        if not rings:
            raise ValueError(f"{path.name} has no PROFILE polyline")
        # the outer boundary is the largest ring, the rings inside it are its holes, the others separate
        # pieces (teeth the sweep cuts off, carried by the web beside the slab)
        rings.sort(key=lambda r: -shapely.Polygon(r).area)
        outer = shapely.Polygon(rings[0])
        inside = [r for r in rings[1:] if outer.contains(shapely.Point(r[0]))]
        apart = [shapely.Polygon(r) for r in rings[1:] if not outer.contains(shapely.Point(r[0]))]
        body = shapely.union_all([shapely.Polygon(rings[0], inside).buffer(0), *(p.buffer(0) for p in apart)])
        if mirrored:
            body = shapely.transform(body, lambda xy: xy * np.array([-1.0, 1.0]))
        if keep is not None:
            body = body.intersection(keep[side])
        body = body.simplify(simplify)
        pieces = []
        for poly in getattr(body, "geoms", [body]):
            if poly.geom_type != "Polygon" or poly.area < min_area:
                continue
            for c in _convex_decomposition(orient(poly, 1.0)):
                if c.area >= min_area:
                    pieces.append(np.asarray(orient(c, 1.0).exterior.coords)[:-1])
        out[side] = pieces
    return out


def _convex_decomposition(poly, rel_tol: float = tol.convex_merge_rel) -> list:
    """Convex polygons covering `poly`: its constrained triangulation, neighbours
    merged greedily while convex."""
    tri = shapely.constrained_delaunay_triangles(poly)
    pieces = [t for t in getattr(tri, "geoms", [tri]) if t.area > tol.triangle_min_area]
    merged = True
    while merged:
        merged = False
        pieces.sort(key=lambda p: -p.area)
        tree = shapely.STRtree(pieces)
        used = [False] * len(pieces)
        out = []
        for i, p in enumerate(pieces):
            if used[i]:
                continue
            used[i] = True
            cur = p
            for j in tree.query(cur):
                if used[j]:
                    continue
                u = cur.union(pieces[j])
                if u.geom_type == "Polygon" and u.convex_hull.area - u.area <= rel_tol * u.area:
                    cur = u.convex_hull
                    used[j] = True
                    merged = True
            out.append(cur)
        pieces = out
    return pieces
