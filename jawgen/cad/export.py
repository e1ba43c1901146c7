"""File export: STL, 3MF, DXF and a quick-look assembly (jawgen issue 4, item 3).

Every file is in millimetres and in the jaw's frame (the assembly: in the right jaw's frame at closure). Each
writer writes exactly the path it is given, and identical input gives identical bytes: STL headers are zero,
3MF archives use fixed timestamps and object ids, DXF files fixed dates and GUIDs, and the order of entities
and objects is fixed.

3MF is written with the standard library: trimesh's 3MF exporter needs lxml (not a jawgen dependency) and puts
random UUIDs into the file. DXF is written from a template of ezdxf's output (without importing ezdxf, see the
DXF section); the ezdxf writer is kept as the reference it is tested against.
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


def _quoteattr(text: str) -> str:
    """An XML attribute value in double quotes (what xml.sax.saxutils.quoteattr gives for a name without quotes; its
    import costs ~9 ms of every design)."""
    for raw, ref in (("&", "&amp;"), ("<", "&lt;"), (">", "&gt;"), ('"', "&quot;"), ("\n", "&#10;"),
                     ("\r", "&#13;"), ("\t", "&#9;")):
        text = text.replace(raw, ref)
    return f'"{text}"'


def _model_xml(meshes: dict) -> bytes:
    out = io.StringIO()
    out.write('<?xml version="1.0" encoding="UTF-8"?>\n<model unit="millimeter" xml:lang="en-US" '
              'xmlns="http://schemas.microsoft.com/3dmanufacturing/core/2015/02"><resources>')
    for i, (name, mesh) in enumerate(meshes.items(), start=1):
        out.write(f'<object id="{i}" name={_quoteattr(str(name))} type="model"><mesh><vertices>')
        # repr-exact floats: a file reads back to the same float64 coordinates
        out.write("".join(f'<vertex x="{x!r}" y="{y!r}" z="{z!r}"/>'
                          for x, y, z in np.asarray(mesh.vertices, dtype=np.float64).tolist()))
        out.write("</vertices><triangles>")
        faces = np.asarray(mesh.faces, dtype=np.int64)
        # one %-format over the whole table: half the time of a format per triangle, the same text
        out.write(('<triangle v1="%d" v2="%d" v3="%d"/>' * len(faces)) % tuple(faces.ravel().tolist()))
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
            # level 1: a third of level 6's time for files ~14 % larger (measured on the lever's jaws)
            archive.writestr(info, data, compresslevel=1)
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
# Two writers of one file. `dxf_bytes` (the one jawgen runs) writes the ENTITIES section itself and takes every
# other byte from jawgen/cad/dxf_template.py, the boilerplate ezdxf writes for this document: importing ezdxf
# (fontTools, pyparsing, ssl, ...) and building its document cost more than all other DXF work together.
# `dxf_bytes_ezdxf` builds and writes the document with ezdxf; it is the reference the fast writer is tested
# against byte for byte (tests/test_export.py), and `dxf_template_source` regenerates the template from it.

_DXF_LAYERS = (("PROFILE", 7), ("HOLES", 1), ("CBORE", 3))


def _dxf_empty_document():
    """The ezdxf R2010 document (units mm, layers PROFILE / HOLES / CBORE) before any entity is added."""
    import ezdxf

    doc = ezdxf.new("R2010", setup=True)
    doc.units = ezdxf.units.MM
    doc.header["$MEASUREMENT"] = 1
    for name, colour in _DXF_LAYERS:
        doc.layers.add(name, color=colour)
    return doc


def _dxf_rings(profile):
    """(exterior, bulges, interiors) of the profile's polygon oriented counter-clockwise: exterior (N, 2) and
    each interior (M, 2) vertex arrays without the closing vertex (mm), bulges (N,) per exterior segment."""
    from shapely.geometry.polygon import orient

    from jawgen.cad.profiles import segment_bulges

    polygon = orient(profile.polygon, 1.0)
    ring = np.asarray(polygon.exterior.coords)[:-1]
    interiors = [np.asarray(interior.coords)[:-1] for interior in polygon.interiors]
    return ring, segment_bulges(polygon, profile.arcs), interiors


def dxf_document(profile):
    """An ezdxf R2010 document (units mm) of a jaw profile in its XZ frame (DXF X = x, DXF Y = z).

    Layers: PROFILE (closed LWPOLYLINEs; segments that follow a tooth circle carry its bulge, so tooth arcs are
    exact), HOLES (bolt holes, circles) and CBORE (counterbores, circles, machined from the -Y face).
    """
    doc = _dxf_empty_document()
    msp = doc.modelspace()
    ring, bulges, interiors = _dxf_rings(profile)
    points = [(float(x), float(z), 0.0, 0.0, float(b)) for (x, z), b in zip(ring, bulges)]
    msp.add_lwpolyline(points, format="xyseb", close=True, dxfattribs={"layer": "PROFILE"})
    for interior in interiors:
        msp.add_lwpolyline([(float(x), float(z)) for x, z in interior], format="xy",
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


def _ezdxf_text(make_document) -> str:
    """DXF text of the document make_document() builds, written by ezdxf with fixed metadata."""
    stream = io.StringIO()
    with _FixedDxfMetadata():  # creation stamps CREATED_BY_EZDXF, writing $TDUPDATE and WRITTEN_BY_EZDXF
        doc = make_document()
        # the CLASSES section's order follows a set's (hash-seed dependent) order: sort it for identical bytes
        from collections import OrderedDict

        doc.classes.add_required_classes(doc.dxfversion)
        doc.classes.classes = OrderedDict(sorted(doc.classes.classes.items()))
        doc.write(stream)
    assert doc.output_encoding == "utf-8"  # R2010+: what dxf_bytes encodes with
    return stream.getvalue()


def dxf_bytes_ezdxf(profile) -> bytes:
    """The reference DXF (bytes) of a profile, built and written by ezdxf (imported here, slow): fixed dates and
    GUIDs, so identical input gives identical bytes. dxf_bytes must return exactly these bytes."""
    return _ezdxf_text(lambda: dxf_document(profile)).encode("utf-8")


# The fields of the ezdxf boilerplate that depend on the number of entities: ezdxf hands out handles in order,
# the entities take the ones from FIRST_HANDLE on, and writing then creates the APPIDs HATCHBACKGROUNDCOLOR and
# EZDXF and the DICTIONARYVAR WRITTEN_BY_EZDXF (referenced by its dictionary) with the next three; $HANDSEED is
# the handle after those. dxf_template.CHUNKS is the text between these fields, in this order.
_DXF_SLOTS = ("handseed", "appid_hatchbackgroundcolor", "appid_ezdxf", "entities", "dictvar_reference",
              "dictvar_handle")


def _dxf_fields(first: int, n_entities: int, entities: str) -> dict:
    """{slot: text} of the handle-dependent fields for n_entities entities (text entities) from handle first."""
    after = first + n_entities
    return {"handseed": f"{after + 3:X}", "appid_hatchbackgroundcolor": f"{after:X}",
            "appid_ezdxf": f"{after + 1:X}", "entities": entities, "dictvar_reference": f"{after + 2:X}",
            "dictvar_handle": f"{after + 2:X}"}


def dxf_template_source() -> str:
    """Python source of jawgen/cad/dxf_template.py, cut from the DXF ezdxf writes for a document with no entity
    (imports ezdxf). Regenerate the module after an ezdxf upgrade changes the reference's bytes:

        from pathlib import Path; from jawgen.cad import dxf_template, export
        Path(dxf_template.__file__).write_text(export.dxf_template_source(), encoding="utf-8")
    """
    import ezdxf

    box = {}

    def make():
        box["doc"] = doc = _dxf_empty_document()
        box["first"] = int(str(doc.entitydb.handles), 16)  # the next free handle, taken by the first entity
        box["owner"] = doc.modelspace().block_record_handle
        return doc

    text = _ezdxf_text(make)
    fields = _dxf_fields(box["first"], 0, "")
    # each field as it appears in the text, with enough context to be unique
    marks = {"handseed": "  9\n$HANDSEED\n  5\n{}\n",
             "appid_hatchbackgroundcolor": "  0\nAPPID\n  5\n{}\n",
             "appid_ezdxf": "  0\nAPPID\n  5\n{}\n",
             "entities": "  0\nSECTION\n  2\nENTITIES\n{}  0\nENDSEC\n",
             "dictvar_reference": "  3\nWRITTEN_BY_EZDXF\n350\n{}\n",
             "dictvar_handle": "  0\nDICTIONARYVAR\n  5\n{}\n"}
    chunks, rest = [], text
    for slot in _DXF_SLOTS:
        before, after = marks[slot].split("{}")
        mark = before + fields[slot] + after
        if text.count(mark) != 1:
            raise RuntimeError(f"DXF template: {slot} ({mark!r}) is not exactly once in ezdxf's output")
        head, _, rest = rest.partition(mark)
        chunks.append(head + before)
        rest = after + rest
    chunks.append(rest)
    lines = [
        '"""The fixed text of the DXF files jawgen writes (generated by jawgen.cad.export.dxf_template_source; do not',
        'edit): everything ezdxf writes for jawgen\'s R2010 document except the ENTITIES section and the handles that',
        'depend on the number of entities. dxf_bytes fills those in; tests/test_export.py checks the result against',
        'ezdxf byte for byte."""',
        "",
        "#: the ezdxf version the text was cut from",
        f"EZDXF_VERSION = {ezdxf.__version__!r}",
        f"#: handle of the first entity (hex {box['first']:X})",
        f"FIRST_HANDLE = {box['first']}",
        "#: owner handle of every entity: the model space's BLOCK_RECORD",
        f"OWNER = {box['owner']!r}",
        "#: the text before, between and after the fields (export._DXF_SLOTS):",
        f"#: {', '.join(_DXF_SLOTS)}",
        "CHUNKS = (",
    ]
    for chunk in chunks:
        lines.append("    (")
        lines += [f"        {line!r}" for line in chunk.splitlines(keepends=True)] or ["        ''"]
        lines.append("    ),")
    lines.append(")")
    return "\n".join(lines) + "\n"


