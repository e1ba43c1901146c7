"""Generate the shipped mesh parts: parts/meshes/<name>.stl and parts/<name>.toml.

    python parts/make_mesh_parts.py [--out DIR]

Deterministic: the same bytes on every run (manifold3d booleans, binary STL, no timestamps). The pose indices
written into each part file are computed by jawgen.mesh from the STL as written, exactly as the part loader
will see it (the STL stores float32 coordinates).

Parts (millimetres, mesh frame: Z up, the part resting on z = 0):
- l-bracket: a 40 x 30 x 20 mm angle bracket, 5 mm flanges, an 8 mm hole through the horizontal flange. It
  rests on its horizontal flange and is tipped over the flange's free end (the vertical flange rises) to 60
  deg, short of standing on the flange end at 90 deg.
- boss-lever: a 6 mm lever plate (a convex hexagon in XZ) with a 16 mm boss standing 6 mm proud on one face
  and a 7 mm bore, so its extent along Y varies (6 mm over most of the plate, 12 mm at the boss). It stands on
  its 30 mm bottom edge and is tipped over the left end onto its slanted 16 mm edge, a neighbouring stable
  facet.
"""

from __future__ import annotations

import argparse
import sys
import textwrap
from collections.abc import Callable
from pathlib import Path

import manifold3d as m3
import numpy as np
import trimesh

from jawgen.mesh import load_mesh, mass_properties, planar_problem, stable_poses

HERE = Path(__file__).resolve().parent
LEVER_TARGET_DEG = 20.0
SEGMENTS = 64  # around a boss or a hole: < 0.1 % radius chord error, a few hundred triangles

# The lever's outline in XZ, counter-clockwise from the pivot v1. e6 = v6 -> v1 leaves v1 at 135 deg, so the
# part lands on e6 after 45 deg; the COM sits above 45 deg from v1, so e6 is a stable facet.
LEVER_OUTLINE = [(0.0, 0.0), (30.0, 0.0), (38.0, 18.0), (30.0, 55.0), (10.0, 60.0),
                 (-16.0 * np.sqrt(0.5), 16.0 * np.sqrt(0.5))]
LEVER_PLATE = 6.0
LEVER_BOSS = {"centre_xz": (21.0, 46.0), "radius": 8.0, "height": 6.0, "bore_radius": 3.5}

BRACKET = {"length": 40.0, "width": 30.0, "height": 20.0, "flange": 5.0, "hole_x": 25.0, "hole_radius": 4.0}
BRACKET_TARGET_DEG = 60.0


def _extrude_xz(outline, y0: float, y1: float) -> m3.Manifold:
    """Prism over a CCW polygon in the XZ plane, spanning y0 <= y <= y1."""
    section = m3.CrossSection([np.asarray(outline, dtype=np.float64)])
    # extrude along +Z, then rotate +90 deg about X: (u, v, w) -> (u, -w, v), the extrusion along -Y
    return section.extrude(y1 - y0).rotate([90.0, 0.0, 0.0]).translate([0.0, y1, 0.0])


def _cylinder_y(centre_xz, radius: float, y0: float, y1: float) -> m3.Manifold:
    """Cylinder of `radius` with its axis along Y through (x, z) = centre_xz, from y0 to y1."""
    # positional: 3.x and 4.x name it differently
    cylinder = m3.Manifold.cylinder(y1 - y0, radius, radius, SEGMENTS)
    return cylinder.rotate([-90.0, 0.0, 0.0]).translate([centre_xz[0], y0, centre_xz[1]])


def bracket_manifold() -> m3.Manifold:
    """The L-bracket: horizontal flange along +X on z = 0, vertical flange at x = 0, centred on y = 0."""
    b = BRACKET
    length, width, height, t = b["length"], b["width"], b["height"], b["flange"]
    profile = [(0.0, 0.0), (length, 0.0), (length, t), (t, t), (t, height), (0.0, height)]
    body = _extrude_xz(profile, -0.5 * width, 0.5 * width)
    hole = m3.Manifold.cylinder(t + 2.0, b["hole_radius"], b["hole_radius"], SEGMENTS)
    return body - hole.translate([b["hole_x"], 0.0, -1.0])


