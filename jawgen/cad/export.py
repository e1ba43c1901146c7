"""File export: STL, 3MF, DXF and a quick-look assembly (jawgen issue 4, item 3).

Every file is in millimetres and in the jaw's frame (the assembly: in the right jaw's frame at closure). Each
writer writes exactly the path it is given, and identical input gives identical bytes: STL headers are zero,
3MF archives use fixed timestamps and object ids, DXF files fixed GUIDs and the date of source_date
(SOURCE_DATE_EPOCH or a fixed epoch), and the order of entities and objects is fixed.

3MF is written with the standard library: trimesh's 3MF exporter needs lxml (not a jawgen dependency) and puts
random UUIDs into the file. DXF is built and written with ezdxf, one layer per DxfLayer (see the DXF section).
"""

from __future__ import annotations

import io
import zipfile
from collections import OrderedDict
from contextlib import contextmanager
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Callable

import numpy as np
from shapely.geometry.polygon import orient

from ..reproducible import source_date
from .profiles import grasp_pose, segment_bulges, tip_arcs
from .solids import key_groove_box, part_solid, to_trimesh

_ZIP_DATE = (1980, 1, 1, 0, 0, 0)


def as_trimesh(solid):
    """A trimesh.Trimesh from a Manifold (converted: `solids.to_trimesh`) or a Trimesh (itself); a caller
    writing one solid to several formats converts it once and passes the mesh."""
    if hasattr(solid, "to_mesh64"):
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

    return export_stl(as_trimesh(solid))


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
    """An XML attribute value in double quotes (what xml.sax.saxutils.quoteattr gives for a name without
    quotes; its import costs ~9 ms of every design)."""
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
        # repr-exact floats (%r): a file reads back to the same float64 coordinates; one %-format over the
        # whole table, as for the triangles
        vertices = np.asarray(mesh.vertices, dtype=np.float64)
        out.write(('<vertex x="%r" y="%r" z="%r"/>' * len(vertices)) % tuple(vertices.ravel().tolist()))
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
    meshes = {name: as_trimesh(s) for name, s in solids.items()}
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
        verts = np.array(
            [[float(v.get(k)) for k in "xyz"] for v in obj.iterfind("m:mesh/m:vertices/m:vertex", ns)]
        )
        faces = np.array([[int(t.get(k)) for k in ("v1", "v2", "v3")]
                          for t in obj.iterfind("m:mesh/m:triangles/m:triangle", ns)], dtype=np.int64)
        out[obj.get("name")] = (verts.reshape(-1, 3), faces.reshape(-1, 3))
    return out


# ------------------------------------------------------------------------------------------------ DXF
# The DXF is built and written by ezdxf, imported only where a DXF is built (~0.3 s; not at `import jawgen`).
# A jaw's DXF is a sequence of DxfLayer: each names a layer and draws that layer's entities into the model
# space, so a new kind of content is a new layer (see DxfLayer). ezdxf writes wall-clock dates, random GUIDs
# and ezdxf markers with the time; dxf_document_bytes fixes all of them (see there), so identical input gives
# identical bytes.

@dataclass(frozen=True)
class DxfLayer:
    """One layer of a jaw's DXF: name (the DXF layer name), colour (AutoCAD colour index, 1 red ... 7
    white/black), description (shown in a CAD program's layer manager), draw(msp, profile, layer), which adds
    this layer's entities to the ezdxf model space msp, each with dxfattribs={"layer": layer}, in mm in the
    jaw's XZ frame (DXF X = jaw x, DXF Y = jaw z), and needs: the ezdxf setup topics its entities use
    ("linetypes", "styles", "dimstyles"; ezdxf.new's `setup`), e.g. ("styles", "dimstyles") for dimensions in
    ezdxf's metric "EZDXF" dimension style. The document sets up only what its layers need (the full setup
    doubles a file's cost).

    To add a layer, write its draw function and pass the layers to write_dxf / dxf_bytes / dxf_document:
    ``write_dxf(path, profile, layers=JAW_LAYERS + (DxfLayer("PINS", 5, "dowel pins", draw_pins),))``. Content
    that is not in the profile comes in through the draw function (a closure or functools.partial). Entities
    are written in the order of the layers, each layer's in the order draw adds them.
    """

    name: str
    colour: int
    description: str
    draw: Callable
    needs: tuple = ()