def _lwpolyline(handle: int, owner: str, points, bulges=None) -> str:
    """A closed LWPOLYLINE on layer PROFILE as ezdxf writes it: points (N, 2) mm, bulges (N,) or None.

    ezdxf writes every tag as "%3d\\n%s\\n" with the value a Python float, i.e. its shortest repr (1e-05,
    -0.0, 1e+20); it leaves out zero widths and zero bulges and the default elevation, thickness and extrusion.
    """
    out = [f"  0\nLWPOLYLINE\n  5\n{handle:X}\n330\n{owner}\n100\nAcDbEntity\n  8\nPROFILE\n100\nAcDbPolyline\n"
           f" 90\n{len(points)}\n 70\n1\n"]
    coords = np.asarray(points, dtype=np.float64).tolist()
    if bulges is None:
        out += [f" 10\n{x!r}\n 20\n{y!r}\n" for x, y in coords]
    else:
        out += [f" 10\n{x!r}\n 20\n{y!r}\n 42\n{b!r}\n" if b else f" 10\n{x!r}\n 20\n{y!r}\n"
                for (x, y), b in zip(coords, np.asarray(bulges, dtype=np.float64).tolist())]
    return "".join(out)


def _circle(handle: int, owner: str, layer: str, centre, radius: float) -> str:
    """A CIRCLE as ezdxf writes it: centre (x, y) mm at z = 0.0, radius mm."""
    return (f"  0\nCIRCLE\n  5\n{handle:X}\n330\n{owner}\n100\nAcDbEntity\n  8\n{layer}\n100\nAcDbCircle\n"
            f" 10\n{float(centre[0])!r}\n 20\n{float(centre[1])!r}\n 30\n0.0\n 40\n{float(radius)!r}\n")


