"""Shop drawings: one PDF per jaw, `drawing_<side>_<style>.pdf` (jawgen issue 18, item 3).

Each page is A4 landscape (297 x 210 mm), drawn with matplotlib's PDF backend (vector; the text can be
searched and extracted): the dimensioned view of the report (`plots.jaw_drawing_figure`, the same
figure) on the left, the jaw's feature table (tip centres and radii, holes, sizes: `report.jaw_table_rows`) on
the right, and a title block below it: part, jaw, style, material and tolerance (from design.json when it has
them, else "—"), units, date, jawgen version and the design's id (`design_id`, also in design.json).

Deterministic: the date (title block, PDF CreationDate and ModDate) comes from SOURCE_DATE_EPOCH when it is
set and is left out otherwise (never the clock), so identical inputs give identical bytes.
"""
from __future__ import annotations

import hashlib
import io
import json
import os
import textwrap
from pathlib import Path

from . import plots, report
from ._version import __version__
from .reproducible import source_date

__all__ = ["A4_LANDSCAPE_IN", "design_id", "drawing_pdf", "write_drawings"]

#: the page (inches): A4 landscape
A4_LANDSCAPE_IN = (297 / 25.4, 210 / 25.4)
_NONE = "—"


def design_id(doc: dict) -> str:
    """The design's id: the first 16 hex digits of the SHA-256 of the part input and the design numbers (tips,
    tip radius, target angle) of a design.json dict, as canonical JSON. The same part and design give the same
    id on any machine; any change of an input or a tip gives another."""
    key = {k: doc.get(k) for k in ("part_input", "tips", "tip_radius", "target_angle_deg", "units")}
    text = json.dumps(key, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def _date() -> str:
    """The drawing's date: SOURCE_DATE_EPOCH's (YYYY-MM-DD) or "—"."""
    return source_date().strftime("%Y-%m-%d") if os.environ.get("SOURCE_DATE_EPOCH", "").strip() else _NONE


def _pdf_metadata(title: str) -> dict:
    """PDF Info: title, creator; CreationDate and ModDate only from SOURCE_DATE_EPOCH (None leaves them
    out)."""
    stamp = source_date() if os.environ.get("SOURCE_DATE_EPOCH", "").strip() else None
    return {"Title": title, "Creator": f"jawgen {__version__}", "Producer": f"jawgen {__version__}",
            "CreationDate": stamp, "ModDate": stamp}


def _text(value) -> str:
    return _NONE if value is None or value == "" else str(value)


def title_block(design, doc: dict, view: dict, style: str) -> list:
    """[(field, value)] of a jaw's title block (see the module docstring)."""
    tolerance = doc.get("tolerance")
    if isinstance(tolerance, (int, float)) and not isinstance(tolerance, bool):
        tolerance = f"± {tolerance:g} {design.part.units}"
    return [("part", design.part.name), ("jaw", f"{view['side']} ({view['tips']})"), ("style", style),
            ("material", _text(doc.get("material"))), ("tolerance", _text(tolerance)),
            ("units", f"{design.part.units} (angles in degrees)"), ("date", _date()),
            ("jawgen", __version__), ("design id", _text(doc.get("design_id")))]


#: the tables' font: monospaced, so that a table row is one string whose columns line up (a text per row,
#: not per cell: matplotlib.table's cells were a third of a drawing's time, 360 texts of the lever's 508)
TABLE_FONT = "DejaVu Sans Mono"
#: a table's row pitch (multiples of its font size) and the gap between its columns (characters)
TABLE_LINE_PITCH, TABLE_COLUMN_GAP = 1.55, 2


def table_lines(rows, header=None, max_chars: int | None = None) -> tuple:
    """(lines, rule): the rows (lists of strings, header first when given) as plain-text lines in columns
    TABLE_COLUMN_GAP characters apart, each column as wide as its widest cell; when that is wider than
    max_chars (characters), the widest column is narrowed and its cells wrapped onto continuation lines
    (the other columns blank there). rule: the index of the first line below the header (0 without one).
    Every line is one table row or a continuation of the row above it."""
    table = ([list(header)] if header else []) + [list(r) for r in rows]
    ncols = max(len(r) for r in table)
    table = [r + [""] * (ncols - len(r)) for r in table]
    widths = [max(len(r[c]) for r in table) for c in range(ncols)]
    total = sum(widths) + TABLE_COLUMN_GAP * (ncols - 1)
    if max_chars is not None and total > max_chars:
        wide = max(range(ncols), key=lambda c: widths[c])
        widths[wide] = max(8, widths[wide] - (total - max_chars))
    lines, rule = [], 0
    for k, row in enumerate(table):
        cells = [textwrap.wrap(cell, widths[c]) or [""] for c, cell in enumerate(row)]
        for m in range(max(len(c) for c in cells)):
            parts = [(cell[m] if m < len(cell) else "").ljust(widths[c]) for c, cell in enumerate(cells)]
            lines.append((" " * TABLE_COLUMN_GAP).join(parts).rstrip())
        if header and k == 0:
            rule = len(lines)
    return lines, rule


def _table(fig, rect, rows, fontsize, header=None) -> None:
    """A table of strings drawn into the figure's rect (figure fraction: left, bottom, width, height) from its
    top left: one monospaced text per line (`table_lines`), TABLE_LINE_PITCH x fontsize apart, rules above
    the first line, under the header and below the last line."""
    from matplotlib.collections import LineCollection
    from matplotlib.font_manager import FontProperties
    from matplotlib.textpath import text_to_path

    left, bottom, width, height = rect
    fig_w, fig_h = (72.0 * v for v in fig.get_size_inches())        # points
    advance = text_to_path.get_text_width_height_descent(
        "0" * 10, FontProperties(family=TABLE_FONT, size=fontsize), ismath=False)[0] / 10
    lines, rule = table_lines(rows, header, int(width * fig_w / advance))
    pitch = TABLE_LINE_PITCH * fontsize / fig_h                      # figure fraction
    top = bottom + height
    for k, line in enumerate(lines):
        fig.text(left, top - (k + 0.5) * pitch, line, fontsize=fontsize, family=TABLE_FONT,
                 va="center_baseline", ha="left")
    right = left + min(width, (max(len(x) for x in lines) * advance) / fig_w)
    rules = [top, top - (len(lines) + 0.1) * pitch]
    if rule:
        rules.insert(1, top - (rule + 0.1) * pitch)
    fig.add_artist(LineCollection([[(left, y), (right, y)] for y in rules], colors="0.3", linewidths=0.5,
                                  transform=fig.transFigure))


def drawing_pdf(design, doc: dict, profile, style: str, strength=()) -> bytes:
    """The PDF (bytes) of one jaw's shop drawing: design a jawgen Design, doc its design.json dict (with
    design_id), profile the JawProfile as the report gets it (canonical frame, mm), style "tips"/"swept";
    strength: that jaw's tooth_deflection / tooth_stress checks (checks.json dicts, `report.strength_checks`),
    printed in its feature table (issue 15, item 5)."""
    import matplotlib

    part = design.part
    view = report.jaw_view(design, profile, style)
    # Type 3 fonts (matplotlib's default) keep the text extractable; TrueType (42) subsetting costs 2.5x the
    # time
    with matplotlib.rc_context({"pdf.fonttype": 3}):
        fig = plots.jaw_drawing_figure(profile, scale=part.scale, units=part.units, xsign=view["xsign"],
                                       open_dir=view["open_dir"], title=f"{part.name}: {view['title']}",
                                       tolerance=report.drawing_tolerance(design))
        fig.set_size_inches(*A4_LANDSCAPE_IN)
        fig.axes[0].set_position((0.02, 0.16, 0.50, 0.76))      # the view: left, equal aspect kept
        for text in fig.texts:                                   # the view's notes: under it
            text.set_position((0.02, 0.02))
        fig.suptitle(f"{part.name}: {view['title']}", fontsize=12, y=0.975, va="top")
        heads, rows = report.jaw_table_rows(profile, view["xsign"], part.scale, part.units, strength)
        _table(fig, (0.54, 0.40, 0.45, 0.52), [[str(c) for c in r] for r in rows], 6.5, heads)
        fig.text(0.54, 0.935, "Tip positions and features (from the datum)", fontsize=9, fontweight="bold")
        block = title_block(design, doc, view, style)
        _table(fig, (0.54, 0.02, 0.45, 0.30), [[k, v] for k, v in block], 8)
        fig.text(0.54, 0.325, "Title block", fontsize=9, fontweight="bold")
        buffer = io.BytesIO()
        fig.savefig(buffer, format="pdf", metadata=_pdf_metadata(f"{part.name} {view['drawing']}"))
    return buffer.getvalue()


def write_drawings(design, out_dir, jaws, doc: dict, checks=None) -> list:
    """Write drawing_<side>_<style>.pdf of every jaw {(side, style): JawProfile} into out_dir; the names
    written, in the order of the jaws' keys. doc: the design's design.json dict (design_id, tolerance,
    material); checks: the jaws' CheckReport (or checks.json dict), whose tooth strength figures each
    drawing's table prints."""
    out = Path(out_dir)
    names = []
    for (side, style), profile in sorted(jaws.items()):
        name = report.jaw_view(design, profile, style)["drawing"]
        strength = report.strength_checks(checks, side, style)
        (out / name).write_bytes(drawing_pdf(design, doc, profile, style, strength))
        names.append(name)
    return names
