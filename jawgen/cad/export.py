"""File export: STL, 3MF, DXF and a quick-look assembly (jawgen issue 4, item 3).

Every file is in millimetres and in the jaw's frame (the assembly: in the right jaw's frame at closure). Each
writer writes exactly the path it is given, and identical input gives identical bytes: STL headers are zero,
3MF archives use fixed timestamps and object ids, DXF files fixed dates and GUIDs, and the order of entities
and objects is fixed.

3MF is written with the standard library: trimesh's 3MF exporter needs lxml (not a jawgen dependency) and puts
random UUIDs into the file.
"""

from __future__ import annotations

import io
import zipfile
from pathlib import Path

import numpy as np

_ZIP_DATE = (1980, 1, 1, 0, 0, 0)


def _mesh(solid):
    """A trimesh.Trimesh from a Manifold or a Trimesh."""
    if hasattr(solid, "to_mesh64"):
        from jawgen.cad.solids import to_trimesh

        return to_trimesh(solid)
    if hasattr(solid, "faces") and hasattr(solid, "vertices"):
        return solid
    raise ValueError(f"solid must be a manifold3d.Manifold or a trimesh.Trimesh, got {type(solid).__name__}")


def _write(path, data: bytes) -> Path:
    path = Path(path)
    path.write_bytes(data)
    return path


# ------------------------------------------------------------------------------------------------ STL
def stl_bytes(solid) -> bytes:
    """Binary STL (zero header) of a Manifold or Trimesh, mm."""
    from trimesh.exchange.stl import export_stl

    return export_stl(_mesh(solid))


def write_stl(path, solid) -> Path:
    """Write a binary STL of solid to exactly path."""
    return _write(path, stl_bytes(solid))


# ------------------------------------------------------------------------------------------------ 3MF
_CONTENT_TYPES = (
    '<?xml version="1.0" encoding="UTF-8"?>\n'
    '<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">'
    '<Default Extension="rels" ContentType="application/vnd.openxmlformats-package.relationships+xml"/>'
    '<Default Extension="model" ContentType="application/vnd.ms-package.3dmanufacturing-3dmodel+xml"/>'
    "</Types>\n"
)
_RELS = (
    '<?xml version="1.0" encoding="UTF-8"?>\n'
    '<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships">'
    '<Relationship Target="/3D/3dmodel.model" Id="rel0" '
    'Type="http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"/>'
    "</Relationships>\n"
)


def _model_xml(meshes: dict) -> bytes:
    from xml.sax.saxutils import quoteattr

    out = io.StringIO()
    out.write('<?xml version="1.0" encoding="UTF-8"?>\n<model unit="millimeter" xml:lang="en-US" '
              'xmlns="http://schemas.microsoft.com/3dmanufacturing/core/2015/02"><resources>')
    for i, (name, mesh) in enumerate(meshes.items(), start=1):
        out.write(f'<object id="{i}" name={quoteattr(str(name))} type="model"><mesh><vertices>')
        # repr-exact floats: a file reads back to the same float64 coordinates
        out.write("".join(f'<vertex x="{x!r}" y="{y!r}" z="{z!r}"/>'
                          for x, y, z in np.asarray(mesh.vertices, dtype=np.float64).tolist()))
        out.write("</vertices><triangles>")
        out.write("".join(f'<triangle v1="{a}" v2="{b}" v3="{c}"/>'
                          for a, b, c in np.asarray(mesh.faces, dtype=np.int64).tolist()))
        out.write("</triangles></mesh></object>")
    out.write("</resources><build>")
    out.write("".join(f'<item objectid="{i}"/>' for i in range(1, len(meshes) + 1)))
    out.write("</build></model>\n")
    return out.getvalue().encode("utf-8")


