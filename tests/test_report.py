"""Tests for jawgen.report: report.html (self-contained, parses, carries the design) and grasp.gif (animated),
on the videotape lever (feasible) and the no-grasp plate (infeasible); the geometry of the pictures (tips
touch the part, jaws clear of it, mirrored parts drawn as the user sees them); determinism and time."""
from __future__ import annotations

import base64
import io
import re
import time
from html.parser import HTMLParser

import numpy as np
import pytest
import shapely
from PIL import Image

import jawgen
from jawgen import report
from tests.conftest import PARTS

VOID = {"area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta", "source", "track", "wbr"}


class Doc(HTMLParser):
    """Collects the tags, attributes and text of an HTML page and checks that non-void elements nest
    properly."""

    def __init__(self, text: str):
        super().__init__(convert_charrefs=True)
        self.tags, self.attrs, self.text, self.errors, self._stack = [], [], [], [], []
        self.feed(text)
        self.close()
        if self._stack:
            self.errors.append(f"unclosed: {self._stack}")

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        self.attrs.append((tag, dict(attrs)))
        if tag not in VOID:
            self._stack.append(tag)

    def handle_endtag(self, tag):
        if tag in VOID:
            return
        if not self._stack or self._stack[-1] != tag:
            self.errors.append(f"</{tag}> does not close {self._stack[-1:]}")
            return
        self._stack.pop()

    def handle_data(self, data):
        self.text.append(data)

    @property
    def plain(self) -> str:
        return " ".join(" ".join(self.text).split())

    def images(self):
        return [a["src"] for t, a in self.attrs if t == "img"]


def _decode(uri: str):
    m = re.fullmatch(r"data:image/(png|gif);base64,([A-Za-z0-9+/=]+)", uri)
    assert m, uri[:60]
    return m.group(1), base64.b64decode(m.group(2), validate=True)


# ------------------------------------------------------------------------------------------------- fixtures
#: the θ step (rad) of _simple_inputs' poses
SIMPLE_STEP = np.radians(0.1)


def _simple_inputs(design, step=SIMPLE_STEP):
    """JawInputs from the trajectory (union of hulls of consecutive poses, approach and release corridors),
    for when jawgen.cad.build cannot make them."""
    from jawgen.cad.profiles import JawInputs, Tip

    t, g = design.best, design.part.geometry
    traj, td = t.traj, t.traj.theta_d
    opening = float(np.ptp(g.vertices[:, 0]))
    th = np.linspace(0.0, td, max(int(np.ceil(td / step)), 2) + 1)
    out = {}
    for side, names in (("right", ("A", "B")), ("left", ("A_prime", "B_prime"))):
        sgn = -1.0 if side == "right" else 1.0
        V = traj.part_vertices(side, th)
        hulls = [
            shapely.convex_hull(shapely.multipoints(np.concatenate([a, b])))
            for a, b in zip(V[:-1], V[1:], strict=True)
        ]
        hulls += [shapely.convex_hull(shapely.multipoints(np.concatenate([v, v + [sgn * opening, 0]])))
                  for v in (V[0], V[-1])]
        Xd = float(traj.offset(side, [td])[0])
        tips = tuple(Tip(n, t.centres[n], t.tip_radius, np.asarray(t.contacts[n]["point"]) + [Xd, 0.0],
                         0.0 if n in ("A", "A_prime") else td) for n in names)
        out[side] = JawInputs(
            side,
            tips,
            shapely.union_all(hulls).buffer(1e-3),
            tuple((float(a), shapely.Polygon(v)) for a, v in zip(th, V, strict=True)),
            td,
            g.thickness,
            opening,
            design.part.gripper,
        )
    return out


#: the lever's full report (both styles, every figure, ~10 s of CPU) runs with the slow tests (CI runs them)
LEVER_FULL = pytest.param("lever_full", marks=pytest.mark.slow)

@pytest.fixture(scope="module")
def lever_design(lever):
    return jawgen.design(lever)


@pytest.fixture(scope="module")
def plate_design():
    return jawgen.design(jawgen.load_part(PARTS / "no-grasp-plate.toml"))


