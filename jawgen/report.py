"""The design report: a self-contained `report.html` and an animation `grasp.gif` (jawgen issue 5, item 1).

`write_report(design, out_dir, checks=None, jaws=None)` writes both into `out_dir` and returns their names.
The HTML embeds every picture as a base64 data: URI (PNG, and the GIF), has no external resources and opens
offline.  Its sections (docs/report.md says how to read them): summary (and, for an infeasible part, the
reasons), the part and its inputs, the constrained toppling graph, the grasp pictures, the animation, the
design numbers and margins, the jaw drawings, the checks, the ranked alternatives.

Frames.  Everything is computed in the canonical frame (mm, the part toppling counter-clockwise) and drawn in
the display frame: part units, x mirrored back when the part was solved mirrored, so the user sees the part as
the part file gives it.  The grasp pictures use the right jaw's frame (the jaw carrying A) as the world frame:
a left-jaw point q sits at q + (left_in_right(θ), 0).  The animation uses a symmetric gripper instead (both
jaws close about a fixed centre, the part at rest during the approach), which is how a parallel gripper looks
from outside; the mechanics does not depend on this choice.  Jaw profiles are taken in their jaw frames (mm);
whether they are canonical or already mirrored back is read from their tooth centres.

Deterministic: no timestamps, fixed dpi and frame counts, PNGs without metadata.  matplotlib and Pillow are
imported only inside the functions that draw.
"""
from __future__ import annotations

import base64
import html
from pathlib import Path

import numpy as np
import shapely

from . import plots
from ._version import __version__
from .constants import tol
from .grasp.search import a_prime_centre
from .mechanics.heights import disc_contact, pose
from .mechanics.radius import landing_angles, rotate
from .plots import Scene

__all__ = ["REPORT_FILES", "write_report", "report_html", "chosen_candidate", "key_angles", "grasp_scene",
           "animation_scenes", "target_scenes", "profile_xsign", "jaw_gaps", "jaw_view", "jaw_table_rows",
           "strength_checks", "STRIP_STYLES"]

#: the files write_report writes, relative to out_dir
REPORT_FILES = ("report.html", "grasp.gif")
#: jaw styles drawn in the grasp pictures, in this order (one row of pictures per style present)
STRIP_STYLES = ("tips", "swept")
#: animation: frames while the jaws close in, frames while the part turns, hold time (ms)
N_APPROACH, N_TURN, HOLD_MS, FRAME_MS = 12, 36, 1500, 70
#: each jaw's approach distance in the animation, as a fraction of the part's size (illustrative)
APPROACH_FRACTION = 0.35

_ROLE = {"A": "toppling (first tip, right jaw)", "B": "fixturing (right jaw)",
         "A_prime": "constraining (first tip, left jaw)", "B_prime": "fixturing (left jaw)"}
_NAME = {"A": "A", "B": "B", "A_prime": "A′", "B_prime": "B′"}
_JAW_OF = {"A": "right", "B": "right", "A_prime": "left", "B_prime": "left"}


# ------------------------------------------------------------------------------------------------ helpers
def _sign(design) -> float:
    return -1.0 if design.part.geometry.mirrored else 1.0


def _deg(design, theta: float) -> float:
    """Canonical angle (rad) → the user's signed degrees."""
    return float(_sign(design) * np.degrees(theta))


def _physical_side(design, canonical_side: str) -> str:
    if not design.part.geometry.mirrored:
        return canonical_side
    return "left" if canonical_side == "right" else "right"


def _fmt(v, digits: int = 4) -> str:
    if v is None:
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        if not np.isfinite(v):
            return "–"
        s = f"{float(v):.{digits}g}"
        return "0" if s in ("-0", "0") else s
    if isinstance(v, (list, tuple, np.ndarray)):
        return "(" + ", ".join(_fmt(x, digits) for x in v) + ")"
    return str(v)


def _e(s) -> str:
    return html.escape(str(s), quote=True)


def _table(headers, rows, cls: str = "") -> str:
    head = "".join(f"<th>{_e(h)}</th>" for h in headers)
    body = "".join("<tr>" + "".join(c if isinstance(c, _Raw) else f"<td>{_e(c)}</td>" for c in row) + "</tr>"
                   for row in rows)
    return f'<table class="{cls}"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'


class _Raw(str):
    """A table cell given as HTML (already escaped)."""


def _ok_cell(ok) -> _Raw:
    if ok is None:
        return _Raw('<td class="na">–</td>')
    return _Raw('<td class="pass">pass</td>' if ok else '<td class="fail">FAIL</td>')


def _img(png: bytes, alt: str, mime: str = "image/png", cls: str = "fig") -> str:
    data = base64.b64encode(png).decode("ascii")
    return f'<img class="{cls}" alt="{_e(alt)}" src="data:{mime};base64,{data}">'


# --------------------------------------------------------------------------------------- what to draw
def chosen_candidate(design):
    """The A' candidate (jawgen.mechanics.analysis.Candidate) of the best design, or None for an infeasible
    part.

    The design's dA' is a tip-centre height; an ε candidate's centre is lifted by the tip radius along the A'
    edge's normal, so candidates are matched by their centre heights."""
    if design.best is None:
        return None
    cands = design.analysis.candidates
    return min(cands, key=lambda c: abs(a_prime_centre(design.part, c) - design.best.d_A_prime))


def _contact_id(g, theta, height, radius, side) -> str:
    c = disc_contact(pose(g, [theta]), height, radius, side)
    if c.edge[0] >= 0:
        return f"e{int(c.edge[0]) + 1}"
    if c.vertex[0] >= 0:
        return f"v{int(c.vertex[0]) + 1}"
    return "nothing"


