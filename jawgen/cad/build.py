"""From a tip design to checked jaw files: sweeps → profiles → solids → checks → export (issue 4).

`jaw_inputs(design)` builds, for each jaw, the certified swept region of the part relative to that jaw (approach,
rotation, release; `grasp.sweep`), dense sampled poses for the checks, and the tips in the jaw frame.
`build_and_check(design, folder, styles)` makes the profiles and solids of each style, runs every check, and writes the
files only if all checks pass (a failed check leaves no jaw files).  Every exported file is in millimetres, in its jaw's
frame (z = 0 the table, y = 0 the part's mid-plane, x = 0 where the jaw's first tip touches the part at θ = 0); the
assembly file is in the right jaw's frame.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import shapely

import shapely.affinity

from ..grasp.sweep import Translation, swept_region
from ..mechanics.radius import pivot_index
from . import profiles as _profiles_mod

__all__ = ["jaw_inputs", "Built", "build_and_check", "convex_pieces", "SWEEP_TOL"]

#: certified sweep error (mm): 1 µm
SWEEP_TOL = 1e-3


def _opening(design) -> float:
    """How far each jaw opens (mm) for the approach and the release: half the stroke, or the part's width."""
    g, grip = design.part.geometry, design.part.gripper
    return grip.stroke / 2 if grip.stroke else float(np.ptp(g.vertices[:, 0]))


def jaw_inputs(design, *, tol: float = SWEEP_TOL, pose_step: float = np.radians(0.1)) -> dict:
    """{side: JawInputs} for the design's best tips (canonical frame, mm)."""
    from .profiles import JawInputs, Tip

    t = design.best
    traj = t.traj
    g = design.part.geometry
    td = traj.theta_d
    opening = _opening(design)
    th = np.linspace(0.0, td, max(int(np.ceil(td / pose_step)), 2) + 1)
    sep = traj.left_in_right(th)
    out = {}
    for side, names in (("right", ("A", "B")), ("left", ("A_prime", "B_prime"))):
        sgn = -1.0 if side == "right" else 1.0           # the part is at −x of the open right jaw, +x of the left
        segs = traj.motion_segments(side)
        X0 = float(traj.offset(side, [0.0])[0])
        Xd = float(traj.offset(side, [td])[0])
        piv0 = g.vertices[pivot_index(g.vertices, [0.0])[0]]
        pivd = g.vertices[pivot_index(g.vertices, [td * (1 - 1e-12)])[0]]
        trans = [Translation(0.0, piv0, X0 + sgn * opening, X0),              # approach
                 Translation(td * (1 - 1e-12), pivd, Xd, Xd + sgn * opening)]  # release
        region = swept_region(g.vertices, segs, trans, tol=tol)
        V = traj.part_vertices(side, th)
        poses = tuple((float(a), shapely.Polygon(v)) for a, v in zip(th, V))
        tips = []
        for name in names:
            c = t.contacts[name]
            contact_jaw = np.asarray(c["point"]) + np.array([Xd, 0.0])
            tips.append(Tip(name, t.centres[name], t.tip_radius, contact_jaw,
                            0.0 if name in ("A", "A_prime") else td))
        travel = opening + abs(float(sep[0] - sep[-1])) / 2
        out[side] = JawInputs(side, tuple(tips), region.polygon, poses, td, g.thickness, travel,
                              design.part.gripper)
        object.__setattr__(out[side], "certified_error", region.certified_error)
    return out


@dataclass
class Built:
    """Result of `build_and_check`: files written (names), the CheckReport, failure messages, profiles
    {(side, style): JawProfile}, inputs {side: JawInputs}."""

    files: list = field(default_factory=list)
    checks: object = None
    failures: list = field(default_factory=list)
    profiles: dict = field(default_factory=dict)
    inputs: dict = field(default_factory=dict)
    solids: dict = field(default_factory=dict)
    bands: dict = field(default_factory=dict)   # {(side, style): [(y0, y1, material)]} of jaws cut from a 3D sweep
    notes: list = field(default_factory=list)   # things a user should know that are no failure (STEP skipped)
    mesh_planar: tuple | None = None            # (V, F) the 3D jaws were cut for (sweep="3d"; design.json keeps it)


