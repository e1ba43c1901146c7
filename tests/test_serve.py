"""`jawgen serve` (jawgen/web): the job model and its security over HTTP, and the page in headless Chromium.

The server runs as `jawgen serve` in a subprocess on 127.0.0.1 and a free port, its jobs in a temporary
folder; every wait is bounded. The browser tests need Debian's `chromium` and Playwright for Python (no
`playwright install`): without them they skip, except under CI (CI=true), where they fail."""
from __future__ import annotations

import concurrent.futures
import io
import json
import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
import zipfile
from pathlib import Path

import pytest

pytest.importorskip("starlette", reason="jawgen serve needs the web extra: pip install -e '.[web]'")
pytest.importorskip("uvicorn", reason="jawgen serve needs the web extra: pip install -e '.[web]'")

ROOT = Path(__file__).resolve().parents[1]
PARTS = ROOT / "parts"
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
LIMIT_MB = 1


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """(URL, state folder, work folder) of a `jawgen serve` subprocess; stopped by its pid at the end."""
    work = tmp_path_factory.mktemp("serve")
    state = work / "state"
    port = _free_port()
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-m", "jawgen", "serve", "--port", str(port), "--jobs-dir",
                             str(state), "--max-upload-mb", str(LIMIT_MB), "--workers", "2"],
                            cwd=work, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    base = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        try:
            urllib.request.urlopen(base + "/api/parts", timeout=2)
            break
        except OSError:
            if proc.poll() is not None:
                pytest.fail(f"jawgen serve exited: {proc.stdout.read()}")
            time.sleep(0.2)
    else:
        proc.kill()
        pytest.fail("jawgen serve did not answer within 60 s")
    yield base, state, work
    proc.terminate()
    try:
        proc.wait(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()


def request(base, path, body=None, method=None, ctype="application/json", timeout=60):
    """(status, decoded JSON or bytes) of one request; never raises on an HTTP status."""
    data = json.dumps(body).encode() if isinstance(body, (dict, list)) else body
    method = method or ("POST" if data is not None else "GET")
    req = urllib.request.Request(base + path, data=data, method=method, headers={"Content-Type": ctype})
    try:
        with urllib.request.urlopen(req, timeout=timeout) as r:
            status, raw, kind = r.status, r.read(), r.headers.get("Content-Type", "")
    except urllib.error.HTTPError as exc:
        status, raw, kind = exc.code, exc.read(), exc.headers.get("Content-Type", "")
    return status, (json.loads(raw) if "json" in kind else raw)


def wait_done(base, job_id, timeout=240):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        status, doc = request(base, f"/api/jobs/{job_id}")
        assert status == 200, doc
        if doc["state"] in ("done", "failed"):
            return doc
        time.sleep(0.3)
    pytest.fail(f"job {job_id} did not finish in {timeout} s")


def cli_design(args, out: Path) -> dict:
    """design.json of `jawgen design ARGS -o OUT` (the command line, as a user runs it)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    res = subprocess.run([sys.executable, "-m", "jawgen", "design", *map(str, args), "-o", str(out), "-q"],
                         env=env, capture_output=True, text=True, timeout=300)
    assert res.returncode in (0, 1), res.stderr
    return json.loads((out / "design.json").read_text())


def shipped_table(base, name) -> dict:
    status, doc = request(base, f"/api/parts/{name}")
    assert status == 200, doc
    return doc["table"]


def files_under(folder: Path) -> set:
    return {p for p in folder.rglob("*")}


# -------------------------------------------------------------------------------- job model and security

def malformed_requests(base, table) -> list:
    """50 hostile or malformed requests: (method, path, body, content type)."""
    big = b"solid x\n" + b"\0" * (LIMIT_MB * (1 << 20) + 10)
    not_mesh = [b"\x00\x01garbage" * 50, b"solid nothing\nendsolid nothing\n", b"PK\x03\x04 not a zip",
                b"v 0 0 0\nv 1 0 0\nf 1 2 9\n", b"\xff" * 84]
    bad_toml = [b"units = ", b"outline = [[0, 0], [1, 0]", b"\xff\xfe not utf-8",
                b"units = 'mm'\nunits = 'cm'", b"[gripper\n", b"when = 1979-05-27T07:32:00Z\nunits='mm'"]
    names = ["../../evil.stl", "..%2F..%2Fevil.stl", "/etc/passwd.stl", "a/b.stl", "..\\evil.stl",
             "evil.exe", "x.stl/../../y.stl", ".hidden.stl"]
    out = [("POST", "/api/mesh?filename=big.stl", big, "application/octet-stream"),
           ("POST", "/api/partfile", big, "application/toml"),
           ("POST", "/api/jobs", b"{" + b" " * (LIMIT_MB << 20) + b"}", "application/json")]
    out += [("POST", f"/api/mesh?filename={n}", b"solid x\nendsolid x\n", "application/octet-stream")
            for n in names]
    out += [("POST", f"/api/mesh?filename=bad{k}{s}", b, "application/octet-stream")
            for k, (b, s) in enumerate(zip(not_mesh, [".stl", ".stl", ".3mf", ".obj", ".stl"], strict=True))]
    out += [("POST", "/api/partfile", t, "application/toml") for t in bad_toml]
    bad_tables = [{**table, "com": [99, 99]}, {**table, "units": "furlong"}, {**table, "mu_tip": "lots"},
                  {**table, "outline": [[0, 0]]}, {**table, "gripper": {"tip_radius": -1}},
                  {k: v for k, v in table.items() if k != "units"}, {**table, "mesh": "../../../etc/passwd"},
                  {**table, "name": "../../escape"}, {**table, "target_angle": 400},
                  {**table, "gripper": {"drive": "sideways"}}]
    out += [("POST", "/api/jobs", {"table": t, "report": False, "jaws": "none"}, "application/json")
            for t in bad_tables]
    out += [("POST", "/api/jobs", b, "application/json") for b in
            [b"not json", b"[1, 2]", b'{"table": 5}', b'{"table": {"units": NaN}}',
             json.dumps({"table": table, "mesh": "../../etc/passwd"}).encode(),
             json.dumps({"table": table, "mesh": "0123456789abcdef"}).encode(),
             json.dumps({"table": table, "jaws": "../x"}).encode(),
             json.dumps({"table": table, "report": "yes"}).encode()]]
    out += [("POST", "/api/validate", {"table": {**table, "com": "middle"}}, "application/json")]
    out += [("GET", p, None, "") for p in
            ["/api/jobs/0123456789abcdef", "/api/jobs/..%2F..%2Fetc", "/api/jobs/0123456789abcdef/zip",
             "/api/jobs/0123456789abcdef/files/..%2F..%2Fpart.json", "/api/parts/..%2F..%2Fpyproject",
             "/api/mesh/0123456789abcdef/..%2F..%2Fx.png", "/api/jobs/ZZZ/scene/tips",
             "/static/..%2F..%2Fapp.py", "/api/parts/nonexistent"]]
    return out


@pytest.mark.slow   # a whole design through the CLI or the server (~3 s of CPU): quick selection stays quick
def test_concurrent_designs_and_hostile_requests(server, tmp_path):
    """20 concurrent design requests (two distinct inputs: one job each, the rest reuse it) and 50 malformed
    ones: the good jobs finish with the CLI's design.json, every bad request is a 4xx with a message, the
    server stays up and writes only inside its job and upload folders."""
    base, state, work = server
    lever, triangle = shipped_table(base, "videotape-lever"), shipped_table(base, "triangle")
    before = files_under(work)
    good = [{"table": (lever, triangle)[k % 2], "jaws": "none", "report": False} for k in range(20)]
    bad = malformed_requests(base, triangle)
    assert len(bad) == 50
    with concurrent.futures.ThreadPoolExecutor(max_workers=12) as pool:
        cli = {name: pool.submit(cli_design, [PARTS / f"{name}.toml", "--jaws", "none", "--no-report"],
                                 tmp_path / name) for name in ("videotape-lever", "triangle")}
        good_f = [pool.submit(request, base, "/api/jobs", g) for g in good]
        bad_f = [pool.submit(request, base, p, b, m, c) for m, p, b, c in bad]
        good_r = [f.result() for f in good_f]
        bad_r = [f.result() for f in bad_f]
        expected = {name: f.result() for name, f in cli.items()}
    for (status, doc), (_m, p, _b, _c) in zip(bad_r, bad, strict=True):
        assert 400 <= status < 500, (p, status, doc)
        assert isinstance(doc, dict) and doc.get("error"), (p, doc)
    assert all(status == 200 for status, _ in good_r), good_r
    ids = {doc["id"] for _, doc in good_r}
    assert len(ids) == 2                                           # same inputs, same job
    for _, doc in good_r[:2]:
        done = wait_done(base, doc["id"])
        assert done["state"] == "done", done
        assert done["design"] == expected[done["design"]["part"]]
    assert request(base, "/api/parts")[0] == 200                   # still up
    new = files_under(work) - before
    inside = (state / "jobs", state / "uploads")
    outside = [p for p in new if not any(p.is_relative_to(folder) for folder in inside)]
    assert not outside, outside
    assert not any(p.name.startswith("evil") or p.name == "escape" for p in files_under(work.parent))


def test_job_reuse_files_zip_and_errors_name_fields(server):
    """A finished job's id answers again (the page reopens it); its zip holds what the CLI writes; a bad
    field is a 400 naming the field with the loader's message."""
    base, state, _ = server
    tri = shipped_table(base, "triangle")
    status, doc = request(base, "/api/jobs", {"table": tri, "jaws": "none", "report": False})
    assert status == 200
    done = wait_done(base, doc["id"])
    again = request(base, "/api/jobs", {"table": tri, "jaws": "none", "report": False})[1]
    assert again["id"] == doc["id"] and again["state"] == "done"
    status, raw = request(base, f"/api/jobs/{doc['id']}/zip")
    names = zipfile.ZipFile(io.BytesIO(raw)).namelist()
    assert names == [f"triangle/{f}" for f in done["files"]] and "triangle/design.json" in names
    status, err = request(base, "/api/validate", {"table": {**tri, "mu_table": [0.5, 0.1]}})
    assert status == 400 and err["field"] == "mu_table" and "mu_table" in err["error"]
    status, err = request(base, "/api/validate", {"table": {**tri, "com": [50, 50]}})
    assert status == 400 and err["field"] == "com" and "outside" in err["error"]


def test_serve_refuses_bad_flags():
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    res = subprocess.run([sys.executable, "-m", "jawgen", "serve", "--port", "70000"], env=env,
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 2 and "--port" in res.stderr


def test_serve_warns_off_localhost(tmp_path):
    """Another --host than 127.0.0.1 (here the loopback 127.0.0.2) prints the warning before serving."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-m", "jawgen", "serve", "--host", "127.0.0.2", "--port",
                             str(_free_port()), "--jobs-dir", str(tmp_path / "state")], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stderr.readline()
    finally:
        proc.terminate()
        proc.wait(timeout=20)
    assert line.startswith("jawgen: warning: serving on 127.0.0.2") and "no login" in line


# -------------------------------------------------------------------------------------- the page (browser)

@pytest.fixture(scope="module")
def browser():
    why = None
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        why = "Playwright for Python is not installed (pip install -e '.[test]')"
    if why is None and not Path(CHROMIUM).is_file():
        why = "no Chromium: install the Debian package `chromium` (apt-get install chromium)"
    if why:
        if os.environ.get("CI") == "true":
            pytest.fail(f"browser tests must run under CI: {why}")
        pytest.skip(why)
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=[
            "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
            "--disable-component-update", "--no-first-run", "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader"])
        yield b
        b.close()


@pytest.fixture
def page(browser, server):
    base = server[0]
    ctx = browser.new_context(accept_downloads=True, viewport={"width": 1400, "height": 1000})
    pg = ctx.new_page()
    pg.set_default_timeout(120_000)
    outside = []
    own = (base, "data:", "blob:")
    pg.on("request", lambda r: None if r.url.startswith(own) else outside.append(r.url))
    yield pg
    ctx.close()
    assert not outside, f"the page requested outside the server: {outside}"


def expect(locator):
    from playwright.sync_api import expect as pw_expect

    return pw_expect(locator)


def wait_images(page, selector: str, timeout: float = 60) -> None:
    """Wait until every image matching selector has loaded (the page's CSP forbids Playwright's eval
    waits)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        widths = page.eval_on_selector_all(selector, "els => els.map(e => e.naturalWidth)")
        if widths and all(w > 0 for w in widths):
            return
        time.sleep(0.2)
    pytest.fail(f"images {selector} did not load in {timeout} s")


def _zip_design(download) -> dict:
    with zipfile.ZipFile(download.path()) as zf:
        [name] = [n for n in zf.namelist() if n.endswith("/design.json")]
        return json.loads(zf.read(name))


@pytest.mark.slow   # two full pipelines of the lever (jaws, STEP, drawings, report): the page's, the CLI's
def test_page_lever_design_3d_and_zip(server, page, tmp_path):
    """Load the lever, design it, see dA, switch the 3D view to the swept jaws, download the zip: its
    design.json is the CLI's."""
    base = server[0]
    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        cli = pool.submit(cli_design, [PARTS / "videotape-lever.toml"], tmp_path / "cli")   # with its report
        page.goto(base + "/")
        page.select_option("#shipped", "videotape-lever")
        page.click("#load-shipped")
        expect(page.locator("#f-mu_table")).to_have_value("0.176")
        page.click("#run")
        page.wait_for_selector("#dA", timeout=240_000)
        # the CLI's dA as the page prints it (app.js fmt: 4 significant digits), not a number frozen here
        dA = repr(float(f"{cli.result()['tips']['d_A']:.4g}"))
        assert page.inner_text("#dA") == dA
        assert "job=" in page.url
        page.wait_for_selector("#view[data-loaded='1'][data-style='tips']")
        page.check("input[name=style][value=swept]")
        page.wait_for_selector("#view[data-loaded='1'][data-style='swept']")
        meshes = page.get_attribute("#view", "data-meshes")
        assert meshes == "jaw_left,jaw_right,part_theta0,part_thetad"
        wait_images(page, "#fig-graph")
        assert page.locator("#checks tr").count() > 3
        assert page.locator("#alternatives tr[data-alt]").count() > 1
        shot = os.environ.get("JAWGEN_SERVE_SCREENSHOT")            # docs/img/serve.png is taken this way
        if shot:
            page.screenshot(path=shot, full_page=False)
        with page.expect_download() as dl:
            page.click("#zip")
        assert _zip_design(dl.value) == cli.result()
    page.reload()                                                  # the job's page survives a reload
    page.wait_for_selector("#dA")
    assert page.inner_text("#dA") == dA


def test_page_drawn_triangle_com_outside(server, page):
    """A triangle drawn on the grid, its COM dragged outside: the loader's message beside the COM field."""
    page.goto(server[0] + "/")
    page.click("button[data-tab=draw]")
    box = page.locator("#grid").bounding_box()
    to_screen = lambda x, z: (box["x"] + 30 * x, box["y"] + 300 - 30 * z)   # the grid: 30 px a unit, z up
    for x, z in ((1, 0), (7, 0), (3, 5)):
        page.mouse.click(*to_screen(x, z))
    page.mouse.move(*to_screen(4, 2))
    page.mouse.down()
    page.mouse.move(*to_screen(11, 8), steps=5)
    page.mouse.up()
    assert page.input_value("#f-com") == "11, 8"
    page.click("#draw-use")
    page.click("#run")
    msg = page.locator(".err[data-field=com]")
    expect(msg).to_contain_text("outside", timeout=60_000)
    assert msg.inner_text().startswith("com:")


@pytest.mark.slow
def test_page_mesh_poses_to_design(server, page, tmp_path):
    """Upload boss-lever.stl, pick pose 4 resting and pose 7 as the target from the pictures, tip it 30°: the
    zip's design.json is `jawgen design boss-lever.stl --from-pose 4 --to-pose 7 --target-angle 30`'s."""
    stl = PARTS / "meshes" / "boss-lever.stl"
    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        cli = pool.submit(cli_design, [stl, "--from-pose", 4, "--to-pose", 7, "--target-angle", 30,
                                       "--mu-table", 0.2, "--mu-tip", 0.1, "--no-report"], tmp_path / "cli")
        page.goto(server[0] + "/")
        page.click("button[data-tab=mesh]")
        page.select_option("#f-units", "mm")
        page.set_input_files("#meshfile", str(stl))
        page.wait_for_selector(".pose[data-pose='4'] img")
        wait_images(page, ".pose img")
        assert "p = 0.017" in page.inner_text(".pose[data-pose='4']")
        page.click(".pose[data-pose='4']")
        page.click(".pose[data-pose='7']")
        page.fill("#f-mu_table", "0.2")
        page.fill("#f-mu_tip", "0.1")
        page.fill("#f-target_angle", "30")
        page.uncheck("#opt-report")
        page.click("#run")
        page.wait_for_selector("#dA", timeout=240_000)
        with page.expect_download() as dl:
            page.click("#zip")
        assert _zip_design(dl.value) == cli.result()


@pytest.mark.slow   # a whole design through the CLI or the server (~3 s of CPU): quick selection stays quick
def test_a_ranked_alternative_is_built_as_the_cli_builds_it(server, tmp_path):
    """Picking a ranked alternative in the page builds that design (design.json `rank`), as `jawgen design
    --alternative K` does; a rank that is no integer is a 400 naming the field, one beyond the list a failed
    job naming it."""
    base, _, _ = server
    tri = shipped_table(base, "triangle")
    status, doc = request(
        base, "/api/jobs", {"table": tri, "jaws": "none", "report": False, "alternative": 2}
    )
    assert status == 200, doc
    done = wait_done(base, doc["id"])
    assert done["state"] == "done", done
    status, built = request(base, f"/api/jobs/{doc['id']}/files/design.json")
    built = json.loads(built) if isinstance(built, bytes) else built
    cli = cli_design([PARTS / "triangle.toml", "--jaws", "none", "--no-report", "--alternative", "2"],
                     tmp_path / "cli")
    assert built["rank"] == cli["rank"] == 2 and built["tips"] == cli["tips"]
    assert 2 not in [a["rank"] for a in built["alternatives"]]
    status, err = request(
        base, "/api/jobs", {"table": tri, "jaws": "none", "report": False, "alternative": "2"}
    )
    assert status == 400 and err["field"] == "alternative"
    status, doc = request(
        base, "/api/jobs", {"table": tri, "jaws": "none", "report": False, "alternative": 999}
    )
    failed = wait_done(base, doc["id"])
    assert failed["state"] == "failed" and failed["error"]["field"] == "alternative", failed