def key_angles(design) -> list:
    """[(θ rad canonical, label), ...] of the grasp pictures: θ = 0, every trajectory break in (0, θd) (a
    landing or a change of the edge or vertex A or A' touches, with what changes), θt if reached before θd,
    and θd."""
    t = design.best.traj
    g = t.geometry
    td = t.theta_d
    out = [(0.0, "first touch")]
    landings = design.analysis.range.landings
    for b in t.breaks:
        if not (tol.angle_tie < b < td - tol.angle_tie):
            continue
        what = []
        for a, piv in landings:
            if abs(a - b) < tol.landing_match:
                what.append(f"lands: pivot → v{piv + 1}")
        d = max(tol.landing_side, tol.break_probe_rel * td)
        for name, side, h in (("A", "right", t.d_A), ("A_prime", "left", t.d_A_prime)):
            before = _contact_id(g, b - d, h, t.tip_radius, side)
            after = _contact_id(g, b + d, h, t.tip_radius, side)
            if before != after:
                what.append(f"{_NAME[name]}: {before} → {after}")
        out.append((float(b), "; ".join(what) or "break"))
    tt = design.analysis.range.theta_t
    if tt < td - tol.angle_tie:
        out.append((float(tt), "θt: COM over the pivot"))
    out.append((float(td), "θd: hold (B, B′ touch)"))
    out.sort(key=lambda x: x[0])
    return out


def profile_xsign(profile, design) -> float:
    """+1 if a JawProfile's tooth centres are in the canonical jaw frame of `design.best`, −1 if they are
    mirrored back (x negated), judged by the nearer fit of the tooth centres that have a design tip of the
    same name."""
    centres = design.best.centres
    err = {1.0: 0.0, -1.0: 0.0}
    for t in profile.teeth:
        if t.name in centres:
            c = np.asarray(centres[t.name], float)
            for s in err:
                err[s] += float(np.linalg.norm(np.asarray(t.centre, float) * np.array([s, 1.0]) - c))
    return 1.0 if err[1.0] <= err[-1.0] else -1.0


def _profile_side(profile, design) -> str:
    """The canonical jaw ("right" carries A and B) a profile belongs to, from its tooth names."""
    names = {t.name for t in profile.teeth}
    if names & {"A", "B"}:
        return "right"
    if names & {"A_prime", "B_prime"}:
        return "left"
    return profile.side if not design.part.geometry.mirrored else _physical_side(design, profile.side)


#: outlines drawn in the grasp pictures are simplified to this fraction of the part's size (well below a
#: pixel)
DRAW_SIMPLIFY = tol.draw_simplify_rel


def _jaw_rings(profile, xs: float, tol: float = 0.0):
    """Exterior and interior rings (canonical jaw frame, mm; simplified by tol mm for drawing) and holes
    ((centre, diameter), ...) of a profile."""
    S = np.array([xs, 1.0])
    poly = profile.polygon
    if tol > 0:
        poly = shapely.simplify(poly, tol, preserve_topology=True)
    polys = list(getattr(poly, "geoms", [poly]))
    out = []
    for p in polys:
        rings = ([np.asarray(p.exterior.coords)[:-1] * S]
                 + [np.asarray(r.coords)[:-1] * S for r in p.interiors])
        out.append(rings)
    holes = [(np.asarray(h.centre, float) * S, float(h.diameter)) for h in profile.holes]
    return out, holes


def grasp_scene(design, theta: float, *, jaws=None, style: str | None = None, frame: str = "right",
                approach: float = 0.0, label: str = ""):
    """A `plots.Scene` of the grasp at canonical angle θ (rad) in display coordinates (part units).

    frame "right": the right jaw's frame is the world (x = 0 where A touches at θ = 0); "gripper": both jaws
    close symmetrically about a fixed centre.  approach (mm): each jaw is that much further open (the part
    stays put). jaws, style: JawProfiles {(side, style): profile} and the style to draw (None: tips only)."""
    b = design.best
    t = b.traj
    g = t.geometry
    th = np.array([float(theta)])
    X = float(t.offset("right", th)[0])
    L = float(t.left_in_right(th)[0])
    base = -0.5 * L if frame == "gripper" else 0.0
    shift = {"right": base + approach, "left": base + L - approach}
    part = t.part_vertices("right", th)[0] + np.array([base, 0.0])
    p = pose(g, th)
    com = p.com[0] + np.array([X + base, 0.0])
    pivot = np.array([X + base, 0.0])
    tips = [(n, np.asarray(b.centres[n], float) + np.array([shift[_JAW_OF[n]], 0.0]), b.tip_radius)
            for n in ("A", "B", "A_prime", "B_prime")]
    jaw_list = []
    if jaws and style:
        for (_side, st), prof in sorted(jaws.items()):
            if st != style:
                continue
            cside = _profile_side(prof, design)
            rings_all, holes = _jaw_rings(prof, profile_xsign(prof, design), DRAW_SIMPLIFY * g.size)
            d = np.array([shift[cside], 0.0])
            for k, rings in enumerate(rings_all):
                jaw_list.append((f"{cside}/{st}", [r + d for r in rings],
                                 [(c + d, dia) for c, dia in holes] if k == 0 else []))
    S = np.array([_sign(design), 1.0]) / design.part.scale

    def tr(a):
        return np.asarray(a, float) * S

    return Scene(part=tr(part), com=tr(com), pivot=tr(pivot),
                 tips=tuple((n, tr(c), r / design.part.scale) for n, c, r in tips),
                 jaws=tuple((lab, tuple(tr(r) for r in rings), tuple((tr(c), dia / design.part.scale)
                                                                     for c, dia in holes))
                            for lab, rings, holes in jaw_list),
                 label=label)