def draw_profile(msp, profile, layer: str) -> None:
    """The profile's material as closed LWPOLYLINEs (mm): the exterior counter-clockwise, each segment that
    follows a tooth circle carrying its bulge tan(angle / 4) (profiles.segment_bulges), so tooth arcs are
    exact; then each interior ring (no arcs)."""
    polygon = orient(profile.polygon, 1.0)
    ring = np.asarray(polygon.exterior.coords)[:-1].tolist()
    bulges = segment_bulges(polygon, profile.arcs).tolist()
    msp.add_lwpolyline(
        [(x, z, 0.0, 0.0, b) for (x, z), b in zip(ring, bulges, strict=True)],
        format="xyseb",
        close=True,
        dxfattribs={"layer": layer},
    )
    for interior in polygon.interiors:
        msp.add_lwpolyline(np.asarray(interior.coords)[:-1].tolist(), format="xy", close=True,
                           dxfattribs={"layer": layer})
    for island in profile.carried:  # teeth the sweep cuts off: cut from the same plate
        island = orient(island, 1.0)
        ring = np.asarray(island.exterior.coords)[:-1].tolist()
        bulges = segment_bulges(island, tip_arcs(island, profile.teeth)).tolist()
        msp.add_lwpolyline(
            [(x, z, 0.0, 0.0, b) for (x, z), b in zip(ring, bulges, strict=True)],
            format="xyseb",
            close=True,
            dxfattribs={"layer": layer},
        )


def draw_web(msp, profile, layer: str) -> None:
    """The web that carries the teeth the part's sweep cuts off (issue 15; `JawProfile.web`), as closed
    LWPOLYLINEs (its outline, a plate beside the finger), with its extents dimensioned (DXF linear dimensions,
    mm) and a note of its thickness and face."""
    web = profile.web
    if web is None:
        return
    for piece in getattr(web, "geoms", [web]):
        msp.add_lwpolyline(
            np.asarray(orient(piece, 1.0).exterior.coords)[:-1].tolist(),
            format="xy",
            close=True,
            dxfattribs={"layer": layer},
        )
    x0, z0, x1, z1 = (float(v) for v in web.bounds)
    gap = 2.0 + 0.05 * max(x1 - x0, z1 - z0)
    msp.add_linear_dim(base=(x0, z0 - gap), p1=(x0, z0), p2=(x1, z0), dimstyle="EZDXF",
                       dxfattribs={"layer": layer}).render()
    msp.add_linear_dim(base=(x1 + gap, z0), p1=(x1, z0), p2=(x1, z1), angle=90, dimstyle="EZDXF",
                       dxfattribs={"layer": layer}).render()
    face = "-Y" if profile.side == "right" else "+Y"
    msp.add_text(f"WEB {profile.web_thickness:.3f} mm thick on the {face} face (from y = {face[0]}"
                 f"{profile.width / 2:.3f} mm), carries the teeth inside its outline",
                 height=max(0.5, 0.03 * (x1 - x0)), dxfattribs={"layer": layer}).set_placement((x0, z1 + gap))


#: the layer of a jaw whose teeth the sweep cuts off (JawProfile.web): `jaw_layers` adds it to JAW_LAYERS
WEB_LAYER = DxfLayer("WEB", 4, "web beside the finger that carries cut-off teeth (3D feature)", draw_web,
                     needs=("styles", "dimstyles"))


def jaw_layers(profile) -> tuple:
    """The DXF layers of a jaw: JAW_LAYERS, and WEB_LAYER when its profile has a web."""
    return JAW_LAYERS + (WEB_LAYER,) if profile.web is not None else JAW_LAYERS


def draw_holes(msp, profile, layer: str) -> None:
    """The bolt holes through the jaw as CIRCLEs: centre (x, z) mm, radius = diameter / 2 (the shorthand
    mount's; an interface's holes have layers of their own, INTERFACE_LAYERS)."""
    for hole in profile.holes:
        if hole.name:
            continue
        msp.add_circle((float(hole.centre[0]), float(hole.centre[1])), float(hole.diameter) / 2,
                       dxfattribs={"layer": layer})


def draw_counterbores(msp, profile, layer: str) -> None:
    """The bolt holes' counterbores (machined from the jaw's -Y face) as CIRCLEs: centre (x, z) mm, radius =
    cbore_diameter / 2 (the shorthand mount's)."""
    for hole in profile.holes:
        if hole.name:
            continue
        msp.add_circle((float(hole.centre[0]), float(hole.centre[1])), float(hole.cbore_diameter) / 2,
                       dxfattribs={"layer": layer})


#: the layers of every jaw DXF jawgen writes, in this order
JAW_LAYERS = (
    DxfLayer("PROFILE", 7, "jaw outline, tooth arcs as bulges", draw_profile),
    DxfLayer("HOLES", 1, "bolt holes through the jaw", draw_holes),
    DxfLayer("CBORE", 3, "counterbores, machined from the -Y face", draw_counterbores),
)


