"""jawgen's numerical tolerances in one documented, frozen object (the model: trimesh/constants.py `tol`).

Every field is named for what it bounds, carries its unit in its name or comment, and says why it has its
value. Use them as `from .constants import tol` and `tol.part_snap_rel * span`; a module that names a
tolerance of its own (solids.SIMPLIFY_TOL, ...) takes its value from here, so one value has one home.  Bottom
layer: imports nothing from jawgen.

Changing a value changes designs: regenerate and review the golden dump (`python -m tests.golden`).
"""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Tolerances", "tol", "just_before"]


@dataclass(frozen=True)
class Tolerances:
    """The tolerances of the pipeline, layer by layer.  Lengths in mm, angles in rad unless the name says
    otherwise; `_rel` fields are fractions of a length scale the code names (the part's span, its
    diameter)."""

    # ---- the part model (part.py) --------------------------------------------------------------------------
    #: mm, smallest extent an outline may have: 1 nm of part is a units mistake, not a part
    outline_min_extent: float = 1e-6
    #: relative to the outline's span: points this close are one point, a vertex this close to the table lies
    #: on it (float64 noise of a file's coordinates is ~1e-16, a real feature is far above 1e-9)
    part_snap_rel: float = 1e-9
    #: relative to the span squared: an outline (or a COM's distance to an edge, times the edge) with less
    #: area than this is degenerate (collinear points, a COM on the boundary)
    part_area_rel: float = 1e-12

    # ---- meshes (mesh.py) ----------------------------------------------------------------------------------
    #: relative to the mesh's bounding-box diagonal: coplanarity, collinearity and strict insideness of the
    #: hull. Float32 STL coordinates carry ~1e-7 relative noise; real features of a part are far above 1e-6.
    mesh_hull_rel: float = 1e-6
    #: relative to the part's size (at least 1 mm): a mesh whose XZ hull is this far (Hausdorff) from the
    #: part's outline is not that part's mesh (`cad.sweep3d.canonical_mesh`)
    mesh_outline_match_rel: float = 1e-4
    #: mm, largest distance of a STEP tessellation's chord (and facet) from the exact surface: 10 µm, below
    #: the tolerance of a machined part; a 16 mm boss gets 63 segments, the shipped STL's 64
    step_chordal: float = 1e-2
    #: rad, largest angle between neighbouring facets' normals in a STEP tessellation (loose: the chordal
    #: governs)
    step_angular: float = 0.5
    #: mm, a STEP tessellation's nodes this close are one vertex (BRepMesh places shared-edge nodes
    #: identically, so any grid far below the chordal tolerance merges exactly them)
    step_node_merge: float = 1e-9

    # ---- the motion (grasp, cad) ---------------------------------------------------------------------------
    #: relative: the last pose of a sweep is taken at θd (1 - this), just before the target, so that the pivot
    #: and contacts are those of the approach and not of the landing that may happen exactly at θd (a few
    #: float64 steps above the rounding of θd itself)
    before_target_rel: float = 1e-12
    #: rad, smooth pieces of a jaw's motion shorter than this are dropped, and a piece's offset X(θ) is
    #: evaluated this far inside its ends (a pivot break jumps X: `grasp.trajectory.PIECE_EPS`)
    motion_piece: float = 1e-12
    #: mm, the certified error of the swept regions the jaws are cut from, 2D and 3D
    #: (`grasp.motion.SWEEP_TOL`; also the STEP splines' default fit,
    #: `cad.step.FIT_TOL`): 1 µm, the jaw checks' tolerance
    sweep_certified: float = 1e-3
    #: mm, Clipper2 inside manifold3d rounds coordinates to a 1e-8 grid (measured: <= 3.7e-9 mm per vertex);
    #: a swept region's dilation adds this so that the rounding never undercuts it (`grasp.sweep`)
    sweep_grid_allowance: float = 2e-8
    #: mm, half-width of the diamond that replaces a degenerate (collinear) piece of
    #: a sweep, so Clipper keeps it
    sweep_degenerate_half_width: float = 4e-8
    #: mm, how far outside a cover pose a piece point may be and still count as inside (rounding of boundary
    #: points): well below `sweep_grid_allowance`, which therefore still covers Clipper's rounding plus this
    sweep_cover_slack: float = 1e-9

    # ---- the search (grasp) --------------------------------------------------------------------------------
    #: mm, the certified error of the region of earlier poses the fixturing tips are tested against
    #: (`grasp.accessibility.ACCESS_SWEEP_TOL`)
    access_sweep_certified: float = 1e-3
    #: mm, the smallest gap between a fixturing tip and any pose before θd − angle_tol for it to count as
    #: accessible: above the jaw checks' `jaw_check` (`grasp.accessibility.ACCESS_MIN_GAP`)
    access_min_gap: float = 2e-3
    #: relative to the part's size: the search's access gap is at least this (a first touch the physics can
    #: resolve, not a numerical one)
    access_min_gap_rel: float = 5e-4
    #: dimensionless: two scores (or a score and the branch and bound's limit) this close are tied; the
    #: ranking compares scores rounded to 9 decimals
    score_tie: float = 1e-9

    # ---- the mechanics (mechanics/) -----------------------------------------------------------------------
    #: relative to the part's size: lengths (mm) and rates (mm/rad) of the mechanics this close are equal —
    #: a tip contact this close to C's vertical sticks, a pivot drift this small lets C stick, a height window
    #: or a feasible interval this narrow is empty, a window bound this close to an edge's vertex is at it
    #: (the contact geometry's float64 noise is ~1e-15 of the size; a real feature is far above 1e-9)
    contact_length_rel: float = 1e-9
    #: relative to the largest magnitude in a force balance's solution: a magnitude above −this counts as
    #: >= 0, and one above this as > 0 where a tip must push (float64 rounding of the 3×3 solves is ~1e-15)
    force_sign_rel: float = 1e-12
    #: relative to the product of a 3×3 system's column norms (or of a normal-equation matrix's diagonal): a
    #: determinant below this makes the force balance singular (no unique magnitudes)
    singular_rel: float = 1e-12
    #: rad: the θ grid samples this far either side of every landing, so both pivots' contacts are checked
    landing_side: float = 1e-7
    #: relative: with no angle tolerance the θ grid ends at θd (1 − this), just before the target
    grid_end_rel: float = 1e-9
    #: rad: a target this far beyond the next stable orientation θn still counts as reachable (θn's rounding)
    target_slack: float = 1e-12
    #: degrees: a target_angle this far beyond θn is θn (a print of θn to 6 decimals, such as `jawgen poses
    #: --json`'s angle_deg, rounds it up by up to 5e-7°; 90.001° next to θn = 90° stays beyond it)
    target_snap_deg: float = 1e-6
    #: relative to the tip radius: a disc tip's contact on an edge wins over the arc round the edge's end
    #: vertex when their centres differ by less than this (the two meet there)
    disc_tie_rel: float = 1e-12
    #: relative to the cube of the wrench tetrahedron's longest edge: four contact wrenches spanning less
    #: volume than this lie in one plane (no form closure, margin 0)
    closure_flat_rel: float = 1e-9

    # ---- jaw solids and profiles (cad) ---------------------------------------------------------------------
    #: mm, manifold3d simplification of a jaw solid built with booleans: far below every check's tolerance
    solid_simplify: float = 1e-4
    #: mm, the 2D sweep's conservative simplification before the jaw profile is cut (dilate by 2x, simplify by
    #: 1x)
    profile_sweep_simplify: float = 1e-4
    #: mm, consecutive profile vertices closer than this are merged before a jaw's direct mesh is built: a
    #: binary STL stores float32, which would merge them and break watertightness
    profile_vertex_merge: float = 1e-5
    #: mm (Hausdorff), slab sections of a 3D part (and neighbouring prisms) this close are one prism with the
    #: hull of both in the 3D sweep: a hundred times the profile's merge, since it only coarsens a
    #: conservative cover
    slab_section_merge: float = 1e-3
    #: mm, largest chord sagitta of a mount hole's circle (`cad.solids.CHORD_TOL`)
    hole_chord: float = 1e-3
    #: relative to max(1 mm, r): a profile vertex this close to a tooth circle lies on it
    #: (`cad.profiles.ON_CIRCLE_TOL`: buffers keep disc vertices exact)
    on_circle_rel: float = 1e-7
    #: mm, how far (beyond the buffer chords) the machinable air may exceed the clearance along the sweep's
    #: flat and gently curved stretches, so their vertices get no tool-radius bumps (`cad.profiles.AIR_EPS`)
    air_excess: float = 1e-4
    #: mm, a STEP profile's line segment shorter than this that doubles back (a spike of no area) loses the
    #: vertex at its tip (`cad.step.SPIKE_EDGE`)
    step_spike_edge: float = 1e-4
    #: mm, overlap added at both ends of every extruded prism of the 3D sweep so neighbouring slabs overlap
    #: instead of touching on a shared plane (`cad.sweep3d.Y_OVERLAP`)
    slab_y_overlap: float = 1e-5
    #: mm, added to every dilation of the 3D sweep for the rounding of the posed points and of the hulls
    sweep3d_allowance: float = 1e-7
    #: mm, bands along Y of a 3D jaw thinner than this are merged with their neighbour
    band_min: float = 1e-6
    #: mm, slack of the 3D jaw's containment, fin and equal-band tests: leftovers thinner than twice this are
    #: numerical noise (kept apart, they would make slivers float32 STL coordinates cannot represent)
    band_contain_slack: float = 1e-5

    # ---- the jaw checks (checks.py) ------------------------------------------------------------------------
    #: mm, numerical tolerance of contact and clearance (`checks.TOL`; the search's tip penetration screen):
    #: the profile's circles are polygons with a chord sagitta of 1.2e-3 r, the sweep is simplified by 1e-4 mm
    jaw_check: float = 1e-3
    #: mm, material the tool-radius check lets the uncut air leave (`checks.TOOL_DEPTH_TOL`)
    tool_depth: float = 5e-3
    #: mm (area per mm of perimeter), the tool-radius check's area allowance beyond twice the buffer chords'
    #: sagitta (`checks.TOOL_AREA_TOL`)
    tool_area: float = 1e-4
    #: relative to the larger magnitude (at least 1 mm): a measured value equal to its limit within this
    #: passes (`checks.REL_TOL`, `checks.at_most`): no check fails on its own rounding; the search's screens
    #: and the profiles compare their limits so too
    limit_rel: float = 1e-9
    #: relative to the coordinates' magnitude: rounding slack of the pose-distance bounds (GEOS and numpy err
    #: by ~1e-15; `checks._min_pose_distance`)
    pose_distance_slack_rel: float = 1e-9

    # ---- the report (report.py) ----------------------------------------------------------------------------
    #: relative to the part's diameter: outlines in the grasp pictures are simplified by this (below a pixel)
    draw_simplify_rel: float = 2e-4


#: the tolerances jawgen runs with
tol = Tolerances()


def just_before(theta_d: float) -> float:
    """The angle (rad) just before the target θd at which the last approach pose is taken: θd (1 - ε) with
    ε = tol.before_target_rel (see there)."""
    return theta_d * (1 - tol.before_target_rel)
