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

    # ---- shared numerical guards (every layer) ------------------------------------------------------------
    #: the smallest divisor: a norm, a scale or a length a code divides by is taken at least this large, so
    #: that a zero vector divides to 0 instead of NaN (no length of the pipeline is this small; float64's
    #: smallest normal number is 2.2e-308)
    divisor_floor: float = 1e-300
    #: mm: two points, or two lengths computed by different routes, this close are one (a point on a shapely
    #: geometry, a ring inside its polygon, a tooth contact at its neck's root, a requested d_A′ among the
    #: candidates); GEOS and numpy err by ~1e-13 mm on the parts' coordinates (< 1e3 mm)
    coincident: float = 1e-9
    #: relative to the magnitude (at least 1 mm or 1 rad): two lengths or angles this close are one (the
    #: nearest edges of a ring to a point, the final pose among a jaw's poses)
    tie_rel: float = 1e-9
    #: rad: two angles this close are one (a profile segment at an arc's end)
    angle_tie: float = 1e-9
    #: mm, the smallest length scale a relative tolerance is taken of, so that a degenerate (zero-size) mesh
    #: still gets a positive one
    length_scale_floor: float = 1e-9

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

    #: relative to the cube of the mesh's bounding-box diagonal: a mesh enclosing less volume is a sheet, not
    #: a solid (`mesh.load_mesh`)
    mesh_volume_rel: float = 1e-9
    #: mm, the smallest bounding-box diagonal the mesh's hull tolerance is taken of (`mesh.hull_tolerance`)
    mesh_scale_floor: float = 1e-12
    #: the sine of the angle between a facet's normal and −Z below which the rotation that turns it to −Z
    #: has no axis (a half turn about X is used; `mesh`)
    rotation_degenerate: float = 1e-12
    #: absolute, on the entries of RᵀR − I: a pose transform whose 3×3 block is farther from orthogonal is
    #: not rigid (`mesh.posed_mesh`)
    rotation_orthonormal: float = 1e-9

    #: dimensionless: a hull triangle's |normal · seed normal|, or its distance from cos(flatness), below
    #: which `mesh.merge_hull_triangles` recomputes the cosine with numpy's dot (its rounding decides the
    #: merge there, as it always did; elsewhere a few ulps cannot change the test)
    facet_dot_guard: float = 1e-12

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

    #: relative: a sweep's angle steps are sized for the certified error times (1 − this), so that rounding
    #: never pushes a step bound over it (`grasp.sweep`)
    step_bound_margin_rel: float = 1e-12
    #: relative to the outline's largest coordinate: consecutive vertices of a swept outline this close are
    #: a repeated vertex (`grasp.sweep.swept_region` rejects it)
    outline_repeat_rel: float = 1e-12
    #: dimensionless (the sine of the turn, edges' lengths factored out): a swept outline turning clockwise
    #: by less than this at a vertex is still convex (collinear vertices of a hull)
    convex_turn: float = 1e-9
    #: rad: the angle brackets of a tip contact's change are bisected until narrower than this
    #: (`grasp.trajectory`; 4 rounds from the trajectory's 0.02° samples)
    contact_change_width: float = 1e-12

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

    #: mm: a point this close to a convex outline's boundary takes its edge's normal as its outward normal
    #: (`grasp.tolerance`; its distance is not a direction)
    on_boundary: float = 1e-12
    #: relative to the part's size: a tip whose gap to the part at θd is at most this touches it
    #: (`grasp.tolerance`, the landing of a moved tip)
    touch_gap_rel: float = 1e-7
    #: relative to the part's size: the smallest fixturing-box size the tolerance bisection starts from
    #: (when the design's early-touch clearance is smaller)
    box_search_start_rel: float = 1e-4
    #: relative to the part's size: a point tip with no nose is tried at least this high above the table gap
    point_tip_lift_rel: float = 1e-6
    #: mm, GEOS's refinement of a maximum inscribed circle (the tool-radius check's depth, the search's tip
    #: penetration screen): keeps a depth within 2e-4 mm of the truth
    inscribed_circle: float = 1e-4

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

    #: the norm of a wrench tetrahedron's face normal (wrench units squared) below which the face is flat:
    #: the tetrahedron spans no volume and the origin's distance to that face counts as 0
    face_normal_floor: float = 1e-15
    #: relative to the largest coefficient: in the pushing phase's cone tests a coefficient above −this
    #: counts as >= 0, and a strict sum above this as > 0 (`pushing._conic_feasible`, `_positive_dependence`)
    cone_rel: float = 1e-10
    #: relative to the right-hand side's norm (at least 1): a least-squares residual this small makes a basis
    #: of fewer than 3 generators an exact solution (`pushing._conic_feasible`)
    residual_rel: float = 1e-9
    #: relative to the largest singular value: a singular value above this is nonzero (the rank of a circuit
    #: of generators, `pushing._positive_dependence`)
    rank_rel: float = 1e-9
    #: relative to the largest singular value: a singular value below this is zero (a circuit's null space)
    null_rel: float = 1e-12
    #: mm (the tip's lever along the edge, as the slip rate per unit θ̇): a pushing tip's slip this small is
    #: none, the tip sticks (`pushing.push_modes`)
    push_slip: float = 1e-12
    #: mm/mm: a tip's height slope k below this may be exactly zero (`rolling.tip_terms`)
    zero_slope: float = 1e-20
    #: a β_j below this may be zero or an underflow: its roots are not trusted (`rolling.height_windows`)
    underflow_floor: float = 1e-280
    #: the determinant (wrench units cubed) of the holding balance (C and A''s two friction edges) below which
    #: A' and C cannot hold the part (`rolling.holding`)
    holding_det: float = 1e-14
    #: relative to the part's size (or to the magnitude, at least 1 mm): feasible height pieces this close
    #: join into one interval, a rolling height this close below the edge's top is at the top (`toppling`)
    interval_join_rel: float = 1e-12
    #: relative to the part's size: the paper's A' candidates sit this far (and twice as far) above a vertex
    #: when the part has ε = 0, so a tip never sits exactly on a vertex (`toppling.candidate_heights`)
    zero_epsilon_offset_rel: float = 1e-3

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
    #: relative to max(1 mm, the radius): consecutive arcs of a STEP profile whose centres and radii agree
    #: this closely lie on one circle and become one arc edge (`cad.step.ring_pieces`; the arcs' centres come
    #: from their bulges, a few float64 steps apart on the same circle)
    step_same_circle_rel: float = 1e-6
    #: mm, a STEP B-spline's ends must be this close to its run's first and last vertices (OCCT's
    #: interpolation passes through them up to rounding), so neighbouring edges meet
    #: (`cad.step._fitted_spline`)
    step_spline_end: float = 1e-9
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

    #: mm, the web's outline is inset by this (mitred corners) in the solid and the STEP, so its edges cross
    #: a 3D-cut body cleanly instead of leaving vertices 1e-8 mm apart that float32 merges
    #: (`cad.solids.WEB_INSET`)
    web_inset: float = 1e-4
    #: mm², convex pieces of a swept jaw (`--simulate-with jaws`) smaller than this are dropped: MuJoCo
    #: rejects meshes of tiny volume (`cad.build.convex_pieces`)
    sim_piece_min_area: float = 1e-4
    #: mm², triangles of a constrained triangulation with less area than this are slivers, not pieces
    triangle_min_area: float = 1e-12
    #: relative to the union's area: two convex pieces whose union's hull exceeds it by less than this merge
    #: into one convex piece
    convex_merge_rel: float = 1e-6
    #: mm, the cut that removes a lobe detached from a jaw's main piece reaches this far beyond the lobe, so
    #: no sliver of it survives along the cut
    lobe_cut_margin: float = 1e-3
    #: mm, the other jaw's slab cut (`cad.profiles`) reaches this far beyond its dilation
    slab_cut_margin: float = 1e-6
    #: mm, added to the closing's radial error bound so a vertex exactly at the bound (float64 rounding) is
    #: snapped back onto its tooth circle too
    circle_snap_slack: float = 1e-12
    #: mm, added to twice the measured error of the approach's translation sweep when it is dilated
    approach_sweep_allowance: float = 1e-6
    #: relative to the points' magnitude (at least 1 mm): a slab edge point this close to its XZ hull's
    #: chord lies on it (`cad.sweep3d.prism_cover`)
    prism_hull_rel: float = 1e-12
    #: relative: the bisection for the smallest band error of a 3D sweep stops when its bracket is this
    #: narrow (the error is then within 0.1 % of the smallest that fits)
    band_bisection_rel: float = 1e-3
    #: mm, the band bisection's absolute floor of its bracket, and how far above the largest error its upper
    #: end starts
    band_bisection_abs: float = 1e-9
    #: mm, a prism's Y range overlaps a band only when by more than this (ranges that merely touch do not)
    band_overlap_min: float = 1e-12
    #: relative to the stacked bands' volume (plus as many mm³): a 3D jaw's solid whose volume differs from
    #: its bands' profiles by more is a failed union
    stack_volume_rel: float = 1e-6
    #: mm, edge of the cube at a tooth's centre that tests whether the tooth is attached to a 3D jaw's body
    tooth_probe: float = 1e-3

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

    #: mm, the penetration check's excluded disc about a disc tooth reaches this beyond its radius (the
    #: polygon's vertices lie on the circle)
    tooth_disc_margin: float = 1e-6
    #: relative to wall_min²: pieces of an eroded jaw with less area are erosion remnants of features exactly
    #: wall_min thick, not islands (`checks.check_wall`)
    erosion_remnant_rel: float = 1e-6
    #: mm, a tooth neck's section narrower than this is taken as this wide, so the beam's stress stays finite
    #: (such a neck fails the stress check by far)
    neck_width_floor: float = 1e-6

    # ---- re-checking a written folder (folder_check.py, web) ---------------------------------------------
    #: mm, geometry that moved less than this between the rebuilt and the found surface counts as the same
    #: (`folder_check.SAME_GEOMETRY_MM`; `web` compares a jaw file with its copy in the assembly so too)
    folder_same_geometry: float = 1e-4
    #: mm, tolerance of the folder's contact check: a tip's contact point as far from the found surface as
    #: from the rebuilt one (`folder_check.CONTACT_TOL_MM`)
    folder_contact: float = 1e-3
    #: a 3MF's volume and its STL's agree to this fraction: both round the same solid's vertices (the STL
    #: to float32, the 3MF to its decimal text), which moves the volume by ~1e-7 of itself (measured on the
    #: lever: 1.1e-7; `folder_check.SAME_VOLUME_REL`)
    folder_same_volume_rel: float = 1e-5
    #: relative to the rebuilt volume (at least 1 mm³): an STL found in the folder with this volume is the
    #: rebuilt jaw's
    folder_stl_volume_rel: float = 1e-6

    # ---- the report (report.py) ----------------------------------------------------------------------------
    #: relative to the part's diameter: outlines in the grasp pictures are simplified by this (below a pixel)
    draw_simplify_rel: float = 2e-4
    #: rad, a trajectory break and a landing this close are the same event in the grasp pictures
    landing_match: float = 1e-6
    #: relative to θd: the pictures look for what changes at a break this far either side of it (at least
    #: `landing_side`)
    break_probe_rel: float = 1e-6

    # ---- the simulation (sim.py) -------------------------------------------------------------------------
    #: mm, an outline edge rising less than this is horizontal: a tip at a height never crosses it
    #: (`sim.tip_touch_x`)
    horizontal_edge: float = 1e-12


#: the tolerances jawgen runs with
tol = Tolerances()


def just_before(theta_d: float) -> float:
    """The angle (rad) just before the target θd at which the last approach pose is taken: θd (1 - ε) with
    ε = tol.before_target_rel (see there)."""
    return theta_d * (1 - tol.before_target_rel)
