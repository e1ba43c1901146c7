"""Tests for jawgen.drawing (the shop drawings) and the deterministic output folder: the PDFs open with pypdf,
are A4, carry every tip dimension, the title block and the design id; dates only from SOURCE_DATE_EPOCH;
identical inputs give byte-identical folders (the STEP files included)."""
from __future__ import annotations

import json

import pytest

import jawgen
from jawgen import drawing, pipeline, report
from tests.conftest import PARTS

pypdf = pytest.importorskip(
    "pypdf", reason="the drawing tests read the PDFs with pypdf: pip install -e '.[test]'"
)

EPOCH = "1766361600"  # 2025-12-22 00:00:00 UTC


@pytest.fixture(scope="module")
def lever_runs(tmp_path_factory):
    """Two runs of `jawgen design` on the lever with SOURCE_DATE_EPOCH set: (folder_1, folder_2, result_1)."""
    mp = pytest.MonkeyPatch()
    mp.setenv("SOURCE_DATE_EPOCH", EPOCH)
    part = jawgen.load_part(PARTS / "videotape-lever.toml")
    base = tmp_path_factory.mktemp("drawings")
    try:
        first = pipeline.run(part, base / "one", jaws="tips", robust=False)   # half the time of both styles
        pipeline.run(part, base / "two", jaws="tips", robust=False)
    finally:
        mp.undo()
    assert first.exit_code == 0, first.messages
    return base / "one", base / "two", first


def _f(value_mm: float, scale: float) -> str:
    """A length as the drawing writes it for the lever (cm: 3 decimals)."""
    return f"{value_mm / scale:.3f}"


@pytest.mark.slow
def test_identical_inputs_give_byte_identical_folders(lever_runs):
    one, two, _ = lever_runs
    names = sorted(p.name for p in one.iterdir())
    assert names == sorted(p.name for p in two.iterdir())
    assert {"drawing_left_tips.pdf", "drawing_right_tips.pdf", "jaw_right_tips.dxf", "report.html"} <= set(
        names
    )
    for name in names:
        assert (one / name).read_bytes() == (two / name).read_bytes(), name


@pytest.mark.slow
def test_drawings_carry_every_tip_dimension_and_the_title_block(lever_runs):
    one, _, result = lever_runs
    doc = json.loads((one / "design.json").read_text())
    assert doc["design_id"] == drawing.design_id(doc) and len(doc["design_id"]) == 16
    part = result.design.part
    html = (one / "report.html").read_text()
    for (side, style), profile in result.jaws.items():
        name = f"drawing_{side}_{style}.pdf"
        assert name in doc["files"] and f'href="{name}"' in html
        reader = pypdf.PdfReader(one / name)
        assert len(reader.pages) == 1
        box = reader.pages[0].mediabox
        assert (round(float(box.width)), round(float(box.height))) == (842, 595)  # A4 landscape, points
        assert reader.metadata["/CreationDate"] == reader.metadata["/ModDate"] == "D:20251222000000Z"
        text = reader.pages[0].extract_text()
        for tooth in profile.teeth:  # height, x from the datum, radius; and in mm (the lever is in cm)
            assert _f(tooth.centre[1], part.scale) in text, (name, tooth.name)
            assert _f(abs(tooth.centre[0]), part.scale) in text, (name, tooth.name)
            assert f"R{_f(tooth.radius, part.scale)}" in text
            assert f"{tooth.centre[1]:.3f}" in text
        a, b = (t.centre[0] for t in profile.teeth[:2])
        assert f"= {_f(abs(b - a), part.scale)}" in text  # xAB / xA'B'
        for field in ("part", "videotape-lever", "style", style, "material", "tolerance", "units", "cm",
                      "2025-12-22", jawgen.__version__, doc["design_id"]):
            assert field in text, (name, field)
        for check in ("tooth deflection", "tooth stress", "MPa (limit 355)"):   # item 5: strength figures
            assert check in text, (name, check)


def test_design_id_follows_the_part_and_the_tips():
    doc = {"part_input": {"outline": [[0, 0], [1, 0], [0, 1]]}, "tips": {"d_A": 1.0}, "tip_radius": 0.1,
           "target_angle_deg": 30.0, "units": "mm"}
    same = json.loads(json.dumps(doc))
    assert drawing.design_id(doc) == drawing.design_id(same)
    same["tips"]["d_A"] = 1.0000001
    assert drawing.design_id(doc) != drawing.design_id(same)


def test_title_block_takes_tolerance_and_material_from_the_design(lever_design_small, monkeypatch):
    design, profile = lever_design_small
    monkeypatch.delenv("SOURCE_DATE_EPOCH", raising=False)
    view = report.jaw_view(design, profile, "tips")
    block = dict(drawing.title_block(design, {"tolerance": 0.02, "material": "6061-T6"}, view, "tips"))
    assert block["tolerance"] == f"± 0.02 {design.part.units}" and block["material"] == "6061-T6"
    block = dict(drawing.title_block(design, {}, view, "tips"))
    assert block["tolerance"] == block["material"] == block["date"] == block["design id"] == "—"
    pdf = drawing.drawing_pdf(design, {"design_id": "0123456789abcdef"}, profile, "tips")
    meta = pypdf.PdfReader(__import__("io").BytesIO(pdf)).metadata
    assert "/CreationDate" not in meta and "/ModDate" not in meta  # no clock without SOURCE_DATE_EPOCH