def _draw_interface(msp, profile, layer: str, kinds: tuple, cbore: bool = False) -> None:
    """The interface holes of the given kinds as CIRCLEs, centre (x, z) mm: the hole as machined (radius =
    diameter / 2: clearance hole, tap drill or pin hole), or with cbore their counterbores."""
    for hole in profile.holes:
        if not hole.name or hole.kind not in kinds:
            continue
        centre = (float(hole.centre[0]), float(hole.centre[1]))
        if cbore:
            if hole.cbore_diameter > 0:
                msp.add_circle(centre, float(hole.cbore_diameter) / 2, dxfattribs={"layer": layer})
            continue
        msp.add_circle(centre, float(hole.diameter) / 2, dxfattribs={"layer": layer})


def draw_interface_screws(msp, profile, layer: str) -> None:
    """The interface's screw holes (counterbored clearance holes and tap drills) as CIRCLEs."""
    _draw_interface(msp, profile, layer, ("counterbored", "tapped"))


def draw_interface_cbores(msp, profile, layer: str) -> None:
    """The counterbores of the interface's counterbored screws, machined from the -Y face, as CIRCLEs."""
    _draw_interface(msp, profile, layer, ("counterbored",), cbore=True)


def draw_interface_pins(msp, profile, layer: str) -> None:
    """The interface's pin holes (reamed to their fit, blind from the +Y mounting face) as CIRCLEs."""
    _draw_interface(msp, profile, layer, ("pin",))


#: the layers a jaw with a `[gripper.interface]` adds after JAW_LAYERS
INTERFACE_LAYERS = (
    DxfLayer(
        "IFACE_SCREWS", 1, "gripper interface: screw holes (clearance or tap drill)", draw_interface_screws
    ),
    DxfLayer("IFACE_CBORE", 3, "gripper interface: counterbores, from the -Y face", draw_interface_cbores),
    DxfLayer("IFACE_PINS", 5, "gripper interface: pin holes, reamed to their fit", draw_interface_pins),
)


def draw_key_groove(msp, profile, layer: str, box: tuple) -> None:
    """The interface's key groove (x0, z0, x1, z1, mm, milled into the +Y face) as a closed LWPOLYLINE."""
    x0, z0, x1, z1 = (float(v) for v in box)
    msp.add_lwpolyline([(x0, z0), (x1, z0), (x1, z1), (x0, z1)], format="xy", close=True,
                       dxfattribs={"layer": layer})


def dxf_layers(profile, interface=None) -> tuple:
    """The layers of a jaw's DXF: jaw_layers (JAW_LAYERS, WEB), plus INTERFACE_LAYERS when its holes are a
    gripper interface's, plus IFACE_KEY when that interface (`jawgen.part.Interface`) has a key groove."""
    layers = jaw_layers(profile) + (INTERFACE_LAYERS if any(h.name for h in profile.holes) else ())
    box = key_groove_box(profile, interface)
    if box is not None:
        layers += (
            DxfLayer(
                "IFACE_KEY",
                6,
                f"gripper interface: key groove, {interface.key_depth:.4g} mm deep into the +Y face",
                partial(draw_key_groove, box=box),
            ),
        )
    return layers


@contextmanager
def _fixed_ezdxf_metadata():
    """ezdxf's fixed-metadata option for the duration (restored after): ezdxf then stamps its markers
    (CREATED_BY_EZDXF when a document is made, WRITTEN_BY_EZDXF when written) without the time and writes
    fixed dates and all-zero $FINGERPRINTGUID / $VERSIONGUID instead of the wall clock and random GUIDs."""
    import ezdxf

    previous = ezdxf.options.write_fixed_meta_data_for_testing
    ezdxf.options.write_fixed_meta_data_for_testing = True
    try:
        yield
    finally:
        ezdxf.options.write_fixed_meta_data_for_testing = previous


def new_dxf_document(layers=JAW_LAYERS):
    """An empty ezdxf R2010 document in millimetres ($INSUNITS 4, $MEASUREMENT 1: metric) with the ezdxf setup
    topics the layers need (DxfLayer.needs) and one layer table entry per DxfLayer (name, colour,
    description)."""
    import ezdxf

    needs = sorted({topic for layer in layers for topic in layer.needs})
    with _fixed_ezdxf_metadata():
        doc = ezdxf.new("R2010", setup=needs or False, units=ezdxf.units.MM)
    for layer in layers:
        doc.layers.add(layer.name, color=layer.colour).description = layer.description
    return doc