def animation_scenes(design, jaws=None, style: str | None = None, n_approach: int = N_APPROACH,
                     n_turn: int = N_TURN):
    """(scenes, durations ms) of the grasp animation in the symmetric gripper frame: the jaws close from open
    (APPROACH_FRACTION of the part's size each) to first touch, then θ runs from 0 to θd at a uniform rate,
    then the hold frame stays HOLD_MS."""
    td = design.best.traj.theta_d
    opening = APPROACH_FRACTION * design.part.geometry.size
    u = design.part.units
    scenes, dur = [], []
    for k in range(n_approach):
        a = opening * (1.0 - k / n_approach)
        scenes.append(grasp_scene(design, 0.0, jaws=jaws, style=style, frame="gripper", approach=a,
                                  label=f"approach: each jaw {a / design.part.scale:.3g} {u} open"))
        dur.append(FRAME_MS)
    for k in range(n_turn + 1):
        th = td * k / n_turn
        lab = f"θ = {_deg(design, th):.1f}°" + (" (hold)" if k == n_turn else "")
        scenes.append(grasp_scene(design, th, jaws=jaws, style=style, frame="gripper", label=lab))
        dur.append(HOLD_MS if k == n_turn else FRAME_MS)
    return scenes, dur


def target_scenes(design, n_turn: int = N_TURN):
    """(scenes, durations ms) of the motion asked for, without tips (an infeasible part): the part rolls on
    the table from θ = 0 to θd about its pivot sequence, each new pivot where its vertex lands."""
    g = design.part.geometry
    td = design.analysis.theta_d
    angles, pivots = landing_angles(g.vertices)
    # the table x of each pivot: the previous pivot's plus the new pivot vertex's offset at its landing
    xs = [0.0]
    for j in range(1, len(angles)):
        rel = g.vertices[pivots[j]] - g.vertices[pivots[j - 1]]
        xs.append(xs[-1] + float(rotate(rel[None], angles[j])[0, 0]))
    S = np.array([_sign(design), 1.0]) / design.part.scale
    scenes, dur = [], []
    for k in range(n_turn + 1):
        th = td * k / n_turn
        p = pose(g, [th])
        j = int(np.searchsorted(angles, th, side="right") - 1)
        d = np.array([xs[j], 0.0])
        lab = f"asked: θ = {_deg(design, th):.1f}° (no design)"
        scenes.append(Scene(part=(p.vertices[0] + d) * S, com=(p.com[0] + d) * S, pivot=d * S, tips=(),
                            label=lab))
        dur.append(HOLD_MS if k == n_turn else FRAME_MS)
    return scenes, dur


# --------------------------------------------------------------------------------------------- sections
_CSS = """
body{font-family:-apple-system,"Segoe UI",Helvetica,Arial,sans-serif;margin:1.5em auto;max-width:1150px;\
color:#222;
line-height:1.4;padding:0 1em}
h1{font-size:1.6em;margin-bottom:.2em}\
h2{border-bottom:2px solid #1f4e89;padding-bottom:.15em;margin-top:1.8em}
h3{margin-bottom:.3em}
table{border-collapse:collapse;margin:.5em 0 1em 0;font-size:.9em}
th,td{border:1px solid #bbb;padding:.2em .55em;text-align:left;vertical-align:top}
th{background:#eef2f7}td.num{text-align:right;font-variant-numeric:tabular-nums}
td.pass{color:#176b1b;font-weight:bold}td.fail{color:#b00020;font-weight:bold;background:#fde7ea}td.na{color:#888}
.box{padding:.7em 1em;border-radius:6px;margin:1em 0}
.bad{background:#fde7ea;border:2px solid #b00020}.good{background:#e8f5e9;border:1px solid #2e7d32}
.warn{background:#fff4e5;border:1px solid #e65100}
.bad li{margin:.3em 0}img.fig{max-width:100%;height:auto;border:1px solid #ddd;margin:.3em 0}
.caption{font-size:.88em;color:#444;max-width:900px}\
nav a{margin-right:.8em}code{background:#f3f3f3;padding:0 .2em}
"""


def _inputs_section(design, dd) -> str:
    p = design.part
    u = p.units
    pi = dd.get("part_input", {})
    rng = design.analysis.range
    rows = [("name", p.name, ""), ("units", u, "all lengths in this report"),
            ("outline", "; ".join(_fmt(list(v), 5) for v in pi.get("outline", [])), f"{u}, part-file frame"),
            ("COM", _fmt(list(pi.get("com", [])), 5), u),
            ("thickness", _fmt(pi.get("thickness")), f"{u}, along Y"),
            ("mu_table", _fmt(pi.get("mu_table")), "table–part friction (low, high)"),
            ("mu_tip", _fmt(pi.get("mu_tip")), "tip–part friction (low, high)"),
            ("epsilon (ε)", _fmt(pi.get("epsilon")), f"{u}, vertex-location uncertainty"),
            ("com_uncertainty", _fmt(pi.get("com_uncertainty")), u)]
    if "target_angle" in pi:
        rows.append(("target angle θd", _fmt(pi["target_angle"]), f"deg, {dd.get('direction', '')} about the "
                                                                  "pivot"))
    if "target_edge" in pi:
        rows.append(("target edge", f"e{pi['target_edge']}", "ends on the table"))
    rows.append(("θd used", _fmt(dd.get("target_angle_deg")), "deg"))
    if pi.get("d_A_prime"):
        rows.append(("dA′ asked for", _fmt(pi["d_A_prime"]), u))
    grip_units = {"grip_force": "N", "angle_tol_deg": "deg", "drive": "jaw drive the verdicts assume",
                  "max_finger_mass": "kg", "max_moment": "N·m"}
    for k, v in pi.get("gripper", {}).items():
        if k == "interface":  # the holes themselves are on the drawings
            face = (f"{len(v.get('screws', []))} screws, {len(v.get('pins', []))} pins on a "
                    f"{_fmt(v.get('length'))} × {_fmt(v.get('height'))} mounting face"
                    + (f", top {_fmt(v['top'])}" if "top" in v else ""))
            rows.append(("gripper.interface", face, f"{u}; {v.get('source') or 'inline'}, see the drawings"))
            continue
        rows.append((f"gripper.{k}", _fmt(v), grip_units.get(k, u)))
    if p.gripper.stroke is None:
        rows.append(("gripper.stroke", "none", "no stroke limit"))
    rows.append(("θt", _fmt(_deg(design, rng.theta_t)), "deg: the COM passes over the pivot"))
    rows.append(("θn", _fmt(_deg(design, rng.theta_n)), "deg: the next stable orientation"))
    for a, piv in rng.landings:
        rows.append(("landing", _fmt(_deg(design, a)), f"deg: pivot → v{piv + 1}"))
    return _table(("input", "value", "unit / meaning"), rows)


