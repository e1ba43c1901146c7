"""Check a design folder written by `jawgen design` (`jawgen check out/<part>/`), file by file.

design.json lists every other file the design wrote with its SHA-256 (`sha256`); each file is compared with it
and a file that is missing or differs is named with how it differs (missing, unreadable, not watertight, or
its geometry: the largest distance between the surface rebuilt from design.json and the surface found). The
jaw files as found are checked again (watertight, one consistent winding, 3D clearance to the part over the
trajectory, the tips' contact points on the surface; each 3MF read back with trimesh: watertight, the volume
of its STL; each DXF read back with ezdxf: audit clean, the layers jawgen writes present), and so are the jaws
rebuilt from design.json (clearance, B/B' first touch, table gap, wall, tool radius, mesh). A `--sweep 3d`
folder (design.json `sweep` "3d") rebuilds its swept jaws from the 3D sweep of the mesh design.json records
(`part_mesh`), and measures the files' 3D clearance against that mesh. A folder without hashes (written before
jawgen recorded them) fails, named as such: `--rebuild` checks it the older way (rebuild from design.json,
compare volumes).
"""
from __future__ import annotations

import hashlib
import json
from pathlib import Path

import manifold3d
import numpy as np
import shapely

from . import checks as chk
from .cad import profiles, solids, sweep3d
from .cad.build import jaw_inputs, swept_jaw_3d, trimmed_pair
from .cad.export import dxf_layers, read_3mf
from .constants import tol
from .environment import __version__
from .grasp.search import design_from_tips
from .part import part_from_dict

__all__ = ["CONTACT_TOL_MM", "SAME_GEOMETRY_MM", "SAME_VOLUME_REL", "FolderError", "check_folder",
           "hausdorff_mm", "surface_distance"]

#: geometry that moved less than this (mm) between the rebuilt and the found surface counts as the same
SAME_GEOMETRY_MM = tol.folder_same_geometry
#: tolerance (mm) of the contact check: a tip's contact point as far from the found surface as from the
#: rebuilt one
CONTACT_TOL_MM = tol.folder_contact
#: a 3MF's volume and its STL's agree to this fraction: both round the same solid's vertices (the STL to
#: float32, the 3MF to its decimal text), which moves the volume by ~1e-7 of itself (measured on the lever:
#: 1.1e-7)
SAME_VOLUME_REL = tol.folder_same_volume_rel


class FolderError(ValueError):
    """The folder is not one `check_folder` can check (no feasible design in its design.json, no jaw files, a
    design.json that is not JSON): bad input, exit 2 on the command line.  The message names the fix."""


class _Unreadable(ValueError):
    """A jaw file no reader could read (the message says why); named by its hash check."""


def surface_distance(points, vertices, faces) -> np.ndarray:
    """Distance (mm) from each of the (N, 3) `points` to the triangle surface (`vertices` (V, 3), `faces`
    (F, 3)).

    Exact point-to-triangle distances (trimesh's closest point on a triangle), evaluated only for the
    triangles that can be nearest: those whose bounding sphere (about the centroid) comes within the nearest
    vertex's distance."""
    # scipy.spatial and trimesh cost seconds at CLI start-up
    from scipy.spatial import cKDTree
    from trimesh.triangles import closest_point

    points, tri = np.asarray(points, float), np.asarray(vertices, float)[np.asarray(faces)]
    centroids = tri.mean(axis=1)
    radius = np.max(np.linalg.norm(tri - centroids[:, None, :], axis=2), axis=1)
    bound, _ = cKDTree(np.asarray(vertices, float)).query(points)
    out = np.full(len(points), np.inf)
    for lo in range(0, len(points), 128):                 # blocks keep the (points x triangles) tables small
        blk = np.arange(lo, min(lo + 128, len(points)))
        gap = np.linalg.norm(points[blk, None, :] - centroids[None, :, :], axis=2) - radius[None, :]
        pi, ti = np.nonzero(gap <= bound[blk, None] + tol.coincident)
        pi = blk[pi]
        d = np.linalg.norm(closest_point(tri[ti], points[pi]) - points[pi], axis=1)
        np.minimum.at(out, pi, d)
    return out


