"""The Starlette application of `jawgen serve` (optional extra: pip install -e '.[web]').

starlette, uvicorn and asyncio are imported inside the functions that build and run the app (`create_app`,
`serve`, the route builders; `require_web` says which extra is missing), not at the top of this module: the
CLI's command table imports it, and every `jawgen` command would otherwise load a web framework it does not
use.

Routes (JSON unless noted; every error is a 4xx JSON {"error", "field"?}, never a traceback):
  GET  /                          the page (static/index.html, app.js, app.css: no request leaves the server)
  GET  /api/parts                 the shipped parts;  GET /api/parts/{name}: one part's table
  POST /api/partfile              body: a part file (TOML) -> its table (parsed, not yet validated)
  POST /api/mesh?units=U          body: a mesh (STL/OBJ/3MF/PLY; ?filename= gives the suffix) -> its poses
  GET  /api/mesh/{hash}/{picture} a pose picture (PNG)
  POST /api/validate              {"table", "mesh"?} -> the loader's verdict (PartError: field and message)
  POST /api/jobs                  {"table", "mesh"?, "jaws"?, "report"?} -> {"id", "state"} (same inputs,
                                  same id)
  GET  /api/jobs/{id}             state (queued/running/done/failed), design.json, checks.json, files
  GET  /api/jobs/{id}/files/{f}   a file of the job's output; .../figure/{graph|grasp|inputs}: a figure
  GET  /api/jobs/{id}/scene/{style}  the 3D view's triangles;  GET /api/jobs/{id}/zip: the output folder
"""
from __future__ import annotations

import base64
import concurrent.futures
import contextlib
import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import MissingExtra, PartError
from . import jobs as job_model  # the job model and a worker's work (the name `jobs` is the Jobs pool here)

if TYPE_CHECKING:  # annotations only: starlette (the [web] extra) is imported where the app is built
    from starlette.applications import Starlette
    from starlette.requests import Request

__all__ = ["Settings", "BadRequest", "Jobs", "require_web", "spec_from", "shipped_parts", "parse_toml",
           "create_app", "serve"]

STATIC = Path(__file__).parent / "static"
MB = 1 << 20


@dataclass(frozen=True)
class Settings:
    """Server settings: the state folder (job and upload folders live only there), the upload limit (bytes),
    the worker processes, the folder of shipped parts."""

    root: Path
    max_upload: int = 20 * MB
    workers: int = 2
    parts_dir: Path | None = None


def require_web() -> None:
    """Import the [web] extra's libraries (starlette, uvicorn), or raise MissingExtra naming the extra.

    They are imported here and in the functions that build and run the app, never when this module is
    imported: the CLI's command table imports it, and `jawgen design` should not load a web framework and
    asyncio (~0.06-0.09 s of CPU at every start, issue 19 item 4)."""
    try:
        import starlette.applications  # noqa: F401
    except ImportError as exc:
        raise MissingExtra("`jawgen serve`", "web", "starlette") from exc
    try:
        import uvicorn  # noqa: F401
    except ImportError as exc:
        raise MissingExtra("`jawgen serve`", "web", "uvicorn") from exc


class BadRequest(Exception):
    """A 4xx with a message (and the part field it concerns, when there is one): status_code and detail as
    starlette's HTTPException has them, so that one handler answers both (`create_app`)."""

    def __init__(self, message: str, status: int = 400, field: str | None = None):
        super().__init__(message)
        self.status_code, self.detail, self.field = status, message, field