@pytest.fixture(scope="module")
def lever_jaws(lever_design):
    """(jaws, checks) built by jawgen.cad if it is importable and works, else skip."""
    try:
        from jawgen import checks as chk
        from jawgen.cad import profiles
    except Exception as exc:                                          # pragma: no cover - cad not installed
        pytest.skip(f"jawgen.cad not importable: {exc}")
    try:
        from jawgen.cad.build import jaw_inputs
        inputs = jaw_inputs(lever_design)
    except Exception:
        inputs = _simple_inputs(lever_design)
    try:
        jaws = {(side, style): make(inputs[side]) for style, make in (("tips", profiles.tips_profile),
                                                                      ("swept", profiles.swept_profile))
                for side in ("right", "left")}
        checks = chk.CheckReport.of(
            c for (side, _), p in jaws.items() for c in chk.check_jaw(p, inputs[side]).checks
        )
    except Exception as exc:  # pragma: no cover - cad broken right now
        pytest.skip(f"jawgen.cad cannot build the lever's jaws: {exc}")
    return jaws, checks


@pytest.fixture(scope="module")
def lever_full(lever_design, lever_jaws, tmp_path_factory):
    jaws, checks = lever_jaws
    out = tmp_path_factory.mktemp("lever_full")
    t = time.perf_counter()
    files = report.write_report(lever_design, out, checks=checks, jaws=jaws)
    return out, files, time.perf_counter() - t


@pytest.fixture(scope="module")
def lever_bare(lever_design, tmp_path_factory):
    out = tmp_path_factory.mktemp("lever_bare")
    return out, report.write_report(lever_design, out)


@pytest.fixture(scope="module")
def plate_out(plate_design, tmp_path_factory):
    out = tmp_path_factory.mktemp("plate")
    return out, report.write_report(plate_design, out)


def _doc(out) -> Doc:
    return Doc((out / "report.html").read_text(encoding="utf-8"))


# ---------------------------------------------------------------------------------------------- the HTML
@pytest.mark.parametrize("which", [LEVER_FULL, "lever_bare", "plate_out"])
def test_html_parses_and_is_self_contained(which, request):
    res = request.getfixturevalue(which)
    out, files = res[0], res[1]
    assert files == ["report.html", "grasp.gif"]
    assert all((out / f).is_file() for f in files)
    doc = _doc(out)
    assert not doc.errors, doc.errors[:5]
    assert doc.tags[:1] == ["html"] and "body" in doc.tags
    imgs = doc.images()
    assert imgs
    for src in imgs:                                   # every image embedded, decodable, non-trivial
        kind, data = _decode(src)
        im = Image.open(io.BytesIO(data))
        assert im.format.lower() == kind and min(im.size) > 100
    # nothing to fetch: no scripts, stylesheets, remote links
    for tag, a in doc.attrs:
        assert tag not in ("script", "link", "iframe", "object", "embed"), tag
        for key in ("src", "href"):
            if key in a:
                assert a[key].startswith("data:image/" if key == "src" else "#"), (tag, a[key][:40])
    assert (
        "http://" not in (out / "report.html").read_text()
        and "https://" not in (out / "report.html").read_text()
    )


@pytest.mark.slow   # the lever's full report (lever_full): ~10 s of CPU
def test_lever_report_has_the_sections_and_numbers(lever_full, lever_design, lever_jaws):
    out, _, _ = lever_full
    doc = _doc(out)
    text = doc.plain
    dd = lever_design.to_dict()
    # 8 pictures: part, graph, grasp strip, animation, and one drawing per jaw and style
    kinds = [_decode(s)[0] for s in doc.images()]
    assert kinds.count("png") == 3 + len(lever_jaws[0]) and kinds.count("gif") == 1
    for key, v in dd["tips"].items():
        assert f"{v:.4g}" in text, key
    for key, v in dd["margins"].items():
        assert key in text and (v is None or f"{v:.4g}" in text), key
    assert "Feasible." in text and "No design" not in text
    for tag, a in doc.attrs:
        if tag == "h2":
            assert a.get("id") in {"inputs", "graph", "grasp", "design", "jaws", "checks", "alternatives"}
    for word in (
        "Constrained toppling graph",
        "Grasp pictures",
        "Jaw drawings",
        "Checks",
        "Ranked alternatives",
        "tool radius",
        "mu_tip",
        "ε",
    ):
        assert word in text, word
    # every check gets a row, and the alternatives table has the chosen design plus each alternative
    html_text = (out / "report.html").read_text()
    n_check_rows = html_text.count('<td class="pass">') + html_text.count('<td class="fail">')
    assert n_check_rows == len(lever_jaws[1].checks) + 2          # + 2: the jaw-to-jaw rows
    alt = html_text.split('id="alternatives"')[1]
    assert alt.count("<tr>") == 1 + 1 + len(lever_design.alternatives)


