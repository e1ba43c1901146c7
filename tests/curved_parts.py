"""Generated mesh parts with curved faces for the 3D-sweep tests and bench (no STL committed).

A real part's STL (issue 15, item 7) is a fine tessellation of curved faces in no special orientation, so
nearly every vertex has its own y-level in the planar frame. `curved_lever(segments)` makes such a part: the
boss lever's 6 mm hexagonal plate (parts/make_mesh_parts.py) with, in place of its cylindrical boss, a sphere
of radius 8 mm centred on the plate's face (it stands 8 mm proud of it and 2 mm out of the other face),
tessellated with `segments` segments round and turned by a generic rotation, so that its vertices fall on
~segments²/4 distinct y-levels; optionally a cylindrical bore, tilted off Y, through the plate. About
segments²/2 triangles: 64 -> ~2 k, 128 -> ~8 k, 240 -> ~29 k. `write_curved_part(folder, segments)` writes
meshes/<name>.stl (binary) and <name>.toml (standing on its 30 mm bottom edge, tipped 20 degrees over its left
end, as the boss lever).
"""
from __future__ import annotations

from pathlib import Path

import manifold3d as m3
import numpy as np
import trimesh

from jawgen.mesh import load_mesh, mass_properties, planar_problem, stable_poses

#: the boss lever's outline (XZ, mm), counter-clockwise from the pivot
OUTLINE = [(0.0, 0.0), (30.0, 0.0), (38.0, 18.0), (30.0, 55.0), (10.0, 60.0),
           (-16.0 * np.sqrt(0.5), 16.0 * np.sqrt(0.5))]
PLATE = 6.0
BOSS_XZ, BOSS_R = (21.0, 46.0), 8.0
#: a generic rotation (degrees about X, Y, Z): no two sphere vertices share a y-level
TILT = (17.3, 29.1, 41.7)


def curved_lever_manifold(segments: int, bore: bool = True) -> m3.Manifold:
    """The curved lever (mm, mesh frame: Z up, resting on z = 0, plate 0 <= y <= 6) as a manifold3d solid."""
    section = m3.CrossSection([np.asarray(OUTLINE, dtype=np.float64)])
    plate = section.extrude(PLATE).rotate([90.0, 0.0, 0.0]).translate([0.0, PLATE, 0.0])
    sphere = m3.Manifold.sphere(BOSS_R, int(segments)).rotate(list(TILT))
    solid = plate + sphere.translate([BOSS_XZ[0], PLATE, BOSS_XZ[1]])
    if bore:  # a tessellated bore, tilted 10 degrees off Y: more curved faces, and a hole the hull fills
        cyl = m3.Manifold.cylinder(2 * PLATE + 20.0, 3.0, 3.0, max(16, int(segments) // 2))
        cyl = cyl.translate([0.0, 0.0, -PLATE - 10.0]).rotate([-90.0, 0.0, 10.0])
        solid = solid - cyl.translate([12.0, PLATE / 2, 20.0])
    return solid


def curved_lever_mesh(segments: int, bore: bool = True) -> trimesh.Trimesh:
    m = curved_lever_manifold(segments, bore).to_mesh64()
    return trimesh.Trimesh(vertices=np.asarray(m.vert_properties)[:, :3], faces=np.asarray(m.tri_verts),
                           process=True)


def write_curved_part(folder, segments: int, *, bore: bool = True, target_deg: float = 20.0) -> Path:
    """Write meshes/curved-lever-<segments>.stl and curved-lever-<segments>.toml into `folder`; the toml
    path."""
    folder = Path(folder)
    name = f"curved-lever-{int(segments)}"
    (folder / "meshes").mkdir(parents=True, exist_ok=True)
    stl = folder / "meshes" / f"{name}.stl"
    stl.write_bytes(trimesh.exchange.stl.export_stl(curved_lever_mesh(segments, bore)))
    mesh = load_mesh(stl)
    com = mass_properties(mesh, density=2.7).com
    poses = stable_poses(mesh, com)
    initial = next(p for p in poses if p.normal[2] < -0.999)  # standing on its bottom edge
    e6 = np.array([-np.sqrt(0.5), 0.0, -np.sqrt(0.5)])     # the slanted edge at the left end
    target = next(p for p in poses if p.normal @ e6 > 0.999)
    problem = planar_problem(mesh, com, initial.index, target_pose=target.index)
    toml = folder / f"{name}.toml"
    toml.write_text(f'name = "{name}"\nunits = "mm"\nmesh = "meshes/{name}.stl"\ndensity = 2.7\n'
                    f"mu_table = 0.2\nmu_tip = 0.1\nepsilon = 0.2\ninitial_pose = {initial.index}\n"
                    f"toppling_edge = {int(problem.toppling_edge)}\ntarget_angle = {float(target_deg)}\n")
    return toml