def hausdorff_mm(a, b) -> float:
    """Largest distance (mm) between two triangle surfaces a = (vertices, faces) and b, measured both ways at
    the vertices and face centroids of each."""
    def samples(v, f):
        v = np.asarray(v, float)
        return np.vstack([v, v[np.asarray(f)].mean(axis=1)])
    return float(max(surface_distance(samples(*a), *b).max(), surface_distance(samples(*b), *a).max()))


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _rebuilt(doc, stems, folder: Path) -> dict:
    """What design.json rebuilds: {"part", "mirrored", "traj", "jaws": {file stem: jaw}} with, for each jaw
    file stem (jaw_<side>_<style>) in `stems`, the canonical side, profile, solid and inputs and the
    file-frame solid and profile.  A design folder may come from anyone: a `mesh` its part_input names must
    lie inside `folder` (as a batch's part files and the web tool's uploads are confined, docs/meshes.md "Mesh
    paths")."""
    part = part_from_dict(doc["part_input"], name=doc["part"], base=folder, confine_mesh=True)
    design = design_from_tips(part, doc["tips"])
    inputs = jaw_inputs(design)
    mirrored = bool(part.geometry.mirrored)
    # the swept jaws were cut from the mesh's 3D sweep
    cut_3d = doc.get("sweep") == "3d" and "part_mesh" in doc
    if cut_3d:
        rec = doc["part_mesh"]
        mesh = (np.asarray(rec["vertices"], np.float64).reshape(-1, 3), np.asarray(rec["faces"], np.int64))
    else:
        mesh = sweep3d.planar_mesh(part)
    prisms = None                                 # the mesh's prism cover: one for both 3D jaws
    jaws = {}
    for style in ("tips", "swept"):
        make = profiles.tips_profile if style == "tips" else profiles.swept_profile
        made = {}
        for side in ("right", "left"):
            out_side = {"right": "left", "left": "right"}[side] if mirrored else side
            if f"jaw_{out_side}_{style}" in stems:
                made[side] = make(inputs[side])
        # jaws that would meet at θd were trimmed clear of each other when they were written
        if len(made) == 2:
            made["right"], made["left"], _, _ = trimmed_pair(design, made["right"], made["left"])
        for side, prof in made.items():
            out_side = {"right": "left", "left": "right"}[side] if mirrored else side
            if cut_3d and style == "swept":
                solid, _, prisms = swept_jaw_3d(design, side, prof, inputs[side], mesh, prisms)
            else:
                solid = solids.jaw_solid(prof, inputs[side])
            jaws[f"jaw_{out_side}_{style}"] = {
                "side": side, "style": style, "profile": prof, "solid": solid, "inputs": inputs[side],
                "file_solid": solids.mirror_x(solid) if mirrored else solid,
                "file_profile": profiles.mirror_profile(prof) if mirrored else prof}
    return {"part": part, "design": design, "mirrored": mirrored, "traj": design.best.traj, "jaws": jaws,
            "mesh_planar": mesh}


def _mesh_of(solid):
    m = solids.to_trimesh(solid)
    return np.asarray(m.vertices, float), np.asarray(m.faces, np.int64)


def _read_mesh(path: Path):
    """(vertices, faces) of one jaw file (STL, or the first object of a 3MF); raises ValueError when
    unreadable."""
    # here: trimesh costs seconds at CLI start-up
    import trimesh

    try:
        if path.suffix == ".3mf":
            objs = read_3mf(path)
            v, f = next(iter(objs.values()))
            mesh = trimesh.Trimesh(v, f, process=False)
        else:
            mesh = trimesh.load(path, force="mesh")
    except Exception as exc:  # noqa: BLE001 - any reader failure means the same to the user: unreadable
        raise _Unreadable(f"unreadable ({type(exc).__name__}: {exc})") from exc
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise _Unreadable("unreadable (no triangles in it)")
    mesh.merge_vertices()
    return mesh


def _read_dxf_ring(path: Path) -> np.ndarray:
    """(N, 2) vertices of the outer PROFILE polyline of a jaw DXF (x, z mm); raises ValueError when
    unreadable."""
    # here: ezdxf costs half a second at CLI start-up
    import ezdxf

    try:
        doc = ezdxf.readfile(path)
        rings = [np.asarray([(p[0], p[1]) for p in e.get_points("xy")], float)
                 for e in doc.modelspace().query('LWPOLYLINE[layer=="PROFILE"]')]
    except Exception as exc:  # noqa: BLE001 - any reader failure means the same to the user: unreadable
        raise _Unreadable(f"unreadable ({type(exc).__name__}: {exc})") from exc
    if not rings or len(rings[0]) < 3:
        raise _Unreadable("unreadable (no closed PROFILE polyline in it)")
    return rings[0]


