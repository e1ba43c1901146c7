"""STEP files read with OCP (OpenCASCADE): the shape, and its tessellation as a triangle mesh (jawgen issue
18).

A part file may name a STEP file as its mesh (`mesh = "part.step"`); `jawgen.mesh.load_mesh` hands files
ending in .step/.stp to `load_step`, which tessellates the shape at STEP_CHORDAL_TOL and returns the mesh the
mesh parts' path (poses, projection, --sweep 3d) takes from there. The jaws' STEP files are read back here too
(tests).

OCP is the optional `[cad]` extra (`pip install -e '.[cad]'`, the cadquery-ocp-novtk wheel) and is imported
only inside these functions.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .constants import tol
from .errors import MissingExtra

__all__ = ["STEP_SUFFIXES", "STEP_CHORDAL_TOL", "STEP_ANGULAR_TOL", "require_ocp", "read_step_shape",
           "shape_mesh", "load_step"]

#: file names the mesh loader reads as STEP
STEP_SUFFIXES = (".step", ".stp")
#: mm, largest distance of a tessellation's chord (and facet) from the exact surface: 10 µm, below the
#: tolerance of a machined part; a 16 mm boss gets 63 segments, the shipped STL's 64
STEP_CHORDAL_TOL = tol.step_chordal
#: rad, largest angle between the normals of neighbouring facets (a loose bound: the chordal one governs)
STEP_ANGULAR_TOL = tol.step_angular


def require_ocp(what: str):
    """Import OCP (its messages on stdout limited to failures), or raise MissingExtra (a ModuleNotFoundError)
    whose name and message say how to install it (what: what needs it)."""
    try:
        from OCP.Message import Message, Message_Gravity
    except ModuleNotFoundError as exc:
        raise MissingExtra(what, "cad", "OCP") from exc
    # OCCT's progress chatter on stdout: failures only
    for printer in Message.DefaultMessenger_s().Printers():
        printer.SetTraceLevel(Message_Gravity.Message_Fail)


def read_step_shape(path):
    """The shape (OCP TopoDS_Shape, lengths in mm whatever the file's unit) of a STEP file.

    Raises ValueError naming the file when OCP cannot read it or it holds no solid."""
    require_ocp("reading a STEP file")
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.STEPControl import STEPControl_Reader
    from OCP.TopAbs import TopAbs_SOLID
    from OCP.TopExp import TopExp_Explorer

    path = Path(path)
    reader = STEPControl_Reader()
    if reader.ReadFile(str(path)) != IFSelect_RetDone:
        raise ValueError(f"mesh: could not read {path.name!r} as STEP; give an AP203/AP214/AP242 file")
    reader.TransferRoots()
    shape = reader.OneShape()
    if shape.IsNull() or not TopExp_Explorer(shape, TopAbs_SOLID).More():
        raise ValueError(f"mesh: {path.name!r} holds no solid; export the part as a closed solid")
    return shape


def shape_mesh(shape, chordal_tol: float = STEP_CHORDAL_TOL, angular_tol: float = STEP_ANGULAR_TOL):
    """(vertices (N, 3) float64 mm, faces (M, 3) int64) of a shape's faces tessellated by BRepMesh within
    chordal_tol (mm) and angular_tol (rad) of the exact surfaces; triangles wound outwards, the vertices of
    neighbouring faces merged where they coincide to 1e-9 mm."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepMesh import BRepMesh_IncrementalMesh
    from OCP.TopAbs import TopAbs_FACE, TopAbs_REVERSED
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopLoc import TopLoc_Location
    from OCP.TopoDS import TopoDS

    BRepMesh_IncrementalMesh(shape, chordal_tol, False, angular_tol, False).Perform()
    verts, tris, count = [], [], 0
    explorer = TopExp_Explorer(shape, TopAbs_FACE)
    while explorer.More():
        face = TopoDS.Face(explorer.Current())
        location = TopLoc_Location()
        mesh = BRep_Tool.Triangulation_s(face, location)
        explorer.Next()
        if mesh is None:
            continue
        transform = location.Transformation()
        points = np.array([[p.X(), p.Y(), p.Z()] for p in
                           (mesh.Node(i).Transformed(transform) for i in range(1, mesh.NbNodes() + 1))])
        faces = np.array([mesh.Triangle(i).Get() for i in range(1, mesh.NbTriangles() + 1)],
                         dtype=np.int64) - 1
        if face.Orientation() == TopAbs_REVERSED:  # the triangulation follows the surface's own normal
            faces = faces[:, ::-1]
        verts.append(points)
        tris.append(faces + count)
        count += len(points)
    if not verts:
        raise ValueError("mesh: the STEP shape has no faces to tessellate")
    vertices, faces = np.vstack(verts), np.vstack(tris)
    # faces meet in shared edges whose nodes BRepMesh places identically: merge them (rounded keys,
    # tol.step_node_merge)
    keys = np.round(vertices / tol.step_node_merge).astype(np.int64)
    _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    return vertices[first], inverse.reshape(-1)[faces]


def load_step(path, scale: float = 1.0, chordal_tol: float = STEP_CHORDAL_TOL):
    """A STEP file's solid as a trimesh.Trimesh tessellated within chordal_tol (mm), in file units of `scale`
    mm each (vertices in mm / scale): the caller (`jawgen.mesh.load_mesh`) multiplies by scale, so the result
    is the solid in mm. A STEP file carries its own length unit; OCP reads every file in mm."""
    import trimesh

    vertices, faces = shape_mesh(read_step_shape(path), chordal_tol)
    return trimesh.Trimesh(vertices=vertices / scale, faces=faces, process=False)