def dxf_document(profile, layers=JAW_LAYERS):
    """An ezdxf R2010 document (mm) of a jaw profile in its XZ frame (DXF X = x, DXF Y = z): one layer per
    DxfLayer, by default JAW_LAYERS: PROFILE (closed LWPOLYLINEs, tooth arcs as bulges), HOLES (bolt holes,
    CIRCLEs) and CBORE (counterbores, CIRCLEs, machined from the -Y face)."""
    doc = new_dxf_document(layers)
    msp = doc.modelspace()
    for layer in layers:
        layer.draw(msp, profile, layer.name)
    return doc


#: the header variables holding dates (local and universal creation and update time, Julian days)
_DXF_DATES = ("$TDCREATE", "$TDUCREATE", "$TDUPDATE", "$TDUUPDATE")


def dxf_document_bytes(doc, environ=None) -> bytes:
    """The DXF text (UTF-8 bytes, as ezdxf writes it for R2010+) of an ezdxf document, deterministic: ezdxf's
    fixed-metadata option (no time in its markers, all-zero GUIDs), the CLASSES section sorted by name (ezdxf
    orders it by a hash-seed dependent set) and the four date variables set to source_date(environ), local and
    universal times alike (a file does not depend on the time zone). Handles are ezdxf's, handed out in the
    order entities are made, so identical documents built in the same order give identical bytes."""
    from ezdxf.tools.juliandate import juliandate

    stream = io.StringIO()
    with _fixed_ezdxf_metadata():  # writing stamps WRITTEN_BY_EZDXF and the dates
        doc.classes.add_required_classes(doc.dxfversion)
        doc.classes.classes = OrderedDict(sorted(doc.classes.classes.items()))
        doc.write(stream)
    text = stream.getvalue()
    # doc.write sets the date variables itself (to ezdxf's fixed date), so the chosen date goes into its text
    fixed = repr(doc.header["$TDCREATE"])
    stamp = repr(float(juliandate(source_date(environ).replace(tzinfo=None))))
    header, sep, rest = text.partition("  0\nENDSEC\n")
    for name in _DXF_DATES:
        old, new = f"  9\n{name}\n 40\n{fixed}\n", f"  9\n{name}\n 40\n{stamp}\n"
        if header.count(old) != 1:
            raise RuntimeError(f"DXF: ezdxf {doc.header.get('$ACADVER')} did not write {name} as {old!r}")
        header = header.replace(old, new)
    return (header + sep + rest).encode(doc.output_encoding)


def dxf_bytes(profile, layers=JAW_LAYERS) -> bytes:
    """DXF text (as bytes, R2010, mm) of a profile, identical for identical input (dxf_document_bytes); see
    dxf_document for the layers."""
    return dxf_document_bytes(dxf_document(profile, layers))


def write_dxf(path, profile, layers=JAW_LAYERS) -> Path:
    """Write the profile's DXF (dxf_bytes) to exactly path."""
    return _write(path, dxf_bytes(profile, layers))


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

    right, left: (solid, JawInputs) pairs. The left jaw is placed so that both jaws' grasp poses coincide
    (their centroids differ by an x shift only). part: optional (polygon_theta0, polygon_thetad) in the
    right jaw's final frame; by default the final grasp pose and the theta = 0 pose shifted so that its
    pivot vertex lands where it is at theta_d.
    """
    (solid_r, inputs_r), (solid_l, inputs_l) = right, left
    if inputs_r.side != "right" or inputs_l.side != "left":
        raise ValueError(
            "assembly: pass the right jaw first and the left jaw second, as (solid, inputs) pairs"
        )
    _, _, final_r = grasp_pose(inputs_r)
    _, _, final_l = grasp_pose(inputs_l)
    dx = final_r.centroid.x - final_l.centroid.x
    if part is None:
        from shapely import affinity

        # theta = 0, closest approach
        pose0 = min(inputs_r.poses, key=lambda tp: (tp[0], -tp[1].bounds[2]))[1]
        part = (affinity.translate(pose0, _pivot_aligned(pose0, final_r)), final_r)
    thickness = inputs_r.thickness
    return {
        "jaw_right": as_trimesh(solid_r),
        "jaw_left": as_trimesh(solid_l.translate([dx, 0.0, 0.0])),
        "part_theta0": as_trimesh(part_solid(part[0], thickness)),
        "part_thetad": as_trimesh(part_solid(part[1], thickness)),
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
    """Write one GLB holding the closed grasp of every jaw style: nodes jaw_<side>_<style> (as the jaw files
    are named) and part_theta0, part_thetad (see assembly_meshes), in the frame of the jaw carrying A.

    pairs: {style: (right, left)} of (solid, JawInputs) pairs in the solved (canonical) frame.
    mirrored: the part was solved mirrored (a clockwise target); every mesh is mirrored in x
    and the jaws take their files' sides."""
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