def _part_png(design) -> bytes:
    p, g = design.part, design.part.geometry
    V = g.to_file_frame(g.vertices)
    com = g.to_file_frame(g.com)
    tips = []
    r = p.gripper.tip_radius
    p0 = pose(g, [0.0])
    if design.best is not None:
        b = design.best
        for name, side, h in (("A", "right", b.d_A), ("A_prime", "left", b.d_A_prime)):
            c = disc_contact(p0, h, r, side)
            if c.found[0]:
                tips.append((name, g.to_file_frame(c.centre[0]), r / p.scale))
        title = "The part (part-file frame) with A and A′ at θ = 0"
    else:
        for cand in design.analysis.candidates:
            c = disc_contact(p0, a_prime_centre(p, cand), r, "left")
            if c.found[0]:
                tips.append(("A_prime", g.to_file_frame(c.centre[0]), r / p.scale))
        title = "The part (part-file frame) with every A′ candidate at θ = 0"
    fig = plots.part_figure(V, com, p.units, tips=tips, title=title)
    return plots.figure_png(fig)


def _graph_section(design) -> str:
    a = design.analysis
    u = design.part.units
    out = []
    cap = ('<p class="caption">Heights above the table over the rotation θ (the paper\'s Figure 7). Black: '
           'R(θ), the '
           "COM height; grey: the right-chain vertex heights V<sub>i</sub>; solid colours: rolling heights "
           "H<sub>i</sub> (on edge e<sub>i</sub>, tip A must stay above H<sub>i</sub> while the part rolls); "
           "dashed: jamming heights J<sub>i</sub> (A must stay below while it settles); dotted: the closing "
           "limit (below it, closing the jaws turns the part back); purple dash-dot: the constraining tip's "
           "height dA′; green band: the feasible toppling heights dA; red: the chosen dA; vertical dashed "
           "lines: landings (the pivot moves on), orange: θt. The curves are for point contacts; with round "
           "tips the search re-checks the chosen tip-centre heights exactly.</p>")
    if design.best is not None:
        cand = chosen_candidate(design)
        fig = plots.toppling_graph_figure(a, cand, d_A=design.best.d_A / design.part.scale,
                                          title=f"Constrained toppling graph: {design.part.name}, dA′ = "
                                                f"{cand.d_A_prime:.4g} {u} (chosen), dA = "
                                                f"{design.best.d_A / design.part.scale:.4g} {u}")
        out.append(_img(plots.figure_png(fig), "constrained toppling graph of the chosen dA'"))
        band = ", ".join(f"[{lo:.4g}, {hi:.4g}]" for lo, hi in cand.feasible_d_A) or "none"
        out.append(f"<p>Feasible dA for this dA′ (point contacts): {_e(band)} {_e(u)}. The candidate's dA′ "
                   f"{cand.d_A_prime:.4g} {_e(u)} is the ε placement or the requested height; the tip centre "
                   f"sits at {design.best.d_A_prime / design.part.scale:.4g} {_e(u)}.</p>")
    else:
        out.append("<p>No A′ candidate admits a toppling height that works over the whole motion: every "
                   "candidate's graph is drawn; the reasons above name the criterion, the edge and the angle "
                   "that fail.</p>")
        for cand in a.candidates:
            edge = f"e{cand.edge}" if cand.edge else "no edge"
            fig = plots.toppling_graph_figure(a, cand, title=f"{design.part.name}: dA′ = "
                                                             f"{cand.d_A_prime:.4g} {u} (A′ on {edge})")
            out.append(_img(plots.figure_png(fig), f"constrained toppling graph, dA' = {cand.d_A_prime:.4g}"))
    out.append(cap)
    return "\n".join(out)


def _jaw_styles(jaws) -> list:
    if not jaws:
        return []
    present = {st for (_, st) in jaws}
    return [s for s in STRIP_STYLES if s in present] + sorted(present - set(STRIP_STYLES))


def jaw_gaps(design, jaws) -> dict:
    """{style: smallest distance (mm) between the two jaws' profiles at θd} (the jaws are closest at θd: they
    only close), 0 when they touch or overlap; styles with both sides only."""
    t = design.best.traj
    L = float(t.left_in_right([t.theta_d])[0])
    out = {}
    for st in _jaw_styles(jaws):
        placed = {}
        for (_side, s), prof in jaws.items():
            if s != st:
                continue
            cside = _profile_side(prof, design)
            xs = profile_xsign(prof, design)
            geom = shapely.transform(prof.polygon, lambda c, xs=xs: c * np.array([xs, 1.0]))
            placed[cside] = shapely.affinity.translate(geom, L if cside == "left" else 0.0)
        if len(placed) == 2:
            out[st] = float(shapely.distance(placed["right"], placed["left"]))
    return out


