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


def _table_axes(fig, rect, rows, col_widths, fontsize, header=None):
    """A table of strings in an axes at rect (figure fraction) without frame."""
    ax = fig.add_axes(rect)
    ax.axis("off")
    table = ax.table(cellText=rows, colLabels=header, colWidths=col_widths, loc="upper left", cellLoc="left",
                     colLoc="left")
    table.auto_set_font_size(False)
    table.set_fontsize(fontsize)
    table.scale(1.0, 1.25)
    return ax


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
        widths = [0.27, 0.1, 0.1, 0.53] if len(heads) == 4 else [0.21, 0.08, 0.08, 0.47, 0.08, 0.08]
        _table_axes(fig, (0.54, 0.40, 0.45, 0.52), [[str(c) for c in r] for r in rows], widths, 6.5, heads)
        fig.text(0.54, 0.935, "Tip positions and features (from the datum)", fontsize=9, fontweight="bold")
        block = title_block(design, doc, view, style)
        _table_axes(fig, (0.54, 0.02, 0.45, 0.30), [[k, v] for k, v in block], [0.25, 0.75], 8)
        fig.text(0.54, 0.325, "Title block", fontsize=9, fontweight="bold")
        buffer = io.BytesIO()
        fig.savefig(buffer, format="pdf", metadata=_pdf_metadata(f"{part.name} {view['drawing']}"))
    import matplotlib.pyplot as plt  # loaded by plots already (with its backend)

    plt.close(fig)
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