class Jobs:
    """The server's jobs: a process pool and the futures of the jobs running in it, keyed by job id."""

    def __init__(self, settings: Settings):
        import multiprocessing  # where the pool is made: the CLI's start-up does not load it

        self.settings = settings
        self.root = Path(settings.root).resolve()
        (self.root / "jobs").mkdir(parents=True, exist_ok=True)
        (self.root / "uploads").mkdir(parents=True, exist_ok=True)
        self.pool = concurrent.futures.ProcessPoolExecutor(
            max_workers=settings.workers, mp_context=multiprocessing.get_context("spawn"))
        self.futures: dict[str, concurrent.futures.Future] = {}
        self.started: dict[str, float] = {}

    def folder(self, job_id: str) -> Path:
        if not job_model.JOB_ID.match(job_id):
            raise BadRequest("no such job: a job id is 16 hex digits", 404)
        return self.root / "jobs" / job_id

    async def call(self, fn, *args):
        import asyncio  # the event loop's module: loaded with starlette, only where the app runs

        return await asyncio.wrap_future(self.pool.submit(fn, *args))

    def submit(self, spec: job_model.JobSpec) -> str:
        """Start the job for spec unless it ran or runs already (no await in here: the check and the insert
        are atomic on the event loop)."""
        job_id = spec.job_id()
        folder = self.folder(job_id)
        if (folder / "out" / "design.json").is_file() or job_id in self.futures:
            return job_id
        job_model.prepare_input(spec, folder / "input", self.root / "uploads")
        self.started[job_id] = time.monotonic()
        self.futures[job_id] = self.pool.submit(job_model.run_job, spec, str(folder))
        return job_id

    def state(self, job_id: str) -> dict:
        folder = self.folder(job_id)
        fut = self.futures.get(job_id)
        if fut is not None and fut.done():
            try:
                res = fut.result()
            except Exception as exc:  # a worker that died or an internal error: say so, keep serving
                return {"state": "failed", "error": f"internal error: {type(exc).__name__}: {exc}"}
            if "error" in res:
                return {"state": "failed", **res}
        if (folder / "out" / "design.json").is_file():
            return {"state": "done"}
        if fut is None:
            if not (folder / "input" / "part.json").is_file():
                raise BadRequest("no such job (it may belong to another server's folder)", 404)
            self.submit(job_model.read_spec(folder / "input"))          # the server restarted: run it again
            fut = self.futures[job_id]
        elapsed = time.monotonic() - self.started.get(job_id, time.monotonic())
        return {"state": "running" if fut.running() else "queued", "elapsed_s": round(elapsed, 1)}


# -------------------------------------------------------------------------------------------- helpers

async def body(request: Request, limit: int) -> bytes:
    """The request body, refused with 413 past `limit` bytes (counted while reading, not only from the
    header). A body up to 4 x limit is read to its end and dropped first, so that the client, still sending,
    gets the 413 rather than a reset connection; a larger one is cut off."""
    too_large = BadRequest(f"upload too large: the limit is {limit / MB:g} MB (--max-upload-mb)", 413)
    declared = request.headers.get("content-length")
    if declared is not None and (not declared.isdigit() or int(declared) > 4 * limit):
        raise too_large
    chunks, size = [], 0
    async for chunk in request.stream():
        size += len(chunk)
        if size > 4 * limit:
            break
        if size <= limit:
            chunks.append(chunk)
    if size > limit:
        raise too_large
    return b"".join(chunks)


async def json_body(request: Request, limit: int) -> dict:
    try:
        doc = json.loads(await body(request, limit))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise BadRequest(f"the request is not JSON: {exc}") from exc
    if not isinstance(doc, dict):
        raise BadRequest("the request must be a JSON object")
    return doc


def spec_from(doc: dict, jobs: Jobs) -> job_model.JobSpec:
    """The JobSpec of a request {"table", "mesh"?, "jaws"?, "report"?}; a table naming a mesh path is
    refused."""
    table = doc.get("table")
    if not isinstance(table, dict) or not job_model.finite_json(table):
        raise BadRequest("`table` must be a part table (a JSON object of part-file fields)", field="file")
    if "mesh" in table:
        raise BadRequest("mesh: a path from the page is never opened; upload the mesh file instead (POST "
                         "/api/mesh) and pass the id it returns as `mesh`", field="mesh")
    mesh = doc.get("mesh") or ""
    suffix = ""
    if mesh:
        if not isinstance(mesh, str) or not job_model.JOB_ID.match(mesh):
            raise BadRequest("`mesh` must be the id the mesh upload returned", field="mesh")
        found = [s for s in job_model.MESH_SUFFIXES if (jobs.root / "uploads" / (mesh + s)).is_file()]
        if not found:
            raise BadRequest("no uploaded mesh with that id: upload it again", 404, field="mesh")
        suffix = found[0]
    jaws = doc.get("jaws", "both")
    if jaws not in job_model.JAW_OPTIONS:
        raise BadRequest(f"`jaws` must be one of {', '.join(job_model.JAW_OPTIONS)}", field="jaws")
    report = doc.get("report", True)
    if not isinstance(report, bool):
        raise BadRequest("`report` must be true or false", field="report")
    alternative = doc.get("alternative")
    if alternative is not None and (isinstance(alternative, bool) or not isinstance(alternative, int)
                                    or not 0 <= alternative < 1000):
        raise BadRequest("`alternative` must be the rank of a ranked design (an integer >= 0)",
                         field="alternative")
    return job_model.JobSpec(table=table, mesh_hash=mesh, mesh_suffix=suffix, jaws=jaws, report=report,
                     alternative=alternative)


