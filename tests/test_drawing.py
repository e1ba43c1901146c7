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