@pytest.fixture(scope="module")
def lever_design_small(lever):
    from jawgen.cad import build, profiles

    design = jawgen.design(lever)
    return design, profiles.tips_profile(build.jaw_inputs(design)["right"])


def test_drawing_prints_the_teeth_strength_figures(lever_design_small):
    """Issue 15 item 5: the shop drawing's table carries each tooth's deflection and stress from checks.json
    (`report.strength_checks` picks that jaw's), as the report's jaw table does."""
    from jawgen import checks
    from jawgen.cad import build

    design, profile = lever_design_small
    inputs = build.jaw_inputs(design)["right"]
    report_doc = checks.run_checks(profile, None, inputs, label="right jaw (tips)").to_dict()
    strength = report.strength_checks(report_doc, "right", "tips")
    assert [c["name"] for c in strength] == ["tooth_deflection", "tooth_stress"]
    assert report.strength_checks(report_doc, "left", "tips") == []
    assert report.strength_checks(None, "right", "tips") == []
    pdf = drawing.drawing_pdf(design, {"design_id": "0123456789abcdef"}, profile, "tips", strength)
    text = pypdf.PdfReader(__import__("io").BytesIO(pdf)).pages[0].extract_text()
    assert "tooth deflection" in text and "tooth stress" in text and "MPa (limit 355)" in text, text
    assert "under 20 N, steel" in text, text


def test_table_lines_keep_every_cell_in_its_column():
    """The drawing's tables are plain-text lines (`drawing.table_lines`): every cell starts at its column's
    offset on its row's line, the header is ruled off, and a table wider than max_chars wraps its widest
    column onto continuation lines without losing a word."""
    header = ["feature", "x (cm)", "note"]
    rows = [["tip A centre", "0.083", "R 0.100"], ["hole 1 centre", "-0.340", "⌀ 0.340 thru, c'bore ⌀ 0.650"]]
    lines, rule = drawing.table_lines(rows, header)
    assert rule == 1 and len(lines) == 3
    starts = [0, len("hole 1 centre") + drawing.TABLE_COLUMN_GAP]
    starts.append(starts[1] + len("-0.340") + drawing.TABLE_COLUMN_GAP)
    for line, row in zip(lines, [header] + rows, strict=True):
        for start, cell in zip(starts, row, strict=True):
            assert line[start:start + len(cell)] == cell, (line, cell)
    narrow, rule = drawing.table_lines(rows, header, max_chars=40)
    assert rule == 1 and max(len(x) for x in narrow) <= 40 and len(narrow) > len(lines)
    assert " ".join(x[starts[2]:] for x in narrow[2:]).split() == rows[1][2].split()
    assert all(not x[:starts[2]].strip() for x in narrow[3:])       # continuation lines: other columns blank
    assert drawing.table_lines([["part", "lever"]]) == (["part  lever"], 0)


@pytest.mark.slow
def test_drawing_tables_carry_every_cell_and_the_tolerance(lever_runs):
    """Every cell of the feature table and of the title block is in the PDF's text, the tolerance's value
    too (the tables are drawn as monospaced lines, not matplotlib.table)."""
    one, _, result = lever_runs
    doc = json.loads((one / "design.json").read_text())
    design = result.design
    checks = json.loads((one / "checks.json").read_text())
    for (side, style), profile in result.jaws.items():
        view = report.jaw_view(design, profile, style)
        text = pypdf.PdfReader(one / view["drawing"]).pages[0].extract_text()
        words = set(text.split())
        heads, rows = report.jaw_table_rows(profile, view["xsign"], design.part.scale, design.part.units,
                                            report.strength_checks(checks, side, style))
        for cell in heads + [c for r in rows for c in r]:
            assert set(str(cell).split()) <= words, (view["drawing"], cell)
        block = dict(drawing.title_block(design, doc, view, style))
        assert block["tolerance"].startswith("± ") and block["tolerance"] in text
        for field, value in block.items():
            assert field in text and value in text, (view["drawing"], field, value)


def test_table_cells_are_the_lines_without_padding():
    """The drawing draws `drawing.table_cells` (one text a cell, no padding glyphs): every non-blank piece
    of `table_lines` is one cell at its column's offset on its line, nothing else."""
    header = ["feature", "x (cm)", "note"]
    rows = [["tip A centre", "0.083", "R 0.100"], ["tool radius", "", "R 0.100: every inside corner"]]
    cells, n_lines, rule = drawing.table_cells(rows, header, max_chars=40)
    lines, rule_lines = drawing.table_lines(rows, header, max_chars=40)
    assert (n_lines, rule) == (len(lines), rule_lines) and all(text.strip() == text for _, _, text in cells)
    for k, line in enumerate(lines):
        mine = [(start, text) for n, start, text in cells if n == k]
        rebuilt = ""
        for start, text in mine:
            assert not line[len(rebuilt):start].strip() and line[start:start + len(text)] == text
            rebuilt = line[:start + len(text)]
        assert rebuilt == line, (line, mine)