def jaw_gap_need(design) -> float:
    """The smallest gap (mm) the two jaws keep at θd: half the search's JAW_GAP, at most the part clearance."""
    return min(_profiles_mod.JAW_GAP / 2, design.part.gripper.clearance)


def trimmed_pair(design, right, left) -> tuple:
    """(right, left, gap, need): the two JawProfiles of one style, each trimmed clear of the other by
    `profiles.trim_clear_of` (both from the untrimmed pair, teeth kept) when they come closer than need =
    `jaw_gap_need` at θd (issue 15, item 2), and their gap (mm) at θd after that.  ValueError when a trim cuts a
    jaw's mount off."""
    aff, trim = shapely.affinity, _profiles_mod.trim_clear_of
    traj = design.best.traj
    shift = float(traj.left_in_right([traj.theta_d * (1 - 1e-12)])[0])
    need = jaw_gap_need(design)
    gap = float(right.material.distance(aff.translate(left.material, xoff=shift)))
    if gap < need:
        right, left = (trim(right, aff.translate(left.material, xoff=shift), need),
                       trim(left, aff.translate(right.material, xoff=-shift), need))
        gap = float(right.material.distance(aff.translate(left.material, xoff=shift)))
    return right, left, gap, need


def swept_jaw_3d(design, side: str, prof, inputs_side, mesh_planar, prisms=None, bands_out=None) -> tuple:
    """(solid, sweep, prisms): the swept jaw of `side` cut from the 3D sweep of `mesh_planar` ((V (n, 3) mm, F),
    the part in its planar frame: `sweep3d.planar_mesh`), with the web of `prof`'s carried teeth (issue 15).
    prof: that jaw's swept JawProfile; prisms: `sweep3d.mesh_prisms` of the mesh (made here when None, returned
    for the other jaw); bands_out: a list that receives the jaw's (y0, y1, material) bands.  The one route of
    `build_and_check` and `jawgen check`'s rebuild (docs/sweep3d.md)."""
    from . import solids, sweep3d

    traj = design.best.traj
    if prisms is None:
        prisms = sweep3d.mesh_prisms(*sweep3d.canonical_mesh(mesh_planar, traj.geometry))
    sw = sweep3d.sweep3d(mesh_planar, traj, side, SWEEP_TOL, opening=_opening(design), pieces=prisms)
    solid = sweep3d.swept3d_jaw(prof, sw, inputs_side, "swept", bands_out=bands_out)
    if prof.carried:  # teeth the sweep cuts off: their islands and the web, as in 2D
        solid = solids.with_web(solid, prof)
    return solid, sw, prisms


