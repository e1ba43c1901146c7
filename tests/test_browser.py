"""The report in a real browser: headless Chromium (Debian's `chromium` package) driven by Playwright for
Python opens report.html of the lever (with its jaws and drawings) and of the no-grasp plate (no design): no
request leaves the file, no console error, every image decodes with a non-zero size; a screenshot of the first
screen is kept under out/test-artifacts/ (ignored by git).

Without chromium (or Playwright) the tests skip naming the package; under CI (CI=true) they fail instead."""
from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

import jawgen
from jawgen.report import write_report
from tests.conftest import PARTS, ROOT

#: a headless chromium and the lever's report: ~20 s of CPU before the first test (CI runs them)
pytestmark = pytest.mark.slow

ARTIFACTS = ROOT / "out" / "test-artifacts"
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                  "--disable-component-update", "--no-first-run"]


def _chromium() -> str:
    """The chromium executable, or skip (fail under CI) naming what to install."""
    path = shutil.which("chromium") or ("/usr/bin/chromium" if Path("/usr/bin/chromium").is_file() else None)
    missing = None
    if path is None:
        missing = "no chromium: install Debian's `chromium` package (apt-get install -y chromium)"
    else:
        try:
            import playwright.sync_api  # noqa: F401
        except ModuleNotFoundError:
            missing = "no Playwright for Python: pip install -e '.[test]' (or pip install playwright)"
    if missing:
        if os.environ.get("CI") == "true":
            pytest.fail(f"the browser tests must run in CI: {missing}")
        pytest.skip(missing)
    return path


@pytest.fixture(scope="module")
def browser():
    executable = _chromium()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        chromium = pw.chromium.launch(executable_path=executable, headless=True, args=CHROMIUM_FLAGS)
        yield chromium
        chromium.close()


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    """{name: report folder}: the lever with its jaws (and a drawing link target) and the no-grasp plate."""
    from jawgen.cad import build, profiles

    base = tmp_path_factory.mktemp("browser")
    lever = jawgen.design(jawgen.load_part(PARTS / "videotape-lever.toml"))
    inputs = build.jaw_inputs(lever)
    jaws = {
        (side, style): (profiles.tips_profile if style == "tips" else profiles.swept_profile)(inputs[side])
        for side in ("right", "left")
        for style in ("tips", "swept")
    }
    write_report(lever, base / "lever", jaws=jaws)
    write_report(jawgen.design(jawgen.load_part(PARTS / "no-grasp-plate.toml")), base / "no-grasp-plate")
    return {"lever": base / "lever", "no-grasp-plate": base / "no-grasp-plate"}


@pytest.mark.parametrize("name", ["lever", "no-grasp-plate"])
def test_report_in_headless_chromium(browser, reports, name):
    page_file = (reports[name] / "report.html").resolve()
    url = page_file.as_uri()
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    requests, errors = [], []
    page.on("request", lambda request: requests.append(request.url))
    page.on("console", lambda message: errors.append(message.text) if message.type == "error" else None)
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    page.goto(url, wait_until="load")
    sizes = page.evaluate("""async () => Promise.all(Array.from(document.images).map(async (img) => {
        try { await img.decode(); } catch (e) { return [img.alt, 0, 0, String(e)]; }
        return [img.alt, img.naturalWidth, img.naturalHeight, ""];
    }))""")
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    shot = ARTIFACTS / f"report-{name}.png"
    page.screenshot(path=str(shot))
    title = page.title()
    page.close()
    # the page itself and its embedded data: URIs only: nothing leaves the file
    assert all(u == url or u.startswith("data:") for u in requests), [u for u in requests if u != url][:5]
    assert not errors, errors
    assert len(sizes) >= (5 if name == "lever" else 2)
    for alt, width, height, error in sizes:
        assert width > 0 and height > 0, (alt, error)
    assert title.startswith("jawgen report")
    assert shot.stat().st_size > 10_000