def _strip_section(design, jaws) -> str:
    angles = key_angles(design)
    u = design.part.units
    styles = _jaw_styles(jaws) or [None]
    scenes = []
    for st in styles:
        for th, lab in angles:
            head = f"θ = {_deg(design, th):.2f}°"
            scenes.append(grasp_scene(design, th, jaws=jaws, style=st,
                                      label=f"{head}: {lab}" + (f" [{st}]" if st else "")))
    bounds = plots.scene_bounds(scenes)
    ncols = min(4, len(angles))
    fig = plots.grasp_strip_figure(scenes, u, ncols=ncols, bounds=bounds)
    rows = [(f"{_deg(design, th):.3f}", lab) for th, lab in angles]
    where = ("the right jaw's frame" if not design.part.geometry.mirrored else
             "the frame of the jaw carrying A (the user's left jaw: the part is solved mirrored)")
    return "\n".join([
        _img(plots.figure_png(fig), "grasp pictures at the key angles"),
        '<p class="caption">The part (blue; dot: COM, triangle: pivot) and the tips (discs: A red, B '
        'orange, A′ '
        "purple, B′ green) at θ = 0, at every change of the edge or vertex a first tip touches and every "
        f"landing, at θt if the motion reaches it, and at θd. Drawn in {where}: x = 0 where A touches at θ = "
        "0, z = 0 the table. "
        + ("The jaw profiles are drawn in grey, one row per style. " if jaws else
           "No jaw profiles were given: the grey lines join the two tips of one jaw. ")
        + "B and B′ must touch only at θd.</p>",
        _table(("θ (deg)", "event"), rows), _gap_note(design, jaws)])


def _gap_note(design, jaws) -> str:
    if not jaws:
        return ""
    gaps = jaw_gaps(design, jaws)
    if not gaps:
        return ""
    u, sc = design.part.units, design.part.scale
    c = design.part.gripper.clearance
    rows = []
    for st, gap in gaps.items():
        ok = gap > c
        rows.append((st, _Raw(f'<td class="num">{gap / sc:.4g}</td>'), _ok_cell(ok),
                     "the jaws stay apart" if ok else "the two jaws touch or come closer than the clearance: "
                                                      "they would collide with each other at θd"))
    return ("<h3>Jaw to jaw</h3>" + _table(("style", f"smallest gap between the jaws at θd ({u})", "result",
                                            "note"),
                                          rows))


def _numbers_section(design, dd) -> str:
    b = design.best
    u = design.part.units
    tips = dd["tips"]
    contacts = dd["contacts"]
    edges = dd["contact_edges"]
    key = {"A": "d_A", "A_prime": "d_A_prime", "B": "d_B", "B_prime": "d_B_prime"}
    rows = []
    for n in ("A", "B", "A_prime", "B_prime"):
        c = contacts.get(n, {})
        e = edges.get(n)
        e_txt = " → ".join(f"e{x}" for x in e) if isinstance(e, list) else (f"e{e}" if e else "–")
        where = f"v{c['vertex']}" if c.get("vertex") else e_txt
        x_jaw = b.centres[n][0] / design.part.scale * _sign(design)
        rows.append((_NAME[n], _ROLE[n], _physical_side(design, _JAW_OF[n]),
                     _Raw(f'<td class="num">{tips[key[n]]:.4g}'
                                                                                   "</td>"),
                     _Raw(f'<td class="num">{x_jaw:.4g}</td>'), _fmt(c.get("point"), 5), where))
    t1 = _table(("tip", "role", "jaw", f"height ({u})", f"x in its jaw frame ({u})",
                 f"contact at θd ({u}, part-file frame)", "edge touched"), rows)
    offs = _table(("offset", f"value ({u})", "meaning"), [
        ("xAB", f"{tips['x_AB']:.4g}", "x_B − x_A, tip centres, world X"),
        ("xA′B′", f"{tips['x_A_prime_B_prime']:.4g}", "x_B′ − x_A′, tip centres, world X"),
        ("tip radius", f"{b.tip_radius / design.part.scale:.4g}", "every tip is a disc of this radius")])
    meaning = {
        "toppling": "how far dA may move up or down and the part still topples to θd",
        "rolling": "height margin to the rolling heights H_i over θ",
        "jamming": "height margin to the jamming heights J_i while settling (– if the motion does not "
                   "settle)",
        "closing": "height margin to the closing limit",
        "accessibility": "how far B or B′ may move in height and stay accessible",
        "early_touch_clearance": "smallest gap between B or B′ and the part before θd − angle tolerance",
        "form_closure": "frictionless form-closure margin of A, A′, B, B′ at θd (dimensionless, > 0 holds)"}
    mrows = []
    for k, v in dd["margins"].items():
        unit = "–" if k == "form_closure" else u
        mrows.append((k, _Raw(f'<td class="num">{_fmt(v)}</td>'), unit, meaning.get(k, "")))
    mrows.append(("score", _Raw(f'<td class="num">{_fmt(dd.get("score"))}</td>'), "–",
                  "the smallest normalised margin: the ranking key"))
    return "\n".join(["<h3>Tips</h3>", t1, "<h3>Offsets</h3>", offs, "<h3>Margins</h3>",
                      _table(("margin", "value", "unit", "meaning"), mrows)])


#: checks whose value and limit are lengths (mm in checks.json); any other check is shown as it is
_LENGTH_CHECKS = {"body_clearance", "material_penetration", "tip_penetration", "tip_access", "tip_touch",
                  "teeth_reach", "nose_deviation", "table_gap", "wall_min", "tool_radius", "stroke",
                  "tooth_deflection"}


def _check_unit(c) -> str:
    if c.get("unit"):
        return c["unit"]
    name = c.get("name", "")
    if name == "wall_min" and not c.get("ok") and c.get("limit") == 1.0:
        # wall_min reports a piece count when it fails that way
        return "pieces"
    if name in _LENGTH_CHECKS:
        return "mm"
    return {"volume": "mm³", "one_body": "bodies", "stl_roundtrip": "faces", "tooth_stress": "MPa"}.get(name,
                                                                                                        "")


#: `where` keys of checks.json left out of the report (they repeat the jaw column or are internal)
_WHERE_SKIP = {"jaw", "style", "label", "pose_index"}