def _differs(path: Path, rebuilt) -> str:
    """How a jaw file that does not match its recorded hash differs (a phrase), or "its bytes differ"."""
    stem = path.stem
    jaw = rebuilt["jaws"].get(stem)
    if path.suffix in (".stl", ".3mf"):
        mesh = _read_mesh(path)
        if not mesh.is_watertight:
            return "not watertight (the file was cut or edited)"
        if jaw is None:
            return "its bytes differ"
        d = hausdorff_mm((mesh.vertices, mesh.faces), _mesh_of(jaw["file_solid"]))
    elif path.suffix == ".dxf" and jaw is not None:
        ring = _read_dxf_ring(path)
        d = float(shapely.Polygon(ring).hausdorff_distance(jaw["file_profile"].polygon.exterior))
        d = max(d, float(shapely.LinearRing(ring).hausdorff_distance(jaw["file_profile"].polygon.exterior)))
    else:
        return "its bytes differ from what jawgen wrote"
    if d <= SAME_GEOMETRY_MM:
        return f"its bytes differ, its geometry does not (largest distance {d:.2g} mm to the rebuilt surface)"
    return f"moved/changed geometry: largest distance {d:.4g} mm between the rebuilt and the found surface"


def _file_checks(folder: Path, name: str, rebuilt) -> list:
    """Checks of one jaw mesh as found: watertight and consistently wound, 3D clearance to the part over the
    trajectory, and each tip's contact point as near the found surface as the rebuilt one."""
    jaw = rebuilt["jaws"][Path(name).stem]
    label = f"{name} (as found)"
    mesh = _read_mesh(folder / name)
    out = [
        chk.Check(
            "file_mesh",
            bool(mesh.is_watertight and mesh.is_winding_consistent),
            None,
            None,
            {"label": label, "file": name},
            f"{name}: watertight {mesh.is_watertight}, winding consistent {mesh.is_winding_consistent}",
        )
    ]
    if not mesh.is_watertight:
        return out
    V, F = np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int64)
    if rebuilt["mirrored"]:                       # the file is the mirror image of the jaw that was solved
        V, F = V * np.array([-1.0, 1.0, 1.0]), F[:, ::-1]
    solid = manifold3d.Manifold(manifold3d.Mesh(vert_properties=V.astype(np.float32),
                                                tri_verts=F.astype(np.uint32)))
    inputs, traj = jaw["inputs"], rebuilt["traj"]
    clear = chk.check_clearance_3d(
        solid, rebuilt["mesh_planar"], traj, jaw["side"], np.linspace(0.0, traj.theta_d, 31),
        inputs.spec.clearance, teeth=jaw["profile"].teeth, spec=inputs.spec, label=label)
    out.append(clear)
    ref = _mesh_of(jaw["solid"])
    for tip in inputs.tips:
        p = np.array([[tip.contact[0], 0.0, tip.contact[1]]])
        found, want = float(surface_distance(p, V, F)[0]), float(surface_distance(p, *ref)[0])
        ok = abs(found - want) <= CONTACT_TOL_MM
        out.append(
            chk.Check(
                "file_contact",
                ok,
                found,
                want,
                {"label": label, "tip": tip.name},
                f"{name}: tip {tip.name}'s contact point is {found:.4g} mm from the found surface "
                f"(rebuilt: {want:.4g} mm)" + ("" if ok else ": the tip is not where the design puts it"),
            )
        )
    return out


def _hash_checks(folder: Path, doc, rebuilt) -> list:
    """One check per recorded file: present, and its SHA-256 as recorded (else how it differs)."""
    out = []
    for name, digest in sorted(doc["sha256"].items()):
        path = folder / name
        if not path.is_file():
            ok, msg = False, f"{name}: missing"
        elif _sha256(path) == digest:
            ok, msg = True, f"{name}: as written (SHA-256 matches)"
        else:
            try:
                how = _differs(path, rebuilt)
            except _Unreadable as exc:
                how = str(exc)
            ok, msg = False, f"{name}: {how}"
        out.append(chk.Check("file_hash", ok, None, None, {"file": name}, msg))
    return out