def lever_manifold() -> m3.Manifold:
    """The boss lever: plate 0 <= y <= 6, boss 6 <= y <= 12, a bore through both."""
    boss = LEVER_BOSS
    plate = _extrude_xz(LEVER_OUTLINE, 0.0, LEVER_PLATE)
    top = LEVER_PLATE + boss["height"]
    solid = plate + _cylinder_y(boss["centre_xz"], boss["radius"], LEVER_PLATE - 1.0, top)
    return solid - _cylinder_y(boss["centre_xz"], boss["bore_radius"], -1.0, top + 1.0)


def to_trimesh(solid: m3.Manifold) -> trimesh.Trimesh:
    """manifold3d solid -> trimesh (float64 vertices, outward winding)."""
    mesh = solid.to_mesh64()
    return trimesh.Trimesh(vertices=np.asarray(mesh.vert_properties)[:, :3], faces=np.asarray(mesh.tri_verts),
                           process=True)


def stl_bytes(mesh: trimesh.Trimesh) -> bytes:
    """Binary STL with a fixed header, so the file depends on the geometry only."""
    data = bytearray(trimesh.exchange.stl.export_stl(mesh))
    header = b"jawgen parts/make_mesh_parts.py".ljust(80, b" ")
    data[:80] = header
    return bytes(data)


def _pose_table(poses) -> list[str]:
    """The stable poses, one a line, and a count of the unstable facets (listed only when few)."""
    lines = ["  index  stable  probability  height_mm  normal (mesh frame)"]
    unstable = [p for p in poses if not p.stable]
    for p in poses:
        if p.stable or len(unstable) <= 4:
            normal = ", ".join(f"{c:+.3f}" for c in p.normal)
            lines.append(
                f"  {p.index:5d}  {str(p.stable):6s}  {p.probability:11.4f}  {p.height:9.3f}  [{normal}]"
            )
    if len(unstable) > 4:
        lines.append(
            f"  ... and {len(unstable)} unstable facets, indices {unstable[0].index} to {unstable[-1].index} "
            "(`jawgen poses` lists them)"
        )
    return lines


def _toml_text(name: str, description: str, fields: dict, poses, choice_note: str) -> str:
    comment = [
        f"{name}: generated by parts/make_mesh_parts.py (do not edit by hand; edit the script and rerun it).",
        description,
        "Poses from jawgen.mesh.stable_poses on the STL as written (COM from the mesh at uniform density):",
        *_pose_table(poses),
        choice_note,
    ]
    lines = []
    for line in comment:
        wrapped = [line] if line.startswith("  ") else textwrap.wrap(line, 110)
        lines += [("# " + part).rstrip() for part in wrapped]
    lines.append("")
    for key, value in fields.items():
        if isinstance(value, str):
            lines.append(f'{key} = "{value}"')
        elif isinstance(value, (list, tuple)):
            lines.append(f"{key} = [{', '.join(repr(float(v)) for v in value)}]")
        else:
            lines.append(f"{key} = {value!r}")
    return "\n".join(lines) + "\n"


def _common_fields(name: str) -> dict:
    return {"name": name, "units": "mm", "mesh": f"meshes/{name}.stl", "density": 2.7,
            "mu_table": 0.2, "mu_tip": 0.1, "epsilon": 0.2}


