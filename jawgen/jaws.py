"""From a tip design to checked jaw files: profiles → jaw gap → solids → checks → export (issue 4).

`build_and_check(design, folder, styles)` makes the profiles and solids of each style (`cad.build`,
`cad.profiles`, `cad.solids`, `cad.sweep3d`), runs every check (`jawgen.checks`), and writes the files only
if all checks pass (a failed check leaves no jaw files).  It sits above both the CAD and the checks: the CAD
builds, the checks judge, this module runs them in order.  Every exported file is in millimetres, in its
jaw's frame (z = 0 the table, y = 0 the part's mid-plane, x = 0 where the jaw's first tip touches the part at
θ = 0); the assembly file is in the right jaw's frame.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import checks as chk
from .cad import export, profiles, solids, step, sweep3d
from .cad.build import jaw_inputs, swept_jaw_3d, trimmed_pair
from .errors import InfeasibleGeometry
from .grasp.motion import jaw_gap_need, jaw_opening

__all__ = ["Built", "build_and_check"]

#: poses of the 3D clearance check over [0, θd], and along each of the approach and release corridors
POSES_3D, CORRIDOR_3D = 61, 4

SIDES = ("right", "left")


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
    # {(side, style): [(y0, y1, material)]} of jaws cut from a 3D sweep
    bands: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)   # things a user should know that are no failure (STEP skipped)
    # (V, F) the 3D jaws were cut for (sweep="3d"; design.json keeps it)
    mesh_planar: tuple | None = None


def build_and_check(design, folder, styles=("tips", "swept"), sweep: str = "2d", fail_fast: bool = False,
                    progress=None) -> Built:
    """Build the jaws of `design` in each style, check them, and write them into
    `folder` if every check passes.

    The profiles come first, then the jaw-to-jaw gap (2D only), then the solids and every jaw's checks.  With
    fail_fast, a profile that cannot be built, a failed jaw gap or a failed cheap 2D check
    (`checks.quick_checks`) ends the build there (checks.json then holds the checks made so far): the
    pipeline tries its ranked alternatives that way and rebuilds in full for its report.
    progress: optional `progress(done, total, label)`, called as the 3D-sweep jaws (sweep="3d") are built and
    checked (units: a sweep, a jaw, a pose of the 3D clearance check)."""
    folder = Path(folder)
    inputs = jaw_inputs(design)
    built = Built(inputs=inputs)
    reports = _build_profiles(built, styles)             # (side, style) -> [CheckReport]
    gaps = _jaw_gaps(design, built, styles, reports)
    early_fail = any(not r.ok for rs in reports.values() for r in rs) or any(not r.ok for r in gaps)
    quick = {}                                           # (side, style) -> its quick checks, made once
    if fail_fast and not early_fail:
        early_fail = _quick_checks(built, reports, quick)
    if not (fail_fast and early_fail):
        _build_and_check_solids(design, built, styles, sweep, reports, progress, quick)
    # the order of checks.json: by style, right before left, then the gaps
    ordered = [r for style in styles for side in SIDES for r in reports[(side, style)]] + gaps
    built.checks = chk.merge_reports(ordered)
    (folder / "checks.json").write_text(chk.report_json(built.checks), encoding="utf-8")
    built.files.append("checks.json")
    if not built.checks.ok:
        # each line names its jaw and style: the two styles' stroke (or wall) checks read alike otherwise
        built.failures = [f"{c.name} ({(c.where or {}).get('label', 'both jaws')}): {c.message}"
                          for c in built.checks.checks if not c.ok]
        return built
    _export(design, built, folder, styles)
    return built


def _failed(name: str, label: str, message: str):
    """A CheckReport of one failed check without a measured value (a profile that cannot be built)."""
    return chk.CheckReport.of([chk.Check(name, False, None, None, {"label": label}, message)])


def _build_profiles(built: Built, styles) -> dict:
    """Each jaw's profile of each style into built.profiles; {(side, style): [CheckReport]}, a failed
    "profile" check where one cannot be built (e.g. the sweep cuts a tooth's neck)."""
    reports = {}
    for style in styles:
        make = profiles.tips_profile if style == "tips" else profiles.swept_profile
        for side in SIDES:
            try:
                built.profiles[(side, style)] = make(built.inputs[side])
                reports[(side, style)] = []
            # the profile cannot be built (e.g. the sweep cuts a tooth's neck)
            except InfeasibleGeometry as exc:
                reports[(side, style)] = [_failed("profile", f"{side} jaw ({style})", str(exc))]
    return reports


def _jaw_gaps(design, built: Built, styles, reports: dict) -> list:
    """The "jaw_gap" CheckReport of each style whose two profiles exist: the pair trimmed clear of each other
    (`cad.build.trimmed_pair`, stored back into built.profiles) and their gap (mm) at θd against
    `grasp.motion.jaw_gap_need`; a trim that cuts a mount off adds a failed "profile" check to the right jaw's
    reports and counts as a zero gap."""
    traj = design.best.traj
    gaps = []
    for style in styles:
        right, left = built.profiles.get(("right", style)), built.profiles.get(("left", style))
        if right is None or left is None:
            continue
        try:
            right, left, gap, need = trimmed_pair(design, right, left)
            built.profiles[("right", style)], built.profiles[("left", style)] = right, left
        except InfeasibleGeometry as exc:  # the trim cuts a jaw's mount off
            reports[("right", style)].append(_failed("profile", f"both jaws ({style})", str(exc)))
            gap, need = 0.0, jaw_gap_need(design.part.gripper)
        ok = chk.at_least(gap, need)
        where = {"label": f"both jaws ({style})", "angle_deg": float(np.degrees(traj.theta_d))}
        message = (f"the two {style} jaws are {gap:.4g} mm apart at θd (need >= {need:.3g} mm)"
                   + ("" if ok else ": they would collide; choose other tips or a smaller part clearance"))
        gaps.append(chk.CheckReport.of([chk.Check("jaw_gap", ok, gap, need, where, message)]))
    return gaps


def _quick_checks(built: Built, reports: dict, made: dict) -> bool:
    """The cheap 2D checks of every profile (`checks.quick_checks`, each report into made[(side, style)]),
    failures appended to its reports: whether one failed (a candidate failing one is rejected before its
    meshes and slow checks)."""
    failed = False
    for (side, style), prof in built.profiles.items():
        quick = made[(side, style)] = chk.quick_checks(prof, built.inputs[side])
        if not quick.ok:
            reports[(side, style)].append(chk.CheckReport.of(
                dataclasses.replace(c, where={**(c.where or {}), "label": f"{side} jaw ({style})"})
                for c in quick.failed()))
            failed = True
    return failed


def _build_and_check_solids(design, built: Built, styles, sweep: str, reports: dict, progress,
                            quick: dict) -> None:
    """Each profile's solid into built.solids and its checks (`checks.run_checks`) into reports: extruded in
    2D, or for the swept style with sweep="3d" cut from the part's 3D sweep (`cad.build.swept_jaw_3d`) and
    checked in 3D too (`checks.check_clearance_3d` at POSES_3D angles and CORRIDOR_3D corridor poses).
    quick: {(side, style): `checks.quick_checks` report} already made (taken instead of made again)."""
    inputs, traj = built.inputs, design.best.traj
    n3d = sum(sweep == "3d" and style == "swept" and (side, style) in built.profiles
              for style in styles for side in SIDES)
    step3d = _Steps(progress, n3d * (2 + POSES_3D + 2 * CORRIDOR_3D))
    prisms3d = None                                       # the prism cover of the mesh: one for both 3D jaws
    for style in styles:
        for side in SIDES:
            prof = built.profiles.get((side, style))
            if prof is None:
                continue
            if sweep == "3d" and style == "swept":
                # the jaw follows the part's real 3D sweep (thinner places get more material), checked in 3D
                mesh, op = sweep3d.planar_mesh(design.part), jaw_opening(design.part)
                built.mesh_planar = mesh
                bands = built.bands[(side, style)] = []
                solid, _, prisms3d = swept_jaw_3d(design, side, prof, inputs[side], mesh, prisms3d, bands)
                step3d(f"{side} jaw: 3D sweep")
                step3d(f"{side} jaw: cut from the 3D sweep")
                extra = [chk.check_clearance_3d(
                    solid, mesh, traj, side, np.linspace(0, traj.theta_d, POSES_3D),
                    inputs[side].spec.clearance, teeth=prof.teeth, spec=inputs[side].spec, opening=op,
                    corridor_samples=CORRIDOR_3D, label=f"{side} jaw (swept, 3d)",
                    progress=lambda side=side: step3d(f"{side} jaw: 3D clearance"))]
            else:
                solid, extra = solids.jaw_solid(prof, inputs[side]), []
            built.solids[(side, style)] = solid
            reports[(side, style)].append(chk.run_checks(prof, solid, inputs[side],
                                                         label=f"{side} jaw ({style})",
                                                         quick=quick.get((side, style))))
            if extra:
                reports[(side, style)].append(chk.CheckReport.of(extra))


def _export(design, built: Built, folder: Path, styles) -> None:
    """Write each jaw (STL, 3MF, DXF, and STEP when OCP is installed) and the assembly into folder, mirrored
    back for a mirrored part (the files' sides swapped); their names into built.files."""
    inputs = built.inputs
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
        mesh = export.as_trimesh(solid)                   # converted once for the STL and the 3MF
        export.write_stl(folder / f"{base}.stl", mesh)
        export.write_3mf(folder / f"{base}.3mf", {base: mesh})
        layers = export.dxf_layers(prof, design.part.gripper.interface)
        export.write_dxf(folder / f"{base}.dxf", prof, layers=layers)
        built.files += [f"{base}.stl", f"{base}.3mf", f"{base}.dxf"]
        if with_step:  # exact geometry from the same profile (and bands, and web) as the DXF and the STL
            try:
                step.write_step(folder / f"{base}.step", step.jaw_features(prof, bands),
                                fit_tol=inputs[side].certified_error)
                built.files.append(f"{base}.step")
            except (InfeasibleGeometry, step.StepWriteError) as exc:
                # the STEP kernel cannot make or write this solid: the other files stand
                (folder / f"{base}.step").unlink(missing_ok=True)
                built.notes.append(f"{base}.step not written: {exc}")
    export.write_assembly_styles(
        folder / "assembly.glb",
        {
            style: (
                (built.solids[("right", style)], inputs["right"]),
                (built.solids[("left", style)], inputs["left"]),
            )
            for style in styles
        },
        mirrored=mirrored,
    )
    built.files.append("assembly.glb")


class _Steps:
    """Counts the units of work of the 3D jaws for a `progress(done, total, label)` callback (or none)."""

    def __init__(self, progress, total: int):
        self.progress, self.total, self.done = progress, total, 0

    def __call__(self, label: str) -> None:
        self.done += 1
        if self.progress is not None:
            self.progress(min(self.done, self.total), self.total, label)