def shipped_parts(settings: Settings) -> dict:
    """{name: path} of the shipped part files (the server's own folder; clients pick by name)."""
    folder = settings.parts_dir
    if folder is None or not Path(folder).is_dir():
        return {}
    return {p.stem: p for p in sorted(Path(folder).glob("*.toml")) if job_model.FILE_NAME.match(p.stem)}


def parse_toml(data: bytes) -> dict:
    import tomllib

    try:
        table = tomllib.loads(data.decode("utf-8-sig"))
    except UnicodeDecodeError:
        raise BadRequest("the part file is not UTF-8 text; save it as UTF-8", field="file") from None
    except tomllib.TOMLDecodeError as exc:
        raise BadRequest(f"file: the part file is not valid TOML: {exc}", field="file") from exc
    if not job_model.finite_json(table):
        raise BadRequest("file: the part file holds values a part file cannot (dates, NaN, deep nesting)",
                         field="file")
    return table


# --------------------------------------------------------------------------------------------- routes

def _part_routes(settings: Settings, limit: int) -> list:
    """The page and the part routes: GET /, GET /api/parts, GET /api/parts/NAME, POST /api/partfile."""
    from starlette.responses import FileResponse, JSONResponse
    from starlette.routing import Route

    async def index(request):
        return FileResponse(STATIC / "index.html", headers=_NO_OUTSIDE)

    async def parts(request):
        # mesh parts name a mesh file of the server's: the page starts a mesh from an upload instead
        return JSONResponse([{"name": n} for n, path in shipped_parts(settings).items()
                             if "mesh" not in parse_toml(path.read_bytes())])

    async def part(request):
        path = shipped_parts(settings).get(request.path_params["name"])
        if path is None:
            raise BadRequest("no shipped part of that name (GET /api/parts lists them)", 404)
        table = parse_toml(path.read_bytes())
        table.setdefault("name", path.stem)
        if "mesh" in table:
            raise BadRequest("mesh: a shipped mesh part: upload its mesh in the Mesh tab", field="mesh")
        return JSONResponse({"table": table})

    async def partfile(request):
        table = parse_toml(await body(request, limit))
        if "mesh" in table:
            raise BadRequest("mesh: a part file that names a mesh cannot be uploaded alone; upload the mesh "
                             "(STL/OBJ/3MF) instead and pick its poses", field="mesh")
        name = request.query_params.get("filename", "part.toml")
        stem = Path(name.replace("\\", "/")).stem if job_model.FILE_NAME.match(name) else "part"
        table.setdefault("name", stem)
        return JSONResponse({"table": table})

    return [
        Route("/", index),
        Route("/api/parts", parts),
        Route("/api/parts/{name}", part),
        Route("/api/partfile", partfile, methods=["POST"]),
    ]


def _mesh_routes(jobs: Jobs, limit: int) -> list:
    """The mesh routes: POST /api/mesh (an upload, answered with its stable poses), GET
    /api/mesh/HASH/PICTURE (a pose's picture)."""
    from starlette.responses import FileResponse, JSONResponse
    from starlette.routing import Route

    async def upload_mesh(request):
        name = request.query_params.get("filename", "mesh.stl")
        if not job_model.FILE_NAME.match(name) or ".." in name:
            raise BadRequest("filename: a file name is letters, digits, '-', '_' and '.' (no folders)",
                             field="mesh")
        suffix = Path(name).suffix.lower()
        if suffix not in job_model.MESH_SUFFIXES:
            raise BadRequest(f"mesh: {suffix or 'no suffix'}: upload an STL, OBJ, 3MF or PLY file",
                             field="mesh")
        units = request.query_params.get("units", "mm")
        data = await body(request, limit)
        if not data:
            raise BadRequest("mesh: the upload is empty", field="mesh")
        digest = job_model.content_hash(data)
        path = jobs.root / "uploads" / (digest + suffix)
        if not path.is_file():
            path.write_bytes(data)
        res = await jobs.call(job_model.mesh_poses, str(path), str(jobs.root / "uploads" / f"{digest}-poses"),
                              units)
        if "error" in res:
            path.unlink(missing_ok=True)
            raise BadRequest(res["error"]["message"], field=res["error"]["field"])
        return JSONResponse({"mesh": digest, "name": Path(name).stem, **res})

    async def pose_picture(request):
        digest, pic = request.path_params["hash"], request.path_params["picture"]
        if (not job_model.JOB_ID.match(digest) or not job_model.FILE_NAME.match(pic)
                or not pic.endswith(".png")):
            raise BadRequest("no such picture", 404)
        path = jobs.root / "uploads" / f"{digest}-poses" / pic
        if not path.is_file():
            raise BadRequest("no such picture", 404)
        return FileResponse(path)

    return [
        Route("/api/mesh", upload_mesh, methods=["POST"]),
        Route("/api/mesh/{hash}/{picture}", pose_picture),
    ]