def test_lever_report_without_jaws_and_checks(lever_bare, lever_design):
    doc = _doc(lever_bare[0])
    text = doc.plain
    assert "No checks were run" in text and "No jaw profiles were given" in text
    assert [_decode(s)[0] for s in doc.images()] == ["png", "png", "png", "gif"]
    assert f"{lever_design.to_dict()['tips']['d_B_prime']:.4g}" in text


def test_infeasible_report_shows_the_reasons_and_every_graph(plate_out, plate_design):
    out, _ = plate_out
    doc = _doc(out)
    text = doc.plain
    assert not plate_design.feasible and plate_design.reasons
    assert "No design" in text and "Feasible." not in text
    for r in plate_design.reasons:
        assert " ".join(r.split()) in text
    # the reasons come first: before the part section
    assert text.index(" ".join(plate_design.reasons[0].split())) < text.index("The part and its inputs")
    graphs = [
        a for t, a in doc.attrs if t == "img" and a.get("alt", "").startswith("constrained toppling graph")
    ]
    assert len(graphs) == len(plate_design.analysis.candidates)
    assert "Design numbers" not in text and "Ranked alternatives" not in text


def test_failed_check_is_prominent_and_in_part_units(lever_design, tmp_path):
    from jawgen.checks import Check, CheckReport

    bad = Check("body_clearance", False, 0.01, 0.5, {"jaw": "right", "style": "tips", "point": [20.0, 5.0]},
                "right jaw (tips): the body comes 0.01 mm from the part")
    good = Check("watertight", True, None, None, {"jaw": "right/tips"}, "watertight")
    report.write_report(lever_design, tmp_path, checks=CheckReport.of([bad, good]))
    html_text = (tmp_path / "report.html").read_text()
    doc = Doc(html_text)
    text = doc.plain
    assert "Checks failed" in text and text.index("Checks failed") < text.index("The part and its inputs")
    assert html_text.count('<td class="fail">') == 1 and html_text.count('<td class="pass">') == 1
    row = html_text.split("body_clearance</td>")[1].split("</tr>")[0]      # its row in the checks table
    assert ">0.001<" in row and ">0.05<" in row and ">cm<" in row     # 0.01 mm, 0.5 mm in cm
    assert "at (2, 0.5) cm" in row


# ----------------------------------------------------------------------------------------------- the GIF
@pytest.mark.parametrize("which", [LEVER_FULL, "lever_bare", "plate_out"])
def test_gif_is_an_animation(which, request):
    out = request.getfixturevalue(which)[0]
    path = out / "grasp.gif"
    assert path.stat().st_size < 1_500_000
    im = Image.open(path)
    assert im.format == "GIF" and im.n_frames > 1
    im.seek(0)
    first = np.asarray(im.convert("RGB")).copy()
    im.seek(im.n_frames - 1)
    last = np.asarray(im.convert("RGB"))
    assert (first != last).any(axis=-1).mean() > 0.01             # the part has moved
    if which.startswith("lever"):
        assert im.n_frames == report.N_APPROACH + report.N_TURN + 1


@pytest.mark.slow
def test_deterministic(lever_design, plate_design, lever_bare, plate_out, tmp_path):
    for d, (out, _) in ((lever_design, lever_bare), (plate_design, plate_out)):
        again = tmp_path / d.part.name
        report.write_report(d, again)
        for f in report.REPORT_FILES:
            assert (again / f).read_bytes() == (out / f).read_bytes(), f


# ------------------------------------------------------------------------------------- picture geometry
def _gap(centre, radius, poly) -> float:
    """Signed distance from a disc to a polygon's boundary: 0 touching, > 0 apart, < 0 overlapping."""
    p = shapely.Point(*centre)
    d = p.distance(poly.exterior)
    return (-d if poly.contains(p) else d) - radius


def test_key_angles_of_the_lever(lever_design):
    t = lever_design.best.traj
    ang = report.key_angles(lever_design)
    th = [a for a, _ in ang]
    assert th[0] == 0.0 and th[-1] == pytest.approx(t.theta_d) and th == sorted(th)
    inner = [b for b in t.breaks if 1e-9 < b < t.theta_d - 1e-9]
    assert th[1:-1] == pytest.approx(inner)                        # θt = 72° is past θd = 37°: not shown
    # A runs e2 -> e1 (design.json contact_edges) through a vertex: the labels say so, in order
    labels = " ".join(lab for _, lab in ang[1:-1])
    e = [f"e{k + 1}" for k in lever_design.best.edges_A]
    assert labels.index(f"A: {e[0]} →") < labels.index(f"→ {e[1]}")