def _where_item(key, value, scale, units) -> str:
    """One entry of a check's `where` (checks.json: points, distances in mm, areas in mm², angles in degrees)
    in the report's units."""
    num = lambda v: isinstance(v, (int, float)) and not isinstance(v, bool)
    if key in ("point", "part_point") and isinstance(value, (list, tuple)) and len(value) == 2 and all(
            num(v) for v in value):
        what = "at" if key == "point" else "part point"
        return f"{what} ({_fmt(value[0] / scale)}, {_fmt(value[1] / scale)}) {units}"
    if key == "theta_deg" and num(value):
        return f"θ {_fmt(value)}°"
    if key.endswith("_deg"):
        return f"{key[:-4].replace('_', ' ')} {_fmt(value)}°"
    if key in ("area", "area_limit") and num(value):
        return f"{key.replace('_', ' ')} {_fmt(value / scale ** 2)} {units}²"
    if key == "distances" and isinstance(value, dict):
        return "distances " + ", ".join(f"{_NAME.get(k, k)} {_fmt(v / scale if num(v) else v, 3)}"
                                        for k, v in value.items()) + f" {units}"
    if key == "tip":
        return f"tip {_NAME.get(value, value)}"
    return f"{key} {_fmt(value)}"


def _checks_section(design, checks) -> str:
    if checks is None:
        return "<p>No checks were run (no jaws were built).</p>"
    d = checks.to_dict() if hasattr(checks, "to_dict") else dict(checks)
    u, sc = design.part.units, design.part.scale
    rows = []
    for c in d.get("checks", []):
        unit = _check_unit(c)
        val, lim = c.get("value"), c.get("limit")
        if unit == "mm":
            val = None if val is None else val / sc
            lim = None if lim is None else lim / sc
            unit = u
        where = c.get("where") or {}
        jaw = "/".join(str(where[k]) for k in ("jaw", "style") if k in where)
        extra = ", ".join(_where_item(k, v, sc, u) for k, v in where.items() if k not in _WHERE_SKIP)
        rows.append((_ok_cell(c.get("ok")), c.get("name", ""), jaw, _Raw(f'<td class="num">{_fmt(val)}</td>'),
                     _Raw(f'<td class="num">{_fmt(lim)}</td>'), unit, extra, c.get("message", "")))
    n_bad = sum(1 for c in d.get("checks", []) if not c.get("ok"))
    head = (f'<p class="box {"good" if d.get("ok") else "bad"}">{len(rows)} checks, '
            f"{n_bad} failed.</p>")
    return head + _table(("result", "check", "jaw", "value", "limit", "unit", "where", "message"), rows)


def _alternatives_section(design, dd) -> str:
    u = design.part.units
    allt = [dict(dd, rank=1)] + [dict(a, rank=i + 2) for i, a in enumerate(dd.get("alternatives", []))]
    rows = []
    for a in allt:
        t, m = a["tips"], a["margins"]
        rows.append([str(a["rank"])] + [_Raw(f'<td class="num">{_fmt(t[k])}</td>') for k in
                                        ("d_A", "d_A_prime", "d_B", "d_B_prime", "x_AB", "x_A_prime_B_prime")]
                    + [_Raw(f'<td class="num">{_fmt(m.get(k))}</td>') for k in
                       ("toppling", "accessibility", "form_closure")]
                    + [_Raw(f'<td class="num">{_fmt(a.get("score"))}</td>'),
                       " → ".join(f"e{x}" for x in a["contact_edges"]["A"]), f"e{a['contact_edges']['B']}",
                       f"e{a['contact_edges']['B_prime']}"])
    heads = ("rank", f"dA ({u})", f"dA′ ({u})", f"dB ({u})", f"dB′ ({u})", f"xAB ({u})", f"xA′B′ ({u})",
             f"toppling margin ({u})", f"accessibility ({u})", "form closure", "score", "A on", "B on",
             "B′ on")
    return (_table(heads, rows) + '<p class="caption">Rank 1 is the chosen design; the others are the next '
                                  'best by '
            "score (the smallest normalised margin), distinct in their four heights.</p>")


def _jaw_table(profile, xs, scale, units, strength=()) -> str:
    return _table(*jaw_table_rows(profile, xs, scale, units, strength))


def jaw_table_rows(profile, xs: float, scale: float, units: str, strength=()) -> tuple:
    """(headers, rows) of a jaw's feature table: tip centres and radii, holes, extent, size, tool radius and
    clearance as coordinates from the datum (part units, x times xs; also mm when the unit is not mm); the
    web that carries cut-off teeth, and the teeth's strength checks (checks.json dicts in strength)."""
    dec = {"mm": 2, "cm": 3, "in": 4, "m": 5}.get(units, 3)
    f = lambda v: f"{v / scale:.{dec}f}"
    mm = units != "mm"
    rows = []
    for t in profile.teeth:
        c = np.asarray(t.centre, float)
        row = [f"tip {_NAME.get(t.name, t.name)} centre", f(xs * c[0]), f(c[1]), f"R {f(t.radius)}"]
        if mm:
            row += [f"{xs * c[0]:.3f}", f"{c[1]:.3f}"]
        rows.append(row)
    for k, h in enumerate(profile.holes):
        c = np.asarray(h.centre, float)
        row = [f"hole {k + 1} centre", f(xs * c[0]), f(c[1]),
               f"⌀ {f(h.diameter)} thru, c'bore ⌀ {f(h.cbore_diameter)} × {f(h.cbore_depth)}"]
        if mm:
            row += [f"{xs * c[0]:.3f}", f"{c[1]:.3f}"]
        rows.append(row)
    x0, z0, x1, z1 = profile.bbox
    xa, xb = sorted((xs * x0, xs * x1))
    for name, x, z in (("profile extent, min", xa, z0), ("profile extent, max", xb, z1)):
        row = [name, f(x), f(z), ""]
        if mm:
            row += [f"{x:.3f}", f"{z:.3f}"]
        rows.append(row)
    rows.append(["size (width × height)", f(xb - xa), f(z1 - z0), f"finger width along Y {f(profile.width)}"]
                + ([f"{xb - xa:.3f}", f"{z1 - z0:.3f}"] if mm else []))
    rows.append(["tool radius", "", "", f"R {f(profile.tool_radius)}: every inside corner at least this"]
                + (["", ""] if mm else []))
    rows.append(["clearance", "", "", f"{f(profile.clearance)}: jaw to part away from the tips"]
                + (["", ""] if mm else []))
    # teeth the sweep cuts off, carried by a web (issue 15)
    if profile.carried:
        face = "−Y" if profile.side == "right" else "+Y"
        wx0, wz0, wx1, wz1 = profile.web.bounds
        wa, wb = sorted((xs * wx0, xs * wx1))
        rows.append([f"web on the {face} face", f"{f(wa)} … {f(wb)}", f"{f(wz0)} … {f(wz1)}",
                     f"thickness {f(profile.web_thickness)} beyond the finger face (y = {face[0]}"
                     f"{f(profile.width / 2)}); carries the teeth the part's sweep cuts off (DXF layer WEB)"]
                    + ([f"{wa:.3f} … {wb:.3f}", f"{wz0:.3f} … {wz1:.3f}"] if mm else []))
    for c in strength or ():
        unit = "MPa" if c["name"] == "tooth_stress" else units
        value, limit = (c["value"], c["limit"]) if unit == "MPa" else (c["value"] / scale, c["limit"] / scale)
        where = c.get("where") or {}
        rows.append([c["name"].replace("_", " "), "", "",
                     f"tip {_NAME.get(where.get('tip'), where.get('tip'))} ({where.get('kind')}): "
                     f"{_fmt(value)} {unit} (limit {_fmt(limit)}) under {_fmt(where.get('grip_force_n'))} N, "
                     f"{where.get('material')}"] + (["", ""] if mm else []))
    heads = ["feature", f"x ({units})", f"z ({units})", "note"] + (["x (mm)", "z (mm)"] if mm else [])
    return heads, rows