def _job_routes(jobs: Jobs, limit: int) -> list:
    """The job routes: POST /api/validate (check a part without a job), POST /api/jobs (start one), GET
    /api/jobs/ID (its state; with its design, checks and files once done)."""
    from starlette.responses import JSONResponse
    from starlette.routing import Route

    async def validate(request):
        spec = spec_from(await json_body(request, limit), jobs)
        folder = jobs.root / "jobs" / spec.job_id()
        job_model.prepare_input(spec, folder / "input", jobs.root / "uploads")
        res = await jobs.call(job_model.check_table, spec, str(folder / "input"))
        if "error" in res:
            raise BadRequest(res["error"]["message"], field=res["error"]["field"])
        return JSONResponse(res)

    async def create_job(request):
        spec = spec_from(await json_body(request, limit), jobs)
        folder = jobs.root / "jobs" / spec.job_id()
        if not (folder / "out" / "design.json").is_file():
            job_model.prepare_input(spec, folder / "input", jobs.root / "uploads")
            # bad input: a 400 now, no job
            res = await jobs.call(job_model.check_table, spec, str(folder / "input"))
            if "error" in res:
                raise BadRequest(res["error"]["message"], field=res["error"]["field"])
        job_id = jobs.submit(spec)
        return JSONResponse({"id": job_id, **jobs.state(job_id)})

    async def job(request):
        job_id = request.path_params["id"]
        state = jobs.state(job_id)
        if state["state"] == "done":
            out = jobs.folder(job_id) / "out"
            state["design"] = json.loads((out / "design.json").read_text())
            if (out / "checks.json").is_file():
                state["checks"] = json.loads((out / "checks.json").read_text())
            state["files"] = job_model.output_files(out)
            spec = job_model.read_spec(jobs.folder(job_id) / "input")
            state["table"], state["mesh"] = spec.table, spec.mesh_hash
        return JSONResponse({"id": job_id, **state})

    return [
        Route("/api/validate", validate, methods=["POST"]),
        Route("/api/jobs", create_job, methods=["POST"]),
        Route("/api/jobs/{id}", job),
    ]


def _output_routes(jobs: Jobs) -> list:
    """The routes of a finished job's output: GET /api/jobs/ID/files/NAME, .../figure/SECTION (a report
    figure), .../scene/STYLE (the 3D scene's meshes) and .../zip; 409 while the job runs."""
    import asyncio

    from starlette.responses import FileResponse, JSONResponse, Response
    from starlette.routing import Route

    def done_folder(job_id: str) -> Path:
        out = jobs.folder(job_id) / "out"
        if not (out / "design.json").is_file():
            raise BadRequest("the job has not finished (GET /api/jobs/{id} says when)", 409)
        return out

    async def job_file(request):
        out = done_folder(request.path_params["id"])
        name = request.path_params["name"]
        if name not in job_model.output_files(out):
            raise BadRequest("no such file in the job's output", 404)
        return FileResponse(out / name, headers=_NO_OUTSIDE)

    async def figure(request):
        out = done_folder(request.path_params["id"])
        if not (out / "report.html").is_file():
            raise BadRequest("this job has no report (run it with the report)", 404)
        html = (out / "report.html").read_text(encoding="utf-8")
        fig = job_model.report_figure(html, request.path_params["section"])
        if fig is None:
            raise BadRequest("the report has no such figure", 404)
        return Response(fig[1], media_type=fig[0])

    async def scene(request):
        out = done_folder(request.path_params["id"])
        style = request.path_params["style"]
        if style not in ("tips", "swept"):
            raise BadRequest("style must be tips or swept", 404)
        meshes = await asyncio.to_thread(job_model.scene_meshes, out, style)
        if not any(k.startswith("jaw_") for k in meshes):
            raise BadRequest(f"this job has no {style} jaws", 404)
        return JSONResponse({k: base64.b64encode(v.tobytes()).decode() for k, v in meshes.items()})

    async def zip_download(request):
        job_id = request.path_params["id"]
        out = done_folder(job_id)
        name = json.loads((out / "design.json").read_text()).get("part") or "design"
        name = name if job_model.FILE_NAME.match(str(name)) else "design"
        data = await asyncio.to_thread(job_model.zip_bytes, out, name)
        return Response(data, media_type="application/zip",
                        headers={"Content-Disposition": f'attachment; filename="{name}-{job_id}.zip"'})

    return [
        Route("/api/jobs/{id}/files/{name}", job_file),
        Route("/api/jobs/{id}/figure/{section}", figure),
        Route("/api/jobs/{id}/scene/{style}", scene),
        Route("/api/jobs/{id}/zip", zip_download),
    ]