def build_and_check(design, folder, styles=("tips", "swept"), sweep: str = "2d", fail_fast: bool = False,
                    progress=None) -> Built:
    """Build the jaws of `design` in each style, check them, and write them into `folder` if every check passes.

    The profiles come first, then the jaw-to-jaw gap (2D only), then the solids and every jaw's checks.  With
    fail_fast, a profile that cannot be built, a failed jaw gap or a failed cheap 2D check (`checks.quick_checks`)
    ends the build there (checks.json then holds the checks made so far): the pipeline tries its ranked
    alternatives that way and rebuilds in full for its report.
    progress: optional `progress(done, total, label)`, called as the 3D-sweep jaws (sweep="3d") are built and
    checked (units: a sweep, a jaw, a pose of the 3D clearance check)."""
    from .. import checks as chk
    from . import export, profiles, solids, step

    folder = Path(folder)
    inputs = jaw_inputs(design)
    built = Built(inputs=inputs)
    reports = {}                                          # (side, style) -> [CheckReport]
    for style in styles:
        make = profiles.tips_profile if style == "tips" else profiles.swept_profile
        for side in ("right", "left"):
            try:
                built.profiles[(side, style)] = make(inputs[side])
                reports[(side, style)] = []
            except ValueError as exc:  # the profile cannot be built (e.g. the sweep cuts a tooth's neck)
                reports[(side, style)] = [chk.CheckReport.of([chk.Check(
                    "profile", False, None, None, {"label": f"{side} jaw ({style})"}, str(exc))])]
    traj = design.best.traj
    gaps = []
    for style in styles:
        right, left = built.profiles.get(("right", style)), built.profiles.get(("left", style))
        if right is None or left is None:
            continue
        try:
            right, left, gap, need = trimmed_pair(design, right, left)
            built.profiles[("right", style)], built.profiles[("left", style)] = right, left
        except ValueError as exc:
            reports[("right", style)].append(chk.CheckReport.of([chk.Check(
                "profile", False, None, None, {"label": f"both jaws ({style})"}, str(exc))]))
            gap, need = 0.0, jaw_gap_need(design)
        gaps.append(chk.CheckReport.of([chk.Check(
            "jaw_gap", chk.at_least(gap, need), gap, need, {"label": f"both jaws ({style})", "angle_deg": float(
                np.degrees(traj.theta_d))},
            f"the two {style} jaws are {gap:.4g} mm apart at θd (need >= {need:.3g} mm)"
            + ("" if chk.at_least(gap, need) else
               ": they would collide; choose other tips or a smaller part clearance"))]))
    early_fail = any(not r.ok for rs in reports.values() for r in rs) or any(not r.ok for r in gaps)
    if fail_fast and not early_fail:
        # the cheap 2D checks next: a candidate failing one is rejected before its meshes and slow checks
        for (side, style), prof in built.profiles.items():
            quick = chk.quick_checks(prof, inputs[side])
            if not quick.ok:
                reports[(side, style)].append(chk.CheckReport.of(
                    dataclasses.replace(c, where={**(c.where or {}), "label": f"{side} jaw ({style})"})
                    for c in quick.failed()))
                early_fail = True
    n3d = sum(sweep == "3d" and style == "swept" and (side, style) in built.profiles
              for style in styles for side in ("right", "left"))
    step3d = _Steps(progress, n3d * (2 + _POSES_3D + 2 * _CORRIDOR_3D))
    prisms3d = None                                       # the prism cover of the mesh: one for both 3D jaws
    if not (fail_fast and early_fail):
        for style in styles:
            for side in ("right", "left"):
                prof = built.profiles.get((side, style))
                if prof is None:
                    continue
                if sweep == "3d" and style == "swept":
                    # the jaw follows the part's real 3D sweep (thinner places get more material), checked in 3D
                    from . import sweep3d

                    mesh, op = sweep3d.planar_mesh(design.part), _opening(design)
                    built.mesh_planar = mesh
                    bands = built.bands[(side, style)] = []
                    solid, _, prisms3d = swept_jaw_3d(design, side, prof, inputs[side], mesh, prisms3d, bands)
                    step3d(f"{side} jaw: 3D sweep")
                    step3d(f"{side} jaw: cut from the 3D sweep")
                    extra = [sweep3d.check_clearance_3d(
                        solid, mesh, traj, side, np.linspace(0, traj.theta_d, _POSES_3D),
                        inputs[side].spec.clearance, teeth=prof.teeth, spec=inputs[side].spec, opening=op,
                        corridor_samples=_CORRIDOR_3D, label=f"{side} jaw (swept, 3d)",
                        progress=lambda: step3d(f"{side} jaw: 3D clearance"))]
                else:
                    solid, extra = solids.jaw_solid(prof, inputs[side]), []
                built.solids[(side, style)] = solid
                reports[(side, style)].append(chk.run_checks(prof, solid, inputs[side],
                                                             label=f"{side} jaw ({style})"))
                if extra:
                    reports[(side, style)].append(chk.CheckReport.of(extra))
    # the order of checks.json: by style, right before left, then the gaps
    reports = [r for style in styles for side in ("right", "left") for r in reports[(side, style)]] + gaps
    built.checks = chk.merge_reports(reports)
    (folder / "checks.json").write_text(chk.report_json(built.checks), encoding="utf-8")
    built.files.append("checks.json")
    if not built.checks.ok:
        # each line names its jaw and style: the two styles' stroke (or wall) checks read alike otherwise
        built.failures = [f"{c.name} ({(c.where or {}).get('label', 'both jaws')}): {c.message}"
                          for c in built.checks.checks if not c.ok]
        return built
    mirrored = design.part.geometry.mirrored
    with_step = step.available()
    if not with_step:
        built.notes.append(step.SKIPPED)
    for (side, style), prof in sorted(built.profiles.items()):
        out_side = {"right": "left", "left": "right"}[side] if mirrored else side
        solid = built.solids[(side, style)]
        bands = built.bands.get((side, style))
        if mirrored:
            solid = solids.mirror_x(solid)
            prof = profiles.mirror_profile(prof)
            if bands is not None:
                bands = [(y0, y1, profiles.mirror_x(m)) for y0, y1, m in bands]
        base = f"jaw_{out_side}_{style}"
        export.write_stl(folder / f"{base}.stl", solid)
        export.write_3mf(folder / f"{base}.3mf", {base: solid})
        layers = export.dxf_layers(prof, design.part.gripper.interface)
        export.write_dxf(folder / f"{base}.dxf", prof, layers=layers)
        built.files += [f"{base}.stl", f"{base}.3mf", f"{base}.dxf"]
        if with_step:  # exact geometry from the same profile (and bands, and web) as the DXF and the STL
            try:
                step.write_step(folder / f"{base}.step", step.jaw_features(prof, bands),
                                fit_tol=inputs[side].certified_error)
                built.files.append(f"{base}.step")
            except RuntimeError as exc:  # the STEP kernel's own failure (an invalid solid): the other files stand
                (folder / f"{base}.step").unlink(missing_ok=True)
                built.notes.append(f"{base}.step not written: {exc}")
    export.write_assembly_styles(folder / "assembly.glb", {
        style: ((built.solids[("right", style)], inputs["right"]), (built.solids[("left", style)], inputs["left"]))
        for style in styles}, mirrored=mirrored)
    built.files.append("assembly.glb")
    return built