def strength_checks(checks, side: str, style: str) -> list:
    """The tooth_deflection and tooth_stress checks (checks.json dicts) of one jaw, for its feature table
    (`jaw_table_rows`): checks a CheckReport, a checks.json dict or None (then [])."""
    doc = checks.to_dict() if hasattr(checks, "to_dict") else checks or {}
    label = f"{side} jaw ({style})"
    return [c for c in doc.get("checks", []) if c.get("name") in ("tooth_deflection", "tooth_stress")
            and (c.get("where") or {}).get("label") == label]


def drawing_tolerance(design) -> float | None:
    """The ± (mm) the drawings print on the tip dimensions: the design's tolerance (`grasp.tolerance`), or the
    gripper's clearance when tighter (the jaw body keeps that gap from the part's sweep: a larger move of the
    machined tips could make the body touch).  None without a design or a computed tolerance."""
    best = design.best
    if best is None or best.tolerance is None:
        return None
    return min(best.tolerance, design.part.gripper.clearance)


def jaw_view(design, profile, style: str) -> dict:
    """How a jaw profile is drawn for the user: {"side": the jaw as the user names it ("right"/"left", the jaw
    files' side), "tips": "A, B" or "A′, B′", "title", "xsign" (profile x → display x), "open_dir" (display x
    from the body towards the part), "drawing": its PDF's name, drawing_<side>_<style>.pdf}."""
    cside = _profile_side(profile, design)
    side = _physical_side(design, cside)
    tips = "A, B" if cside == "right" else "A′, B′"
    return {"side": side, "tips": tips, "title": f"{side} jaw ({tips}), style “{style}”, {design.part.units}",
            "xsign": profile_xsign(profile, design) * _sign(design),
            "open_dir": (-1.0 if cside == "right" else 1.0) * _sign(design),
            "drawing": f"drawing_{side}_{style}.pdf"}


def _drawings_section(design, jaws, drawings=(), checks=None) -> str:
    if not jaws:
        return "<p>No jaw profiles were given (jaws not built): only the tip positions above apply.</p>"
    sc, u = design.part.scale, design.part.units
    out = []
    order = {s: i for i, s in enumerate(STRIP_STYLES)}
    for (side, st), prof in sorted(jaws.items(), key=lambda kv: (order.get(kv[0][1], 9), kv[0][0] != "right",
                                                                 kv[0])):
        view = jaw_view(design, prof, st)
        xs, title = view["xsign"], view["title"]
        fig = plots.jaw_drawing_figure(prof, scale=sc, units=u, xsign=xs, open_dir=view["open_dir"],
                                       title=title,
                                       tolerance=drawing_tolerance(design))
        out.append(f"<h3>{_e(title)}</h3>")
        if view["drawing"] in drawings:
            out.append(f'<p><a href="{_e(view["drawing"])}">{_e(view["drawing"])}</a>: the drawing for the '
                       'shop '
                       "(A4, title block, tip table)</p>")
        out.append(_img(plots.figure_png(fig), f"dimensioned drawing: {title}"))
        out.append(_jaw_table(prof, xs, sc, u, strength_checks(checks, side, st)))
    out.append('<p class="caption">Profiles in the XZ plane, extruded along Y. Datum x = 0: where the jaw\'s '
               'first tip '
               "(A or A′) touches the part at θ = 0; z = 0: the table. Tip heights are the disc centres' "
               "heights above the table; the table also lists the mm values when the part's unit is not "
               "mm.</p>")
    return "\n".join(out)