def dxf_bytes(profile) -> bytes:
    """DXF text (as bytes, R2010, mm) of a profile: the same bytes as dxf_bytes_ezdxf (fixed dates and GUIDs,
    so identical input gives identical bytes), written without ezdxf. See dxf_document for the layers."""
    from jawgen.cad import dxf_template as template

    ring, bulges, interiors = _dxf_rings(profile)
    handle, owner, entities = template.FIRST_HANDLE, template.OWNER, []
    # the order dxf_document adds them in: outline, interior rings, then per hole its circle and counterbore
    entities.append(_lwpolyline(handle, owner, ring, bulges))
    handle += 1
    for interior in interiors:
        entities.append(_lwpolyline(handle, owner, interior))
        handle += 1
    for hole in profile.holes:
        entities.append(_circle(handle, owner, "HOLES", hole.centre, hole.diameter / 2))
        entities.append(_circle(handle + 1, owner, "CBORE", hole.centre, hole.cbore_diameter / 2))
        handle += 2
    fields = _dxf_fields(template.FIRST_HANDLE, handle - template.FIRST_HANDLE, "".join(entities))
    out = [template.CHUNKS[0]]
    for slot, chunk in zip(_DXF_SLOTS, template.CHUNKS[1:]):
        out += [fields[slot], chunk]
    return "".join(out).encode("utf-8")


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


def write_assembly_styles(path, pairs: dict, *, mirrored: bool = False) -> Path:
    """Write one GLB holding the closed grasp of every jaw style: nodes jaw_<side>_<style> (as the jaw files are
    named) and part_theta0, part_thetad (see assembly_meshes), in the frame of the jaw carrying A.

    pairs: {style: (right, left)} of (solid, JawInputs) pairs in the solved (canonical) frame.  mirrored: the part
    was solved mirrored (a clockwise target); every mesh is mirrored in x and the jaws take their files' sides."""
    import trimesh

    colours = {"right": [70, 110, 200, 255], "left": [200, 110, 70, 255], "part_theta0": [150, 150, 150, 120],
               "part_thetad": [40, 170, 80, 255]}
    flip = np.diag([-1.0, 1.0, 1.0, 1.0])
    scene = trimesh.Scene()
    for k, (style, (right, left)) in enumerate(pairs.items()):
        meshes = assembly_meshes(right, left)
        named = {}
        for side in ("right", "left"):
            file_side = {"right": "left", "left": "right"}[side] if mirrored else side
            named[f"jaw_{file_side}_{style}"] = (meshes[f"jaw_{side}"], colours[file_side])
        if k == 0:                                       # the part's poses are the same for every style
            named.update({n: (meshes[n], colours[n]) for n in ("part_theta0", "part_thetad")})
        for name, (mesh, colour) in named.items():
            mesh = mesh.copy()
            if mirrored:
                mesh.apply_transform(flip)
                if np.linalg.det(flip[:3, :3]) < 0 and mesh.volume < 0:   # keep the faces wound outwards
                    mesh.invert()
            mesh.visual = trimesh.visual.ColorVisuals(mesh, face_colors=colour)
            scene.add_geometry(mesh, node_name=name, geom_name=name)
    return _write(Path(path), trimesh.exchange.gltf.export_glb(scene))