def _volume_checks(folder: Path, rebuilt, written) -> list:
    """The older comparison (`--rebuild`): each STL's mesh checks and its volume against the rebuilt
    solid's."""
    # here: trimesh costs seconds at CLI start-up
    import trimesh

    out = []
    for stem, jaw in rebuilt["jaws"].items():
        stl = folder / f"{stem}.stl"
        if not stl.is_file():
            continue
        label = f"{jaw['side'] if not rebuilt['mirrored'] else stem.split('_')[1]} jaw ({jaw['style']})"
        mesh = trimesh.load(stl, force="mesh")
        mesh.merge_vertices()
        vol_file, vol_built = float(mesh.volume), float(solids.to_trimesh(jaw["solid"]).volume)
        same = abs(vol_file - vol_built) <= tol.folder_stl_volume_rel * max(vol_built, 1.0)
        msg = (f"{stl.name}: watertight {mesh.is_watertight}, winding {mesh.is_winding_consistent}, volume "
               f"{vol_file:.3f} mm³ (rebuilt from design.json: {vol_built:.3f} mm³)")
        if not same and written != __version__:
            msg += (
                f"; the folder was written by {'jawgen ' + written if written else 'an older jawgen'} and "
                f"rebuilt by jawgen {__version__}, whose jaws may differ: re-run `jawgen design` to "
                f"compare like with like"
            )
        out.append(
            chk.Check(
                "file_matches_design",
                bool(same and mesh.is_watertight and mesh.is_winding_consistent),
                vol_file,
                vol_built,
                {"label": label, "file": stl.name},
                msg,
            )
        )
    if not out:
        raise FolderError(f"no jaw files (jaw_*_*.stl) in {folder}")
    return out


def _read_design(folder: Path) -> dict:
    """The folder's design.json as a dict; FolderError when it is missing or not a JSON object."""
    path = folder / "design.json"
    if not path.is_file():
        raise FolderError(f"no design.json in {folder}; run `jawgen design PART -o {folder}`")
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise FolderError(f"{path} is not a JSON file jawgen wrote ({exc}); re-run `jawgen design`") from exc
    if not isinstance(doc, dict):
        raise FolderError(f"{path} holds no JSON object; re-run `jawgen design`")
    return doc


def _threemf_checks(folder: Path, name: str) -> list:
    """A jaw 3MF as found, read back (its first object, cad.export.read_3mf: trimesh's own 3MF reader needs
    lxml) as a trimesh mesh: watertight, of the volume of its STL (mm³)."""
    mesh = _read_mesh(folder / name)
    stl = folder / f"{Path(name).stem}.stl"
    vol_stl = None
    if stl.is_file():
        try:
            vol_stl = float(_read_mesh(stl).volume)
        except _Unreadable:                  # the STL's own checks name it
            vol_stl = None
    vol = float(mesh.volume)
    same = vol_stl is None or abs(vol - vol_stl) <= SAME_VOLUME_REL * max(abs(vol_stl), 1.0)
    msg = (f"{name}: watertight {mesh.is_watertight}, volume {vol:.3f} mm³"
           + (f" (its STL: {vol_stl:.3f} mm³)" if vol_stl is not None else " (no readable STL beside it)"))
    if not same:
        msg += ": the 3MF and the STL are not the same jaw"
    return [chk.Check("file_3mf", bool(mesh.is_watertight and same), vol, vol_stl,
                      {"label": f"{name} (as found)", "file": name}, msg)]