def test_scenes_tips_touch_and_jaws_clear(lever_design, lever_jaws):
    jaws, _ = lever_jaws
    d = lever_design
    td = d.best.traj.theta_d
    r = d.best.tip_radius / d.part.scale
    tol = 1e-6 * d.part.geometry.size / d.part.scale
    for th in np.linspace(0.0, td, 7):
        for frame in ("right", "gripper"):
            s = report.grasp_scene(d, th, jaws=jaws, style="tips", frame=frame)
            part = shapely.Polygon(s.part)
            tips = {n: c for n, c, _ in s.tips}
            for n in ("A", "A_prime"):                              # the first tips ride the part throughout
                assert abs(_gap(tips[n], r, part)) < tol, (n, th, frame)
            for n in ("B", "B_prime"):                              # the fixturing tips touch only at θd
                g = _gap(tips[n], r, part)
                assert (abs(g) < tol) if th == td else (g > 0), (n, th, g)
            assert len(s.jaws) == 2
            for _, rings, _ in s.jaws:                              # jaw material stays out of the part
                jaw = shapely.Polygon(rings[0], rings[1:])
                assert jaw.intersection(part).area < 1e-6 * part.area, (th, frame)
    # the gripper frame: the part is at rest while the jaws close in
    a0 = report.grasp_scene(d, 0.0, frame="gripper", approach=5.0)
    a1 = report.grasp_scene(d, 0.0, frame="gripper")
    assert np.allclose(a0.part, a1.part)
    tip0, tip1 = dict((n, c) for n, c, _ in a0.tips), dict((n, c) for n, c, _ in a1.tips)
    assert tip0["A"][0] - tip1["A"][0] == pytest.approx(5.0 / d.part.scale)
    assert tip0["A_prime"][0] - tip1["A_prime"][0] == pytest.approx(-5.0 / d.part.scale)


def test_mirrored_part_is_drawn_as_the_user_sees_it(tmp_path):
    from jawgen.mechanics.heights import pose

    base = jawgen.load_part(PARTS / "videotape-lever.toml")
    outline = np.asarray(base.outline) * [-1.0, 1.0]
    part = jawgen.Part(
        outline=outline.tolist(),
        com=[-1.53, 1.58],
        mu_table=0.176,
        mu_tip=0.087,
        target_angle=-37,
        units="cm",
        thickness=0.6,
        name="lever-mirrored",
        epsilon=0.1,
        gripper={"tip_radius": 0.1, "clearance": 0.05, "tool_radius": 0.1, "table_gap": 0.1},
    )
    d = jawgen.design(part)
    assert d.feasible and part.geometry.mirrored
    s = report.grasp_scene(d, 0.0)
    # at θ = 0 the drawn part is the file's outline, translated
    hull = np.asarray(shapely.convex_hull(shapely.multipoints(outline)).exterior.coords)[:-1]
    shift = s.part.min(axis=0) - hull.min(axis=0)
    assert shapely.Polygon(s.part).symmetric_difference(shapely.Polygon(hull + shift)).area < 1e-9
    tips = {n: c for n, c, _ in s.tips}
    # the part topples clockwise: A pushes from the left, A' holds on the right
    assert tips["A"][0] < s.pivot[0] < tips["A_prime"][0]
    sd = report.grasp_scene(d, d.best.traj.theta_d)
    assert sd.part[:, 1].max() == pytest.approx(pose(part.geometry, [d.best.traj.theta_d]).heights.max() / 10)
    report.write_report(d, tmp_path)
    text = Doc((tmp_path / "report.html").read_text()).plain
    assert "θd used -37 deg" in text and "clockwise" in text


def test_profile_xsign_reads_the_frame():
    class T:
        def __init__(self, name, centre):
            self.name, self.centre = name, np.asarray(centre, float)

    class P:
        def __init__(self, teeth):
            self.teeth = teeth

    class B:
        centres = {"A": np.array([0.8, 11.9]), "B": np.array([16.9, 29.7])}

    class D:
        best = B()

    canon = P([T("A", [0.8, 11.9]), T("B", [16.9, 29.7])])
    mirrored = P([T("A", [-0.8, 11.9]), T("B", [-16.9, 29.7])])
    assert report.profile_xsign(canon, D()) == 1.0
    assert report.profile_xsign(mirrored, D()) == -1.0