def build_parts() -> dict[str, tuple[bytes, Callable[[Path], str]]]:
    """Each part's STL bytes and a function (path of the written STL -> toml text)."""
    def bracket_toml(stl_path: Path) -> str:
        mesh = load_mesh(stl_path)
        com = mass_properties(mesh, density=2.7).com
        poses = stable_poses(mesh, com)
        initial = next(p for p in poses if p.stable and p.normal[2] < -0.999)  # on the horizontal flange
        # the edge at the free end of the flange (x = 40): the vertical flange rises as the part tips
        ends = initial.facet_vertices[:, 0] > BRACKET["length"] - 1e-3
        k = len(initial.facet_vertices)
        edge = next(j for j in range(k) if ends[j] and ends[(j + 1) % k])
        problem = planar_problem(mesh, com, initial.index, toppling_edge=edge)
        fields = _common_fields("l-bracket") | {"initial_pose": initial.index, "toppling_edge": edge,
                                                 "target_angle": BRACKET_TARGET_DEG}
        note = (
            f"Chosen: initial_pose {initial.index} (flat on the horizontal flange, p = "
            f"{initial.probability:.3f}), tipped over edge {edge} of that facet (the flange's free end); it "
            f"would land on pose {problem.landing_pose} after {np.degrees(problem.landing_angle):.1f} deg; "
            f"the target is {BRACKET_TARGET_DEG:.0f} deg, before that."
        )
        return _toml_text("l-bracket", "An L-bracket 40 x 30 x 20 mm, 5 mm flanges, an 8 mm hole in the "
                          "horizontal flange.", fields, poses, note)

    def lever_toml(stl_path: Path) -> str:
        mesh = load_mesh(stl_path)
        com = mass_properties(mesh, density=2.7).com
        poses = stable_poses(mesh, com)
        initial = next(p for p in poses if p.normal[2] < -0.999)  # standing on its bottom edge e1
        # outward normal of e6 (v6 -> v1 at 135 deg)
        e6_normal = np.array([-np.sqrt(0.5), 0.0, -np.sqrt(0.5)])
        target = next(p for p in poses if p.normal @ e6_normal > 0.999)
        problem = planar_problem(mesh, com, initial.index, target_pose=target.index)
        landing = float(np.degrees(problem.target_angle))
        # The full 45 deg turn onto the slanted edge passes θt (about 30 deg) and no toppling height rolls it
        # there with these frictions; 20 deg, in the rolling phase, has a compensatory grasp (jawgen design
        # finds one).
        fields = _common_fields("boss-lever") | {"initial_pose": initial.index,
                                                  "toppling_edge": int(problem.toppling_edge),
                                                  "target_angle": LEVER_TARGET_DEG}
        note = (
            f"Chosen: initial_pose {initial.index} (standing on its 30 mm bottom edge, p = "
            f"{initial.probability:.4f}), tipped over edge {problem.toppling_edge} of the initial facet, "
            f"towards pose {target.index} (its slanted 16 mm edge, stable: {target.stable}, reached after "
            f"{landing:.3f} deg); the target is {LEVER_TARGET_DEG:.0f} deg, before θt."
        )
        return _toml_text(
            "boss-lever",
            "A 6 mm lever plate with a 16 mm boss 6 mm proud on one face and a 7 mm bore.",
            fields,
            poses,
            note,
        )

    return {"l-bracket": (stl_bytes(to_trimesh(bracket_manifold())), bracket_toml),
            "boss-lever": (stl_bytes(to_trimesh(lever_manifold())), lever_toml)}


def write_parts(out_dir: Path) -> list[Path]:
    """Write meshes/<name>.stl and <name>.toml under `out_dir`; return the paths written."""
    out_dir = Path(out_dir)
    (out_dir / "meshes").mkdir(parents=True, exist_ok=True)
    written = []
    for name, (data, make_toml) in build_parts().items():
        stl_path = out_dir / "meshes" / f"{name}.stl"
        stl_path.write_bytes(data)
        toml_path = out_dir / f"{name}.toml"
        toml_path.write_text(make_toml(stl_path))
        written += [stl_path, toml_path]
    return written


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--out", type=Path, default=HERE, help="folder for <name>.toml and meshes/ (default: parts/)"
    )
    args = parser.parse_args(argv)
    for path in write_parts(args.out):
        print(f"{path}  {path.stat().st_size} bytes")
    return 0


if __name__ == "__main__":
    sys.exit(main())