#: poses of the 3D clearance check over [0, θd], and along each of the approach and release corridors
_POSES_3D, _CORRIDOR_3D = 61, 4


class _Steps:
    """Counts the units of work of the 3D jaws for a `progress(done, total, label)` callback (or none)."""

    def __init__(self, progress, total: int):
        self.progress, self.total, self.done = progress, total, 0

    def __call__(self, label: str) -> None:
        self.done += 1
        if self.progress is not None:
            self.progress(min(self.done, self.total), self.total, label)


def convex_pieces(folder: Path, *, keep: dict | None = None, mirrored: bool = False, simplify: float = 3e-3,
                  min_area: float = 1e-4) -> dict:
    """Convex pieces of the swept jaws (jaw frames, mm) for `--simulate-with jaws`, from the DXF profiles.

    Returns {"right": [(k, 2) arrays], "left": [...]} for the canonical (solved) jaws: for a mirrored part the files'
    sides are swapped and x is negated back.  keep: optional {side: shapely geometry} in the canonical jaw frame; only
    the material inside it is kept (the part can touch nothing else).  The profile is simplified by `simplify` mm (the
    swept cut is densely sampled; MuJoCo needs few, well-shaped pieces) and decomposed into convex pieces by merging
    the triangles of a constrained triangulation while their union stays convex; slivers below min_area mm² are
    dropped (MuJoCo rejects meshes of tiny volume).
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
        # the outer boundary is the largest ring, the rings inside it are its holes, the others separate pieces
        # (teeth the sweep cuts off, carried by the web beside the slab)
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


def _convex_decomposition(poly, rel_tol: float = 1e-6) -> list:
    """Convex polygons covering `poly`: its constrained triangulation, neighbours merged greedily while convex."""
    tri = shapely.constrained_delaunay_triangles(poly)
    pieces = [t for t in getattr(tri, "geoms", [tri]) if t.area > 1e-12]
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