def _zip(entries) -> bytes:
    """A deterministic zip archive of (name, bytes) entries: fixed dates, attributes and order."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        for name, data in entries:
            info = zipfile.ZipInfo(name, date_time=_ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.create_system = 3
            info.external_attr = 0o644 << 16
            archive.writestr(info, data, compresslevel=6)
    return buffer.getvalue()


def threemf_bytes(solids) -> bytes:
    """3MF (3D Manufacturing Format core spec, mm) of one solid or a dict {name: solid}, in that order."""
    if not isinstance(solids, dict):
        solids = {"jaw": solids}
    meshes = {name: _mesh(s) for name, s in solids.items()}
    return _zip([("[Content_Types].xml", _CONTENT_TYPES.encode()), ("_rels/.rels", _RELS.encode()),
                 ("3D/3dmodel.model", _model_xml(meshes))])


def write_3mf(path, solids) -> Path:
    """Write a 3MF of one solid or a dict {name: solid} to exactly path."""
    return _write(path, threemf_bytes(solids))


def read_3mf(path_or_bytes) -> dict:
    """{name: (vertices (N, 3) float64, faces (M, 3) int64)} from a 3MF written by write_3mf (for checks)."""
    import xml.etree.ElementTree as ET

    data = Path(path_or_bytes).read_bytes() if not isinstance(path_or_bytes, bytes) else path_or_bytes
    with zipfile.ZipFile(io.BytesIO(data)) as archive:
        root = ET.fromstring(archive.read("3D/3dmodel.model"))
    ns = {"m": "http://schemas.microsoft.com/3dmanufacturing/core/2015/02"}
    out = {}
    for obj in root.iterfind("m:resources/m:object", ns):
        verts = np.array([[float(v.get(k)) for k in "xyz"] for v in obj.iterfind("m:mesh/m:vertices/m:vertex", ns)])
        faces = np.array([[int(t.get(k)) for k in ("v1", "v2", "v3")]
                          for t in obj.iterfind("m:mesh/m:triangles/m:triangle", ns)], dtype=np.int64)
        out[obj.get("name")] = (verts.reshape(-1, 3), faces.reshape(-1, 3))
    return out


# ------------------------------------------------------------------------------------------------ DXF
def dxf_document(profile):
    """An ezdxf R2010 document (units mm) of a jaw profile in its XZ frame (DXF X = x, DXF Y = z).

    Layers: PROFILE (closed LWPOLYLINEs; segments that follow a tooth circle carry its bulge, so tooth arcs are
    exact), HOLES (bolt holes, circles) and CBORE (counterbores, circles, machined from the -Y face).
    """
    import ezdxf
    from shapely.geometry.polygon import orient

    from jawgen.cad.profiles import segment_bulges

    doc = ezdxf.new("R2010", setup=True)
    doc.units = ezdxf.units.MM
    doc.header["$MEASUREMENT"] = 1
    for name, colour in (("PROFILE", 7), ("HOLES", 1), ("CBORE", 3)):
        doc.layers.add(name, color=colour)
    msp = doc.modelspace()
    polygon = orient(profile.polygon, 1.0)
    ring = np.asarray(polygon.exterior.coords)[:-1]
    bulges = segment_bulges(polygon, profile.arcs)
    points = [(float(x), float(z), 0.0, 0.0, float(b)) for (x, z), b in zip(ring, bulges)]
    msp.add_lwpolyline(points, format="xyseb", close=True, dxfattribs={"layer": "PROFILE"})
    for interior in polygon.interiors:
        msp.add_lwpolyline([(float(x), float(z)) for x, z in np.asarray(interior.coords)[:-1]], format="xy",
                           close=True, dxfattribs={"layer": "PROFILE"})
    for hole in profile.holes:
        centre = (float(hole.centre[0]), float(hole.centre[1]))
        msp.add_circle(centre, hole.diameter / 2, dxfattribs={"layer": "HOLES"})
        msp.add_circle(centre, hole.cbore_diameter / 2, dxfattribs={"layer": "CBORE"})
    return doc


class _FixedDxfMetadata:
    """Context in which ezdxf writes fixed dates, GUIDs and ezdxf markers (restores the global option after)."""

    def __enter__(self):
        import ezdxf

        self._previous = ezdxf.options.write_fixed_meta_data_for_testing
        ezdxf.options.write_fixed_meta_data_for_testing = True
        return self

    def __exit__(self, *exc):
        import ezdxf

        ezdxf.options.write_fixed_meta_data_for_testing = self._previous
        return False


def dxf_bytes(profile) -> bytes:
    """DXF text (as bytes) of a profile, with fixed dates and GUIDs so identical input gives identical bytes."""
    stream = io.StringIO()
    with _FixedDxfMetadata():  # creation stamps CREATED_BY_EZDXF, writing $TDUPDATE and WRITTEN_BY_EZDXF
        doc = dxf_document(profile)
        # the CLASSES section's order follows a set's (hash-seed dependent) order: sort it for identical bytes
        from collections import OrderedDict

        doc.classes.add_required_classes(doc.dxfversion)
        doc.classes.classes = OrderedDict(sorted(doc.classes.classes.items()))
        doc.write(stream)
    return stream.getvalue().encode(doc.output_encoding)


def write_dxf(path, profile) -> Path:
    """Write the profile's DXF to exactly path."""
    return _write(path, dxf_bytes(profile))