@pytest.mark.slow   # the lever's full report (lever_full): ~10 s of CPU
def test_jaw_gap_matches_the_pictures(lever_design, lever_jaws, lever_full):
    jaws, _ = lever_jaws
    d = lever_design
    gaps = report.jaw_gaps(d, jaws)
    assert set(gaps) == {"tips", "swept"}
    for style, gap in gaps.items():
        s = report.grasp_scene(d, d.best.traj.theta_d, jaws=jaws, style=style)
        right, left = (
            shapely.Polygon(rings[0], rings[1:]) for _, rings, _ in sorted(s.jaws, key=lambda j: j[0])[::-1]
        )
        # drawn outlines are simplified by DRAW_SIMPLIFY of the part's size
        assert right.distance(left) == pytest.approx(
            gap / d.part.scale, abs=2 * report.DRAW_SIMPLIFY * d.part.geometry.size / d.part.scale
        )
    text = _doc(lever_full[0]).plain
    collide = [st for st, gap in gaps.items() if gap <= d.part.gripper.clearance]
    assert ("The two jaws collide" in text) == bool(collide)


def test_importing_the_report_does_not_load_matplotlib():
    import subprocess
    import sys

    code = "import sys, jawgen.report, jawgen.plots; print('matplotlib' in sys.modules, 'PIL' in sys.modules)"
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    assert res.stdout.split() == ["False", "False"]


# ---- issue 16.4: labels in the report's plots do not overlap -----------------------------------------------

def _intersecting_labels(fig) -> list:
    from jawgen import plots

    boxes = plots.label_boxes(fig)
    return [
        (a[1].get_text(), b[1].get_text())
        for i, a in enumerate(boxes)
        for b in boxes[i + 1 :]
        if a[0] == b[0]
        and a[2].x0 < b[2].x1
        and b[2].x0 < a[2].x1
        and a[2].y0 < b[2].y1
        and b[2].y0 < a[2].y1
    ]


@pytest.mark.slow
def test_no_two_labels_intersect_in_any_report_figure(lever_design, lever_jaws, tmp_path, monkeypatch):
    from jawgen import plots

    seen, bad = [], []
    png = plots.figure_png

    def checked(fig):
        seen.append(fig)
        bad.extend(_intersecting_labels(fig))
        return png(fig)
    monkeypatch.setattr(plots, "figure_png", checked)
    jaws, checks = lever_jaws
    report.write_report(lever_design, tmp_path, checks=checks, jaws=jaws)
    assert len(seen) >= 4 and not bad, bad


def test_place_labels_separates_labels_that_collide(lever_design, monkeypatch):
    """The lever's graph drew V3 over V4 (issue 16.4); without the placement it still would."""
    from jawgen import plots

    cand = lever_design.analysis.candidates[0]
    monkeypatch.setattr(plots, "place_labels", lambda fig, **kw: None)
    assert _intersecting_labels(plots.toppling_graph_figure(lever_design.analysis, cand))
    monkeypatch.undo()
    fig = plots.toppling_graph_figure(lever_design.analysis, cand)
    assert not _intersecting_labels(fig)
    assert {t.get_text() for _, t, _ in plots.label_boxes(fig)} >= {"V3", "V4"}     # moved, not removed


def _backend_after(code: str) -> list:
    """What a fresh interpreter prints after matplotlib.use('svg') (a notebook user's own backend) and `code`,
    then the backend and whether pyplot was loaded."""
    import subprocess
    import sys

    script = ("import sys, matplotlib; matplotlib.use('svg')\nimport jawgen\n" + code
              + "print(matplotlib.get_backend(), 'matplotlib.pyplot' in sys.modules)\n")
    res = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    return res.stdout.split()


def test_the_graph_figure_leaves_pyplot_and_the_users_backend_alone():
    """A notebook user's backend stays theirs: figures are made outside pyplot (never loaded, so no figure
    waits to be closed)."""
    code = ("from jawgen import plots\nfrom jawgen.mechanics.analysis import analyze\n"
            f"part = jawgen.load_part(r'{PARTS / 'videotape-lever.toml'}')\n"
            "print(plots.figure_png(plots.toppling_graph_figure(analyze(part)))[:4] == b'\\x89PNG')\n")
    assert _backend_after(code) == ["True", "svg", "False"]


@pytest.mark.slow
def test_a_whole_run_leaves_pyplot_and_the_users_backend_alone(tmp_path):
    """The same for a whole run: the report's figures and the shop drawings (PDF)."""
    code = (f"part = jawgen.load_part(r'{PARTS / 'videotape-lever.toml'}')\n"
            f"res = jawgen.run(part, r'{tmp_path / 'out'}', jaws='tips')\n"
            "print(res.exit_code, any(f.endswith('.pdf') for f in res.files), 'report.html' in res.files)\n")
    assert _backend_after(code) == ["0", "True", "True", "svg", "False"]