# ------------------------------------------------------------------------------------------------ report
def report_html(design, checks=None, jaws=None, gif: bytes | None = None, drawings=()) -> str:
    """The report as one self-contained HTML string (see the module docstring); `gif` embeds the animation;
    drawings: names of the shop drawings (PDF) beside it, linked from the jaw drawings."""
    dd = design.to_dict()
    p = design.part
    u = p.units
    secs = []
    nav = [("inputs", "Part and inputs"), ("graph", "Toppling graph")]
    if design.feasible:
        nav += [("grasp", "Grasp pictures"), ("design", "Design numbers"), ("jaws", "Jaw drawings"),
                ("checks", "Checks"), ("alternatives", "Alternatives")]
    head = [f"<h1>jawgen report: {_e(p.name)}</h1>",
            "<nav>" + "".join(f'<a href="#{k}">{_e(v)}</a>' for k, v in nav) + "</nav>"]
    if design.feasible:
        t = dd["tips"]
        head.append(f'<div class="box good"><b>Feasible.</b> Target θd = {dd["target_angle_deg"]:.4g}° '
                    f'({_e(dd["direction"])}). Tips (centre heights, {_e(u)}): dA = {t["d_A"]:.4g}, '
                    f'dA′ = {t["d_A_prime"]:.4g}, dB = {t["d_B"]:.4g}, dB′ = {t["d_B_prime"]:.4g}; xAB = '
                    f'{t["x_AB"]:.4g}, xA′B′ = {t["x_A_prime_B_prime"]:.4g}; tip radius '
                    f'{dd["tip_radius"]:.4g}. Jaw drive: {_e(dd.get("drive", "symmetric"))} (the verdicts '
                    f'assume it). {len(design.alternatives)} alternatives.</div>')
        gaps = jaw_gaps(design, jaws) if jaws else {}
        touching = [st for st, gap in gaps.items() if gap <= p.gripper.clearance]
        if touching:
            head.append('<div class="box bad"><b>The two jaws collide:</b> in the style(s) ' +
                        ", ".join(f"“{_e(st)}”" for st in touching) + " the left and right jaws touch or "
                                                                      "come "
                        "closer than the clearance at θd (see Grasp pictures, Jaw to jaw).</div>")
        if checks is not None and not checks.ok:
            bad = [c for c in checks.to_dict()["checks"] if not c["ok"]]
            head.append('<div class="box bad"><b>Checks failed:</b><ul>' + "".join(
                f"<li>{_e(c['name'])}: {_e(c['message'])}</li>" for c in bad) + "</ul></div>")
    else:
        head.append('<div class="box bad" id="reasons"><b>No design: this part cannot be re-oriented with '
                    'the given '
                    "inputs.</b><ul>" + "".join(f"<li>{_e(r)}</li>" for r in design.reasons) + "</ul></div>")
    dropped = int(design.part.geometry.dropped_points)
    if dropped:
        head.append(f'<div class="box" id="dropped"><b>Note:</b> {dropped} outline point(s) inside the '
                    'convex hull '
                    "or collinear were dropped: the tips touch only the hull, and the design is for "
                    "it.</div>")
    secs.append("\n".join(head))
    secs.append('<h2 id="inputs">The part and its inputs</h2>' + _img(_part_png(design), "the part") +
                '<p class="caption">Vertices v1…vn and edges e1…en as the paper numbers them: v1 is the '
                'pivot C of '
                "the resting pose, e1 the edge on the table, counter-clockwise (for a part solved mirrored, "
                "clockwise as drawn here). Reasons and tables name edges this way.</p>"
                + _inputs_section(design, dd))
    secs.append('<h2 id="graph">Constrained toppling graph</h2>' + _graph_section(design))
    if design.feasible:
        secs.append('<h2 id="grasp">Grasp pictures</h2>' + _strip_section(design, jaws))
        if gif is not None:
            secs.append('<h3>Animation</h3>' + _img(gif, "animation of the grasp", mime="image/gif") +
                        '<p class="caption">The same motion as grasp.gif: the jaws close in (a symmetric '
                        'parallel '
                        "gripper, the part at rest), the part turns from θ = 0 to θd, and is held.</p>")
        secs.append('<h2 id="design">Design numbers and margins</h2>' + _numbers_section(design, dd))
        secs.append('<h2 id="jaws">Jaw drawings</h2>' + _drawings_section(design, jaws, drawings, checks))
        secs.append('<h2 id="checks">Checks</h2>' + _checks_section(design, checks))
        secs.append('<h2 id="alternatives">Ranked alternatives</h2>' + _alternatives_section(design, dd))
    elif gif is not None:
        secs.append('<h2 id="motion">The motion asked for</h2>' + _img(gif, "animation of the motion asked "
                                                                            "for",
                                                                       mime="image/gif") +
                    '<p class="caption">The part rolling on the table from θ = 0 to the target θd about its '
                    'pivot '
                    "sequence (grasp.gif): what a grasp would have to do. No tips are drawn: no design "
                    "exists.</p>")
    body = "\n".join(secs)
    return ('<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n<title>jawgen report: '
            f'{_e(p.name)}'
            f"</title>\n<style>{_CSS}</style>\n</head>\n<body>\n{body}\n<footer><p class=\"caption\">jawgen "
            f"{_e(__version__)}. Lengths in {_e(u)}, angles in degrees.</p></footer>\n</body>\n</html>\n")


def write_report(design, out_dir, checks=None, jaws=None, drawings=()) -> list:
    """Write report.html and grasp.gif into out_dir; returns the names written (relative to out_dir).

    design: jawgen.grasp.search.Design; checks: jawgen.checks.CheckReport or None; jaws: {(side, style):
    JawProfile} or None; drawings: names of the shop drawings written beside it (`jawgen.drawing`), which the
    report links. For an infeasible design the animation shows the motion asked for (the part rolling to θd,
    no tips)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if design.feasible:
        styles = _jaw_styles(jaws)
        scenes, dur = animation_scenes(design, jaws, styles[-1] if styles else None)
    else:
        scenes, dur = target_scenes(design)
    bounds = plots.scene_bounds(scenes, margin=0.04, with_jaws=True)
    gif = plots.gif_bytes(scenes, bounds, durations=dur)
    (out / "report.html").write_text(report_html(design, checks, jaws, gif, drawings), encoding="utf-8")
    (out / "grasp.gif").write_bytes(gif)
    return list(REPORT_FILES)