async def _http_error(request, exc):
    """A BadRequest or starlette's own HTTPException (an unknown route, a wrong method) as a 4xx JSON."""
    from starlette.responses import JSONResponse

    status = exc.status_code if 400 <= exc.status_code < 500 else 400
    doc = {"error": exc.detail}
    if getattr(exc, "field", None):
        doc["field"] = exc.field
    return JSONResponse(doc, status_code=status)


async def _internal_error(request, exc):   # a bug of ours: said plainly, no traceback to the client
    from starlette.responses import JSONResponse

    print(f"jawgen serve: internal error on {request.url.path}: {type(exc).__name__}: {exc}",
          file=sys.stderr)
    return JSONResponse({"error": f"internal error: {type(exc).__name__} (please report it)"},
                        status_code=500)


async def _part_error(request, exc):
    from starlette.responses import JSONResponse

    return JSONResponse({"error": str(exc), "field": exc.field}, status_code=400)


def create_app(settings: Settings) -> Starlette:
    """The application; its jobs live in settings.root (created). MissingExtra without the [web] extra."""
    require_web()
    from starlette.applications import Starlette
    from starlette.exceptions import HTTPException
    from starlette.routing import Mount
    from starlette.staticfiles import StaticFiles

    jobs = Jobs(settings)
    limit = settings.max_upload
    routes = [
        *_part_routes(settings, limit),
        *_mesh_routes(jobs, limit),
        *_job_routes(jobs, limit),
        *_output_routes(jobs),
        Mount("/static", StaticFiles(directory=STATIC), name="static"),
    ]

    @contextlib.asynccontextmanager
    async def lifespan(app):
        yield
        jobs.pool.shutdown(wait=False, cancel_futures=True)

    app = Starlette(routes=routes, exception_handlers={HTTPException: _http_error, BadRequest: _http_error,
                                                         PartError: _part_error, Exception: _internal_error},
                    lifespan=lifespan)
    app.state.jobs = jobs
    return app


# the page and the files it shows may load only from this server
_NO_OUTSIDE = {"Content-Security-Policy": "default-src 'self'; img-src 'self' data:; style-src 'self' "
                                          "'unsafe-inline'"}


def serve(settings: Settings, host: str = "127.0.0.1", port: int = 8765, open_browser: bool = False) -> None:
    """Run the server until interrupted (uvicorn), printing its address. MissingExtra without the [web]
    extra (before anything is printed)."""
    require_web()
    import uvicorn

    if host not in ("127.0.0.1", "localhost", "::1"):
        print(f"jawgen: warning: serving on {host}: anyone who can reach this address can run designs and "
              f"read their results (there is no login); use the default 127.0.0.1 for a local tool",
              file=sys.stderr)
    url = f"http://{'127.0.0.1' if host in ('0.0.0.0', '::') else host}:{port}/"
    print(f"jawgen serve: {url} (jobs in {Path(settings.root).resolve()}; Ctrl-C stops)", flush=True)
    if open_browser:
        import threading
        import webbrowser

        threading.Timer(1.0, webbrowser.open, [url]).start()
    uvicorn.run(create_app(settings), host=host, port=port, log_level="warning")
