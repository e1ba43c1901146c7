"""Jobs of `jawgen serve`: one design per job, run in a worker process by `jawgen.pipeline.run`.

A job's id is a hash of its inputs (the part table, the uploaded mesh's content, the run options and the
jawgen version), so a second request for the same inputs finds the same folder and reuses its result. Every
path the server touches is named here from hashes: `<root>/jobs/<id>/input/` (part.json, the mesh),
`<root>/jobs/<id>/out/` (exactly what `jawgen design` writes, moved into place when complete),
`<root>/uploads/<hash><suffix>` and `<root>/uploads/<hash>-poses/` (pose pictures). Nothing a client sends
becomes a path.
"""
from __future__ import annotations

import base64
import hashlib
import io
import json
import math
import re
import shutil
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._version import __version__
from ..constants import tol
from ..mesh import mesh_input, pose_groups
from ..part import PartError, part_from_dict
from ..pipeline import run, write_json
from ..poses import CLUSTER_DEG, draw_poses, transitions

__all__ = ["MESH_SUFFIXES", "JOB_ID", "FILE_NAME", "JAW_OPTIONS", "MAX_POSE_PICTURES", "JobSpec",
           "content_hash", "job_table", "load_job_part", "prepare_input", "read_spec", "run_job",
           "check_table", "mesh_poses", "output_files", "zip_bytes", "report_figure", "scene_meshes",
           "finite_json"]

MESH_SUFFIXES = (".stl", ".obj", ".3mf", ".ply")
JOB_ID = re.compile(r"^[0-9a-f]{16}$")
FILE_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,99}$")
JAW_OPTIONS = ("both", "tips", "swept", "none")
MAX_POSE_PICTURES = 12


@dataclass(frozen=True)
class JobSpec:
    """What a job runs: the part table (part-file fields, JSON values), the uploaded mesh's hash and suffix
    (or empty), and the pipeline options of `jawgen design` (jaws, report, and `alternative`: the rank of the
    ranked design to build, as design.json's `rank` gives it; None builds the best whose jaws pass)."""

    table: dict
    mesh_hash: str = ""
    mesh_suffix: str = ""
    jaws: str = "both"
    report: bool = True
    alternative: int | None = None

    def job_id(self) -> str:
        """16 hex digits of the SHA-256 of the canonical JSON of every input (and the jawgen version)."""
        doc = {"table": self.table, "mesh": [self.mesh_hash, self.mesh_suffix], "jaws": self.jaws,
               "report": self.report, "alternative": self.alternative, "jawgen": __version__}
        text = json.dumps(doc, sort_keys=True, separators=(",", ":"), allow_nan=False)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def content_hash(data: bytes) -> str:
    """16 hex digits of the SHA-256 of an upload: its stored name."""
    return hashlib.sha256(data).hexdigest()[:16]


def job_table(spec: JobSpec) -> dict:
    """The table the loader reads in the job's input folder: a mesh part's `mesh` is the server's own file
    name."""
    table = dict(spec.table)
    if spec.mesh_hash:
        table["mesh"] = "mesh" + spec.mesh_suffix
    return table


def load_job_part(spec: JobSpec, input_dir: Path):
    """The Part of a job, read by the part loader with the mesh confined to the job's input folder. Raises
    PartError (naming the field) on bad input."""
    name = spec.table.get("name", "part")
    if not isinstance(name, str) or not FILE_NAME.match(name):
        raise PartError("name", f"{name!r}: a part name is letters, digits, '-', '_' or '.' (at most 100)")
    return part_from_dict(job_table(spec), name=name, base=input_dir, confine_mesh=True)