def _dxf_checks(folder: Path, name: str, rebuilt) -> list:
    """A jaw DXF as found, read back with ezdxf: `ezdxf audit` finds no error, and every layer jawgen writes
    for this jaw (cad.export.dxf_layers) is in its layer table."""
    # here: ezdxf costs half a second at CLI start-up
    import ezdxf

    jaw = rebuilt["jaws"][Path(name).stem]
    try:
        doc = ezdxf.readfile(folder / name)
        auditor = doc.audit()
    except Exception as exc:  # noqa: BLE001 - any reader failure means the same to the user: unreadable
        raise _Unreadable(f"unreadable ({type(exc).__name__}: {exc})") from exc
    errors = [f"{e.message}" for e in auditor.errors]
    want = [layer.name for layer in dxf_layers(jaw["file_profile"], rebuilt["part"].gripper.interface)]
    have = {layer.dxf.name.upper() for layer in doc.layers}
    missing = [n for n in want if n.upper() not in have]
    ok = not errors and not missing
    msg = (f"{name}: ezdxf audit "
           f"{'clean' if not errors else f'{len(errors)} error(s): ' + '; '.join(errors[:3])}")
    msg += f", layers {', '.join(want)} " + ("present" if not missing else f"missing: {', '.join(missing)}")
    return [chk.Check("file_dxf", ok, float(len(errors) + len(missing)), 0.0,
                      {"label": f"{name} (as found)", "file": name}, msg)]


def check_folder(folder, *, rebuild: bool = False) -> chk.CheckReport:
    """The checks of a design folder written by `jawgen design` (see the module docstring), as one frozen
    CheckReport (`ok`, `checks`; `to_dict()` is `jawgen check --json`).

    Plain: each file against its SHA-256 in design.json (else how it differs), the jaw STLs as found (mesh, 3D
    clearance, tip contacts), each jaw 3MF (watertight, the volume of its STL) and DXF (audit clean, the
    layers jawgen writes), and the jaws rebuilt from design.json (every check of `checks.run_checks`).
    rebuild: the older check (rebuild from design.json, compare the STL volumes), for folders written without
    file hashes. Raises FolderError (bad input) when the folder holds no feasible design or no jaw files, and
    PartError when design.json's part is not valid (a `mesh` outside the folder included)."""
    folder = Path(folder)
    doc = _read_design(folder)
    if not doc.get("feasible"):
        raise FolderError(f"{folder}/design.json holds no feasible design (reasons: {doc.get('reasons')})")
    written = doc.get("jawgen_version")                   # absent before jawgen recorded it
    if "sha256" not in doc and not rebuild:
        by = f"jawgen {written}" if written else "an older jawgen"
        return chk.CheckReport.of(
            [
                chk.Check(
                    "file_hashes",
                    False,
                    None,
                    None,
                    {"file": "design.json"},
                    f"design.json: written by {by}, which recorded no file hashes, so the files cannot be "
                    f"compared with what it wrote: run `jawgen check --rebuild {folder}` (rebuild and "
                    "compare volumes) or re-run `jawgen design`",
                )
            ]
        )
    names = set(doc["sha256"]) if "sha256" in doc else {p.name for p in folder.glob("jaw_*_*.stl")}
    rebuilt = _rebuilt(doc, {Path(n).stem for n in names if n.startswith("jaw_")}, folder)
    reports = [chk.run_checks(j["profile"], j["solid"], j["inputs"],
                              label=f"{stem.split('_')[1]} jaw ({j['style']})")
               for stem, j in rebuilt["jaws"].items()]
    if rebuild:
        reports.append(chk.CheckReport.of(_volume_checks(folder, rebuilt, written)))
    else:
        reports.append(chk.CheckReport.of(_hash_checks(folder, doc, rebuilt)))
        for name in sorted(doc["sha256"]):
            if name.endswith(".stl") and Path(name).stem in rebuilt["jaws"] and (folder / name).is_file():
                try:
                    reports.append(chk.CheckReport.of(_file_checks(folder, name, rebuilt)))
                except _Unreadable:              # named by its hash check already
                    continue
        reports.append(chk.CheckReport.of(_exchange_file_checks(folder, sorted(doc["sha256"]), rebuilt)))
    return chk.merge_reports(reports)


def _exchange_file_checks(folder: Path, names, rebuilt) -> list:
    """The 3MF and DXF checks of the jaw files among `names` that are present and readable (one that is not is
    named by its hash check already)."""
    out = []
    for name in names:
        if Path(name).stem not in rebuilt["jaws"] or not (folder / name).is_file():
            continue
        try:
            if name.endswith(".3mf"):
                out += _threemf_checks(folder, name)
            elif name.endswith(".dxf"):
                out += _dxf_checks(folder, name, rebuilt)
        except _Unreadable:
            continue
    return out
