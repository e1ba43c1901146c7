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

import functools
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


#: the tables' font: monospaced, so that the columns of a table line up on a character grid (cells drawn
#: straight onto the renderer, not matplotlib.table: its cells were a third of a drawing's time)
TABLE_FONT = "DejaVu Sans Mono"
#: a table's row pitch (multiples of its font size) and the gap between its columns (characters)
TABLE_LINE_PITCH, TABLE_COLUMN_GAP = 1.55, 2


def table_cells(rows, header=None, max_chars: int | None = None) -> tuple:
    """(cells, n_lines, rule): the rows (lists of strings, header first when given) laid out on a grid of
    characters, columns TABLE_COLUMN_GAP characters apart, each as wide as its widest cell; when that is
    wider than max_chars (characters), the widest column is narrowed and its cells wrapped onto continuation
    lines (the other columns blank there). cells: [(line, column offset in characters, text)] of every
    non-blank piece, line by line, left to right; n_lines: the table's lines (every line is one table row
    or a continuation of the row above it); rule: the index of the first line below the header (0 without
    one)."""
    table = ([list(header)] if header else []) + [list(r) for r in rows]
    ncols = max(len(r) for r in table)
    table = [r + [""] * (ncols - len(r)) for r in table]
    widths = [max(len(r[c]) for r in table) for c in range(ncols)]
    total = sum(widths) + TABLE_COLUMN_GAP * (ncols - 1)
    if max_chars is not None and total > max_chars:
        wide = max(range(ncols), key=lambda c: widths[c])
        widths[wide] = max(8, widths[wide] - (total - max_chars))
    starts = [sum(widths[:c]) + TABLE_COLUMN_GAP * c for c in range(ncols)]
    cells, n_lines, rule = [], 0, 0
    for k, row in enumerate(table):
        wrapped = [textwrap.wrap(cell, widths[c]) for c, cell in enumerate(row)]
        height = max(1, max(len(w) for w in wrapped))
        cells += [(n_lines + m, starts[c], piece) for m in range(height)
                  for c, pieces in enumerate(wrapped) if m < len(pieces) for piece in (pieces[m],)]
        n_lines += height
        if header and k == 0:
            rule = n_lines
    return cells, n_lines, rule


def table_lines(rows, header=None, max_chars: int | None = None) -> tuple:
    """(lines, rule): the table of `table_cells` as plain-text lines (each cell at its column's offset,
    padded with spaces, trailing blanks stripped); rule: the index of the first line below the header (0
    without one)."""
    cells, n_lines, rule = table_cells(rows, header, max_chars)
    lines = [""] * n_lines
    for line, start, text in cells:
        lines[line] = lines[line].ljust(start) + text
    return lines, rule


@functools.cache
def _cells_artist():
    """The matplotlib Artist class of a drawing's table (made once, on first use: matplotlib is imported
    only when a drawing is made). Its draw puts every cell of `table_cells` onto the renderer as one text
    at its grid position, the baseline half the font's ascent below the line's centre (as matplotlib's
    va="center_baseline" does): no layout pass (a monospaced cell's place is known) and no padding glyphs."""
    import matplotlib
    from matplotlib import font_manager
    from matplotlib.artist import Artist

    class TableCells(Artist):
        """cells [(line, column offset in characters, text)] drawn from (left, top) (figure fraction) on a
        grid of `advance` (figure fraction a character) by `pitch` (figure fraction a line), font prop."""

        def __init__(self, cells, left, top, advance, pitch, prop):
            super().__init__()
            self.cells, self.grid, self.prop = cells, (left, top, advance, pitch), prop

        def draw(self, renderer):
            if not self.get_visible():
                return
            left, top, advance, pitch = self.grid
            font = font_manager.get_font(font_manager.findfont(self.prop))
            ascent = font.get_sfnt_table("OS/2")["sTypoAscender"] / font.units_per_EM     # em
            drop = renderer.points_to_pixels(0.5 * ascent * self.prop.get_size_in_points())
            xy = self.get_figure(root=False).transFigure.transform(
                [(left + start * advance, top - (line + 0.5) * pitch) for line, start, _ in self.cells])
            xy[:, 1] -= drop
            if renderer.flipy():                    # Agg counts y from the top, as Text.draw allows for
                xy[:, 1] = renderer.get_canvas_width_height()[1] - xy[:, 1]
            gc = renderer.new_gc()
            gc.set_foreground(matplotlib.rcParams["text.color"])
            renderer.open_group("table", gid=self.get_gid())
            for (x, y), (_, _, text) in zip(xy.tolist(), self.cells, strict=True):
                renderer.draw_text(gc, x, y, text, self.prop, 0.0)
            renderer.close_group("table")
            gc.restore()
            self.stale = False

    return TableCells


def _table(fig, rect, rows, fontsize, header=None) -> None:
    """A table of strings drawn into the figure's rect (figure fraction: left, bottom, width, height) from its
    top left: its cells (`table_cells`) on a grid of the monospaced font's advance by TABLE_LINE_PITCH x
    fontsize, rules above the first line, under the header and below the last line."""
    from matplotlib.collections import LineCollection
    from matplotlib.font_manager import FontProperties
    from matplotlib.textpath import text_to_path

    left, bottom, width, height = rect
    fig_w, fig_h = (72.0 * v for v in fig.get_size_inches())        # points
    prop = FontProperties(family=TABLE_FONT, size=fontsize)
    advance = text_to_path.get_text_width_height_descent("0" * 10, prop, ismath=False)[0] / 10
    cells, n_lines, rule = table_cells(rows, header, int(width * fig_w / advance))
    pitch = TABLE_LINE_PITCH * fontsize / fig_h                      # figure fraction
    top = bottom + height
    fig.add_artist(_cells_artist()(cells, left, top, advance / fig_w, pitch, prop))
    chars = max(start + len(text) for _, start, text in cells)
    right = left + min(width, chars * advance / fig_w)
    rules = [top, top - (n_lines + 0.1) * pitch]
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