def prepare_input(spec: JobSpec, input_dir: Path, uploads: Path) -> None:
    """Write the job's input folder once: a copy of the mesh, then part.json (the spec) by a rename, last, so
    a folder with part.json is complete and a second request for the job never rewrites a file a worker
    reads."""
    if (input_dir / "part.json").is_file():
        return
    input_dir.mkdir(parents=True, exist_ok=True)
    if spec.mesh_hash:
        mesh = input_dir / ("mesh" + spec.mesh_suffix)
        shutil.copyfile(uploads / (spec.mesh_hash + spec.mesh_suffix), mesh.with_suffix(".tmp"))
        mesh.with_suffix(".tmp").replace(mesh)
    tmp = input_dir / "part.json.tmp"
    write_json(tmp, {"spec": {"table": spec.table, "mesh_hash": spec.mesh_hash,
                              "mesh_suffix": spec.mesh_suffix, "jaws": spec.jaws, "report": spec.report,
                              "alternative": spec.alternative}})
    tmp.replace(input_dir / "part.json")


def read_spec(input_dir: Path) -> JobSpec:
    """The JobSpec a job folder was made for (to resume a job after a server restart)."""
    return JobSpec(**json.loads((input_dir / "part.json").read_text())["spec"])


def run_job(spec: JobSpec, job_dir: str) -> dict:
    """Worker-process entry: load the part and run the pipeline of `jawgen design` into job_dir/out. Returns
    {"exit_code", "messages"} or {"error": {"field", "message"}} for bad input (a PartError does not survive
    pickling with its field, so it travels as a dict)."""
    job = Path(job_dir)
    try:
        part = load_job_part(spec, job / "input")
    except PartError as exc:
        return {"error": {"field": exc.field, "message": str(exc)}}
    try:
        res = run(part, job / "out", jaws=spec.jaws, report=spec.report, alternative=spec.alternative)
    except PartError as exc:   # an alternative beyond the ranked list
        return {"error": {"field": exc.field, "message": str(exc)}}
    summary = {"exit_code": res.exit_code, "messages": list(res.messages)}
    write_json(job / "result.json", summary)
    return summary


def check_table(spec: JobSpec, input_dir: Path) -> dict:
    """Validate a job's inputs with the loader (in a worker process: a mesh load can take a while); returns
    {"ok": True, "summary"} or {"error": {"field", "message"}}."""
    try:
        part = load_job_part(spec, input_dir)
    except PartError as exc:
        return {"error": {"field": exc.field, "message": str(exc)}}
    return {"ok": True, "summary": {"name": part.name, "units": part.units,
                                    "outline": part.outline.tolist(), "com": part.com.tolist()}}


def mesh_poses(mesh_file: str, pictures_dir: str, units: str) -> dict:
    """Worker-process entry for an uploaded mesh: its stable pose groups (most probable first, as `jawgen
    poses` lists them), each with its neighbours one roll away, and one picture per group
    (`poses.draw_poses`). `neighbours` is the pose's own list (a target angle names the edge as its position
    there, as `jawgen design --from-pose --to-pose --target-angle` does). Returns {"poses": [...]} or
    {"error": {"field", "message"}}."""
    path = Path(mesh_file)
    try:
        source = mesh_input({"mesh": path.name, "units": units}, path.parent, confine=True)
    except PartError as exc:
        field = "mesh" if exc.field in ("file", "mesh") else exc.field
        return {"error": {"field": field, "message": str(exc)}}
    groups = pose_groups(source.poses, CLUSTER_DEG)[:MAX_POSE_PICTURES]
    folder = Path(pictures_dir)
    if not all((folder / f"pose_{g['index']}.png").is_file() for g in groups):   # same upload: drawn once
        draw_poses(source, groups, folder, path.stem)
    nbrs = {}
    for t in transitions(source):
        nbrs.setdefault(t["from"], []).append(t["to"])
    shown = {g["index"] for g in groups}
    return {"poses": [{"index": int(g["index"]), "probability": round(float(g["probability"]), 6),
                       "picture": f"pose_{g['index']}.png",
                       "neighbours": [int(n) for n in source.poses[g["index"]].neighbours],
                       "targets": [int(t) for t in nbrs.get(g["index"], []) if t in shown] or
                       [int(t) for t in nbrs.get(g["index"], [])]} for g in groups]}


