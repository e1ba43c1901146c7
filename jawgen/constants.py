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

    # ---- the report (report.py) ----------------------------------------------------------------------------
    #: relative to the part's diameter: outlines in the grasp pictures are simplified by this (below a pixel)
    draw_simplify_rel: float = 2e-4


#: the tolerances jawgen runs with
tol = Tolerances()


def just_before(theta_d: float) -> float:
    """The angle (rad) just before the target θd at which the last approach pose is taken: θd (1 - ε) with
    ε = tol.before_target_rel (see there)."""
    return theta_d * (1 - tol.before_target_rel)