# ------------------------------------------------------------------------------------------- assembly
def _pivot_aligned(pose0, posed):
    """Shift (mm, along x) placing the theta = 0 pose so that its pivot (lowest vertex, left-most on a tie)
    lands on the same vertex of the final pose; 0 when the two outlines do not list the same vertices."""
    a = np.asarray(pose0.exterior.coords)[:-1]
    b = np.asarray(posed.exterior.coords)[:-1]
    if len(a) != len(b):
        return 0.0
    i = int(np.lexsort((a[:, 0], a[:, 1]))[0])
    return float(b[i, 0] - a[i, 0])


def assembly_meshes(right, left, *, part=None) -> dict:
    """{name: Trimesh} of the closed grasp in the right jaw's frame: both jaw solids at their final positions
    and the part extruded at theta = 0 and at theta_d.

    right, left: (solid, JawInputs) pairs. The left jaw is placed so that both jaws' grasp poses coincide (their
    centroids differ by an x shift only). part: optional (polygon_theta0, polygon_thetad) in the right jaw's
    final frame; by default the final grasp pose and the theta = 0 pose shifted so that its pivot vertex lands
    where it is at theta_d.
    """
    from jawgen.cad.profiles import grasp_pose
    from jawgen.cad.solids import part_solid

    (solid_r, inputs_r), (solid_l, inputs_l) = right, left
    if inputs_r.side != "right" or inputs_l.side != "left":
        raise ValueError("assembly: pass the right jaw first and the left jaw second, as (solid, inputs) pairs")
    _, _, final_r = grasp_pose(inputs_r)
    _, _, final_l = grasp_pose(inputs_l)
    dx = final_r.centroid.x - final_l.centroid.x
    if part is None:
        from shapely import affinity

        pose0 = min(inputs_r.poses, key=lambda tp: (tp[0], -tp[1].bounds[2]))[1]  # theta = 0, closest approach
        part = (affinity.translate(pose0, _pivot_aligned(pose0, final_r)), final_r)
    thickness = inputs_r.thickness
    return {
        "jaw_right": _mesh(solid_r),
        "jaw_left": _mesh(solid_l.translate([dx, 0.0, 0.0])),
        "part_theta0": _mesh(part_solid(part[0], thickness)),
        "part_thetad": _mesh(part_solid(part[1], thickness)),
    }


def write_assembly(path, right, left, *, part=None) -> Path:
    """Write the quick-look assembly (see assembly_meshes) to exactly path: GLB for a .glb/.gltf suffix (one
    coloured node per solid), else one binary STL of all solids."""
    import trimesh

    meshes = assembly_meshes(right, left, part=part)
    path = Path(path)
    if path.suffix.lower() in (".glb", ".gltf"):
        colours = {"jaw_right": [70, 110, 200, 255], "jaw_left": [200, 110, 70, 255],
                   "part_theta0": [150, 150, 150, 120], "part_thetad": [40, 170, 80, 255]}
        scene = trimesh.Scene()
        for name, mesh in meshes.items():
            mesh = mesh.copy()
            mesh.visual = trimesh.visual.ColorVisuals(mesh, face_colors=colours[name])
            scene.add_geometry(mesh, node_name=name, geom_name=name)
        data = trimesh.exchange.gltf.export_glb(scene)
    else:
        data = stl_bytes(trimesh.util.concatenate(list(meshes.values())))
    return _write(path, data)