def output_files(out_dir: Path) -> list[str]:
    """The plain files of a job's output folder (what the CLI wrote), sorted."""
    if not out_dir.is_dir():
        return []
    return sorted(p.name for p in out_dir.iterdir() if p.is_file() and FILE_NAME.match(p.name))


def zip_bytes(out_dir: Path, folder_name: str) -> bytes:
    """The output folder as a zip (every file, under folder_name/, fixed dates: same inputs, same bytes)."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        for name in output_files(out_dir):
            info = zipfile.ZipInfo(f"{folder_name}/{name}", date_time=(2000, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            zf.writestr(info, (out_dir / name).read_bytes())
    return buf.getvalue()


_FIGURE = re.compile(r'<h2 id="(?P<id>[a-z]+)">.*?<img[^>]*src="data:(?P<mime>image/(?:png|gif));base64,'
                     r'(?P<data>[A-Za-z0-9+/=]+)"', re.S)


def report_figure(report_html: str, section: str) -> tuple[str, bytes] | None:
    """(mime, bytes) of the first picture in the report's section `section` (graph, grasp, inputs), as
    report.py drew it, or None."""
    for m in _FIGURE.finditer(report_html):
        if m.group("id") == section:
            return m.group("mime"), base64.b64decode(m.group("data"))
    return None


def scene_meshes(out_dir: Path, style: str) -> dict:
    """{name: float32 triangle soup (n, 3, 3) in mm} for the 3D view of one jaw style: both jaws at closure
    and the part at θ = 0 and θd, from the files the CLI wrote. assembly.glb holds the grasp for one style
    (the last built) with the left jaw shifted beside the right; the jaws' files share each side's frame in
    both styles, so the other style's left jaw takes the same shift. Without assembly.glb (a part solved
    mirrored) the jaws are shown in their own frames."""
    import trimesh  # costs seconds: only the 3D view needs it

    def soup(mesh):
        return np.asarray(mesh.triangles, dtype=np.float32)

    out = {}
    jaws = {side: out_dir / f"jaw_{side}_{style}.stl" for side in ("right", "left")}
    glb = out_dir / "assembly.glb"
    shift = np.zeros(3)
    if glb.is_file():
        scene = trimesh.load(glb, force="scene")
        placed = {}
        for node in scene.graph.nodes_geometry:
            transform, geom = scene.graph[node]
            placed[geom] = scene.geometry[geom].copy().apply_transform(transform)
        for name in ("part_theta0", "part_thetad"):
            if name in placed:
                out[name] = soup(placed[name])
        for other in ("swept", "tips"):
            ref = out_dir / f"jaw_left_{other}.stl"
            if "jaw_left" in placed and ref.is_file() and _same_mesh(trimesh.load(ref), placed["jaw_left"]):
                shift = placed["jaw_left"].bounds[0] - trimesh.load(ref).bounds[0]
                break
    for side, path in jaws.items():
        if path.is_file():
            mesh = trimesh.load(path)
            if side == "left":
                mesh.apply_translation(shift)
            out[f"jaw_{side}"] = soup(mesh)
    return out


def _same_mesh(a, b) -> bool:
    """Whether b is a (translated) copy of a: the assembly's left jaw is the style's jaw file, shifted."""
    return len(a.faces) == len(b.faces) and bool(
        (abs((a.bounds[1] - a.bounds[0]) - (b.bounds[1] - b.bounds[0])) < tol.folder_same_geometry).all())


def finite_json(value, depth: int = 0) -> bool:
    """Whether a decoded JSON value is plain data a part table may hold (finite numbers, no deep nesting)."""
    if depth > 6:
        return False
    if isinstance(value, float):
        return math.isfinite(value)
    if isinstance(value, dict):
        return len(value) <= 64 and all(isinstance(k, str) and len(k) <= 64 and finite_json(v, depth + 1)
                                        for k, v in value.items())
    if isinstance(value, list):
        return len(value) <= 10000 and all(finite_json(v, depth + 1) for v in value)
    if isinstance(value, str):
        return len(value) < 4096
    return value is None or isinstance(value, (bool, int))
