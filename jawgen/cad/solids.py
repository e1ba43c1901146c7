"""Jaw solids: a profile extruded along Y plus a mounting base (jawgen issue 4, item 2).

The profile (XZ, mm) is extruded over the part thickness plus a finger margin each side, centred on y = 0. The
mount strip at the top of the profile (above every part pose) carries two counterbored bolt holes along Y: the
jaw is screwed flat against the side face of the gripper's jaw slide (the +Y face of the mount strip), with
socket-head screws entering from the -Y face, whose heads sit in the counterbores. Where the finger is thinner
than ``mount_base_thickness`` the strip is thickened to that width (centred on y = 0), so the counterbore always
leaves at least ``wall_min`` under the screw head.

manifold3d extrudes along +Z; ``rotate([90, 0, 0])`` maps the section's (u, v) to (x, z) with the extrusion
along -Y, then a translation centres it. Circles use segments for a chord sagitta of at most ``CHORD_TOL``.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry.polygon import orient

from jawgen.cad.profiles import JawInputs, JawProfile

#: Largest chord sagitta (mm) of a mount hole circle.
CHORD_TOL = 1e-3


def circle_segments(radius: float, chord_tol: float = CHORD_TOL) -> int:
    """Segments for a circle of radius (mm) whose chords stay within chord_tol of it: a multiple of 4, >= 32."""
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


def _circle(centre, radius: float):
    """The XZ section (shapely Polygon, mm) of `_y_cylinder`: the circle's inscribed polygon with
    `circle_segments(radius)` vertices."""
    n = circle_segments(radius)
    a = 2 * np.pi * np.arange(n) / n
    return shapely.Polygon(np.column_stack([centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a)]))


def _y_cylinder(centre, radius: float, y0: float, y1: float):
    """Cylinder along Y from y0 to y1 through the XZ point centre (mm)."""
    import manifold3d

    cyl = manifold3d.Manifold.cylinder(y1 - y0, radius, radius, circle_segments(radius), False)
    # rotate([90, 0, 0]) sends +Z to -Y: the cylinder spans y in [-(y1 - y0), 0]
    return cyl.rotate([90.0, 0.0, 0.0]).translate([float(centre[0]), y1, float(centre[1])])


#: mm, manifold3d simplification tolerance applied to every jaw solid
SIMPLIFY_TOL = 1e-4


def jaw_solid(profile: JawProfile, inputs: JawInputs):
    """The jaw as a manifold3d.Manifold (mm): profile extruded over thickness + 2 finger_margin centred on
    y = 0, the mount strip thickened to base_width, minus two bolt holes along Y with counterbores on -Y."""
    import manifold3d

    if not isinstance(profile, JawProfile):
        raise ValueError(f"profile must be a JawProfile, got {type(profile).__name__}")
    wb = profile.base_width
    # the bolt holes run along Y through the whole finger: cut them from the profile before extruding (two 3D
    # booleans fewer a jaw); only a base strip wider than the finger needs them cut in 3D as well
    bolts = [_circle(hole.centre, hole.diameter / 2) for hole in profile.holes]
    section = profile.polygon.difference(shapely.union_all(bolts)) if bolts else profile.polygon
    solid = extrude_xz(section, profile.width)
    if wb > profile.width:
        x0, z0, x1, z1 = profile.mount
        base = manifold3d.Manifold.cube([x1 - x0, wb, z1 - z0]).translate([x0, -wb / 2, z0])
        solid = solid + base
        for hole in profile.holes:
            solid = solid - _y_cylinder(hole.centre, hole.diameter / 2, -wb / 2 - 1.0, wb / 2 + 1.0)
    for hole in profile.holes:
        solid = solid - _y_cylinder(hole.centre, hole.cbore_diameter / 2, -wb / 2 - 1.0, -wb / 2 + hole.cbore_depth)
    # collapse sub-0.1 µm slivers the booleans leave (hole/extrusion intersections): an STL stores float32, which
    # would merge their vertices and break watertightness; surfaces move by < SIMPLIFY_TOL, far below every check
    solid = solid.simplify(SIMPLIFY_TOL)
    solid.num_tri()  # booleans are lazy: evaluate here so that errors and timings belong to this call
    return solid


def mirror_x(solid):
    """A Manifold mirrored in x (x -> -x): still a valid solid with positive volume (a left jaw from a right)."""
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
