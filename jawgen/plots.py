"""Plots (matplotlib, imported only inside these functions so the analysis stays fast): the constrained
toppling graph (the paper's Figures 5 and 7), the part, pictures of the grasp, dimensioned jaw drawings and
the grasp animation.

The `*_figure` functions take part-unit values (display frame: x to the right as the user sees the part, z up,
the table at z = 0) and return a matplotlib Figure; `figure_png` turns one into deterministic PNG bytes.
`gif_bytes` draws `Scene`s with Pillow (no matplotlib: fast, fixed frames).
"""
from __future__ import annotations

import functools
import io
from dataclasses import dataclass

import numpy as np

from .constants import tol

__all__ = ["TIP_COLOURS", "TIP_LABELS", "Scene", "toppling_graph_figure", "label_boxes", "place_labels",
           "new_figure", "figure_png", "jaw_links", "scene_bounds", "draw_scene", "grasp_strip_figure",
           "part_figure", "jaw_drawing_figure", "interface_notes", "gif_bytes"]

#: colours of the four tips (A and A' match the graph's dA and dA' lines)
TIP_COLOURS = {"A": "#d62728", "B": "#ff7f0e", "A_prime": "#9467bd", "B_prime": "#2ca02c"}
TIP_LABELS = {"A": "A", "B": "B", "A_prime": "A′", "B_prime": "B′"}
PART_FACE, PART_EDGE = "#cfe0f5", "#1f4e89"
JAW_FACE, JAW_EDGE = "#d9d9d9", "#4d4d4d"


def new_figure(figsize, dpi=None):
    """A matplotlib Figure of `figsize` (inches) at `dpi`, outside pyplot: pyplot is neither loaded nor told
    of it, so a notebook's plotting backend stays the user's own and the figure is freed with its last
    reference (nothing to close). Its canvas is Agg's (matplotlib's object-oriented use: the label layout
    measures text with its renderer); saving as PDF switches to the PDF backend for that file."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


def toppling_graph_figure(analysis, candidate=None, d_A=None, title=None, figsize=(8.5, 5.2), dpi=110):
    """The constrained toppling graph of one A' candidate (the paper's Figure 7): R(θ), the right-chain vertex
    heights V_ir(θ), the rolling heights H_i(θ) (solid, per edge), the jamming heights J_i(θ) (dashed), the
    height h_s below which closing turns the part back (dotted), the feasible dA band shaded, A' and
    (optionally) the chosen dA drawn as lines.  Heights in part units, θ in degrees."""
    from matplotlib import colormaps

    part = analysis.part
    scale = part.scale
    if candidate is None:
        # the candidate with the widest feasible dA band
        candidate = max(analysis.candidates,
                        key=lambda c: sum(hi - lo for lo, hi in c.feasible_d_A) if c.feasible_d_A else -1)
    graph = candidate.graph
    theta_deg = np.degrees(graph.thetas)
    fig = new_figure(figsize, dpi)
    ax = fig.subplots()
    _draw_vertex_heights(ax, graph, theta_deg, scale)
    _draw_edge_heights(ax, graph, theta_deg, scale, colormaps["tab10"](np.arange(graph.V.shape[1]) % 10))
    ax.plot(theta_deg, graph.R / scale, color="k", lw=2.0, label="R (COM height)", zorder=4)
    _shade_allowed_heights(ax, graph, theta_deg, scale)
    _draw_tip_heights(ax, candidate, d_A)
    _mark_pivot_changes(ax, analysis)
    ax.set_xlim(0, np.degrees(analysis.theta_d))
    ax.set_ylim(bottom=0)
    ax.set_xlabel("θ (deg, clockwise)" if part.geometry.mirrored else "θ (deg)")
    ax.set_ylabel(f"height above the table ({part.units})")
    ax.set_title(title or f"Constrained toppling graph: {part.name}, dA' = {candidate.d_A_prime:.3g} "
                          f"{part.units}")
    ax.grid(alpha=0.25)
    ax.legend(fontsize=7, loc="upper left", ncol=2, framealpha=0.85)
    fig.tight_layout()
    place_labels(fig)
    return fig


def _draw_vertex_heights(ax, graph, theta_deg, scale: float) -> None:
    """V_i(θ) (grey) of the vertices on the right chain, each labelled at its last angle there."""
    n = graph.V.shape[1]
    for i in range(n):
        # V_i on the right chain: vertex i is the lower end of right edge i or the upper end of right edge i-1
        on_right = graph.right[:, i] | graph.right[:, (i - 1) % n]
        v = np.where(on_right, graph.V[:, i], np.nan) / scale
        if np.isfinite(v).any():
            ax.plot(theta_deg, v, color="0.55", lw=0.9, zorder=1)
            j = np.nanargmax(np.where(np.isfinite(v), theta_deg, -np.inf))
            ax.annotate(f"V{i + 1}", (theta_deg[j], v[j]), fontsize=7, color="0.4", xytext=(2, 0),
                        textcoords="offset points")


def _draw_edge_heights(ax, graph, theta_deg, scale: float, colors) -> None:
    """Per edge i (colour i): the rolling height H_i (solid, where it exceeds V_i), the jamming height J_i
    while the part settles (dashed), the closing height h_s within the edge's span (dotted)."""
    for i in range(graph.V.shape[1]):
        h = graph.H[:, i] / scale
        # H_i = V_i (every contact rolls) adds nothing to V_i
        h = np.where(h > graph.V[:, i] / scale + tol.coincident, h, np.nan)
        if np.isfinite(h).any():
            ax.plot(theta_deg, h, color=colors[i], lw=1.8, label=f"H{i + 1} (rolling, e{i + 1})", zorder=3)
        settling = (graph.g < 0) & ~graph.holds
        jam = np.where(settling, graph.J[:, i] / scale, np.nan)
        if np.isfinite(jam).any():
            ax.plot(theta_deg, jam, color=colors[i], lw=1.6, ls="--", label=f"J{i + 1} (jamming, e{i + 1})",
                    zorder=3)
        closing = np.where(graph.right[:, i], graph.closing[:, i], np.nan) / scale
        low_end, high_end = graph.V[:, i] / scale, np.roll(graph.V, -1, axis=1)[:, i] / scale
        closing = np.where((closing > low_end) & (closing < high_end), closing, np.nan)
        if np.isfinite(closing).any():
            ax.plot(theta_deg, closing, color=colors[i], lw=1.0, ls=":", zorder=2)


def _shade_allowed_heights(ax, graph, theta_deg, scale: float) -> None:
    """The heights allowed at each θ (every criterion holds there; olive), and the angles where no height is
    allowed (red)."""
    lo_all, hi_all = graph.allowed_lo, graph.allowed_hi
    if not lo_all.size:
        return
    ok = lo_all <= hi_all
    for p in range(lo_all.shape[1]):
        if ok[:, p].any():
            ax.fill_between(theta_deg, np.where(ok[:, p], lo_all[:, p], np.nan) / scale,
                            np.where(ok[:, p], hi_all[:, p], np.nan) / scale, where=ok[:, p],
                            color="tab:olive", alpha=0.16, lw=0, zorder=0.5)
    if ok.any():
        ax.fill_between([], [], [], color="tab:olive", alpha=0.3, lw=0, label="allowed at this θ")
    none = ~ok.any(axis=1)
    if none.any():
        edges = np.flatnonzero(np.diff(np.concatenate([[0], none.astype(int), [0]])))
        for a, b in zip(edges[::2], edges[1::2], strict=True):
            t0 = theta_deg[a]
            t1 = theta_deg[b] if b < len(theta_deg) else theta_deg[-1]
            ax.axvspan(t0, max(t1, t0 + 0.004 * (theta_deg[-1] - theta_deg[0] or 1.0)), color="tab:red",
                       alpha=0.12, lw=0, zorder=0.4)
        ax.plot([], [], color="tab:red", alpha=0.3, lw=8, label="no height allowed")


def _draw_tip_heights(ax, candidate, d_A) -> None:
    """The feasible dA band (green; or a note that there is none), A' and the chosen dA as lines."""
    for lo, hi in candidate.feasible_d_A:
        ax.axhspan(lo, hi, color="tab:green", alpha=0.13, zorder=0)
    if candidate.feasible_d_A:
        ax.plot([], [], color="tab:green", alpha=0.3, lw=8, label="feasible dA")
    if not candidate.feasible_d_A:
        ax.annotate("no feasible dA for this dA'", (0.98, 0.97), xycoords="axes fraction", ha="right",
                    va="top", fontsize=10, color="tab:red", fontweight="bold")
    ax.axhline(candidate.d_A_prime, color="tab:purple", lw=1.2, ls="-.",
               label=f"dA' = {candidate.d_A_prime:.3g}")
    if d_A is not None:
        ax.axhline(d_A, color="tab:red", lw=1.4, label=f"dA = {d_A:.3g}")


def _mark_pivot_changes(ax, analysis) -> None:
    """Vertical lines where the pivot moves (a landing before θd) and at θt (the COM over the pivot)."""
    toppling_range = analysis.range
    for a, piv in toppling_range.landings:
        if a <= analysis.theta_d + tol.angle_tie:
            ax.axvline(np.degrees(a), color="0.3", lw=0.8, ls=(0, (4, 3)))
            ax.annotate(f"pivot → v{piv + 1}", (np.degrees(a), 0), fontsize=7, rotation=90, va="bottom",
                        xytext=(2, 2), textcoords="offset points")
    if toppling_range.theta_t < analysis.theta_d:
        ax.axvline(np.degrees(toppling_range.theta_t), color="tab:orange", lw=1.0)
        ax.annotate("θt", (np.degrees(toppling_range.theta_t), ax.get_ylim()[1]), color="tab:orange",
                    fontsize=8, va="top", xytext=(2, -2), textcoords="offset points")


# ------------------------------------------------------------------------------------------------ labels
def label_boxes(fig) -> list:
    """[(axes index, Text, Bbox)] for every visible, non-empty text label (annotations included) in the axes
    of `fig`; boxes in display pixels, as drawn."""
    renderer = fig.canvas.get_renderer()
    return [(k, t, t.get_window_extent(renderer)) for k, ax in enumerate(fig.axes) for t in ax.texts
            if t.get_visible() and t.get_text().strip()]


def _intersect(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def _shift_text(text, dx: float, dy: float) -> None:
    """Move a Text or Annotation by (dx, dy) display pixels, in whatever coordinates its position is given
    (the transform of the last draw maps them to pixels)."""
    T = text.get_transform()
    xy = text.xyann if hasattr(text, "xyann") else text.get_position()
    new = T.inverted().transform(T.transform(xy) + np.array([dx, dy]))
    if hasattr(text, "xyann"):
        text.xyann = tuple(new)
    else:
        text.set_position(tuple(new))


def place_labels(fig, *, pad: float = 1.0, rings: int = 10) -> None:
    """Move text labels so that no two label boxes of one axes intersect (collision-aware placement).

    Labels are taken in drawing order; one that overlaps a label already placed moves to the nearest free spot
    on rings of 8 offsets around its place (steps of its own height, pixels), or stays where it is when none
    is free within `rings` rings.  pad: pixels kept between boxes."""
    renderer = fig.canvas.get_renderer()
    for ax in fig.axes:
        placed = []
        for t in [t for t in ax.texts if t.get_visible() and t.get_text().strip()]:
            box = t.get_window_extent(renderer).padded(pad)
            if any(_intersect(box, p) for p in placed):
                step = max(box.height, 4.0)
                spots = [(i * step * c, i * step * s) for i in range(1, rings + 1)
                         for c, s in ((0, 1), (0, -1), (1, 0), (-1, 0), (1, 1), (-1, 1), (1, -1), (-1, -1))]
                free = next(((dx, dy) for dx, dy in spots
                             if not any(_intersect(box.translated(dx, dy), p) for p in placed)), None)
                if free is not None:
                    _shift_text(t, *free)
                    box = t.get_window_extent(renderer).padded(pad)
            placed.append(box)


# ------------------------------------------------------------------------------------------------ output
def figure_png(fig) -> bytes:
    """PNG bytes of a figure (fixed dpi of the figure, no metadata: identical input gives identical bytes)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})
    return buf.getvalue()


# ------------------------------------------------------------------------------------------------- scenes
@dataclass(frozen=True, eq=False)
class Scene:
    """One picture of the grasp, display frame, part units (x to the right as the user sees the part, z up,
    the table z = 0).

    part: (n, 2) outline; com, pivot: (2,); tips: ((name, centre (2,), radius), ...) with names "A", "B",
    "A_prime", "B_prime"; jaws: ((label, rings, holes), ...) with rings a tuple of (k, 2) arrays (the exterior
    first, then any interior rings) and holes ((centre (2,), diameter), ...); label: caption text.
    """

    part: np.ndarray
    com: np.ndarray
    pivot: np.ndarray
    tips: tuple
    jaws: tuple = ()
    label: str = ""


def jaw_links(scene: Scene, reach: float) -> list:
    """Schematic jaws for a scene without profiles: for each jaw, a (4, 2) polyline from its first tip out,
    away from the part, by `reach` beyond its outer tip, across to the second tip's height and back in to it
    (it stays on the tips' outer side, so it does not cross the part the way a straight line would)."""
    tips = {n: np.asarray(c, float) for n, c, _ in scene.tips}
    cx = float(np.mean(scene.part[:, 0]))
    out = []
    for a, b in (("A", "B"), ("A_prime", "B_prime")):
        if a in tips and b in tips:
            s = 1.0 if (tips[a][0] + tips[b][0]) / 2 >= cx else -1.0
            x = (max if s > 0 else min)(tips[a][0], tips[b][0]) + s * reach
            out.append(np.array([tips[a], [x, tips[a][1]], [x, tips[b][1]], tips[b]]))
    return out


def scene_bounds(scenes, margin: float = 0.08, with_jaws: bool = False) -> tuple:
    """(xmin, zmin, xmax, zmax) covering every scene's part and tips (and jaws if with_jaws), grown by
    `margin` times the larger extent; zmin is below the table so that it shows."""
    pts = []
    for s in scenes:
        pts.append(s.part)
        for _, c, r in s.tips:
            pts.append(np.array([c - r, c + r]))
        if not s.jaws:
            size = float(np.ptp(s.part, axis=0).max())
            pts += jaw_links(s, 0.05 * size)
        if with_jaws:
            for _, rings, _ in s.jaws:
                pts.append(rings[0])
    P = np.concatenate(pts)
    lo, hi = P.min(axis=0), P.max(axis=0)
    ext = float(max(hi - lo))
    lo = lo - margin * ext
    hi = hi + margin * ext
    lo[1] = min(lo[1], -margin * ext)
    return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))


def _ring_path(rings):
    from matplotlib.path import Path as MPath

    verts, codes = [], []
    for r in rings:
        r = np.asarray(r, float)
        verts += [*r, r[0]]
        codes += [MPath.MOVETO] + [MPath.LINETO] * (len(r) - 1) + [MPath.CLOSEPOLY]
    return MPath(np.asarray(verts), codes)


def draw_scene(ax, scene: Scene, bounds=None, *, labels: bool = True, fontsize: float = 7):
    """Draw a Scene on matplotlib axes: table, jaw profiles (grey, with mount holes), the part (blue, COM and
    pivot marked), the tips as discs; without jaw profiles each jaw's two tips are joined by a line (one rigid
    jaw)."""
    from matplotlib.patches import Circle, PathPatch
    from matplotlib.patches import Polygon as MPolygon

    if bounds is None:
        bounds = scene_bounds([scene])
    x0, z0, x1, z1 = bounds
    ax.axhspan(z0, 0.0, color="#eeeeee", zorder=0)
    ax.axhline(0.0, color="0.35", lw=1.0, zorder=1)
    for _, rings, holes in scene.jaws:
        # add_artist: the limits are set below (add_patch's limit update is slow for long outlines)
        ax.add_artist(PathPatch(_ring_path(rings), facecolor=JAW_FACE, edgecolor="none", zorder=2))
        # the outline over the part: an overlap of jaw and part would show
        ax.add_artist(PathPatch(_ring_path(rings), fill=False, edgecolor=JAW_EDGE, lw=0.7, zorder=3.5))
        for c, d in holes:
            ax.add_patch(Circle(c, d / 2, facecolor="white", edgecolor=JAW_EDGE, lw=0.5, zorder=2.5))
    ax.add_patch(MPolygon(scene.part, closed=True, facecolor=PART_FACE, edgecolor=PART_EDGE, lw=1.1,
                          zorder=3))
    ax.plot(*scene.com, marker="o", ms=3.5, color=PART_EDGE, zorder=4)
    ax.plot(*scene.pivot, marker="^", ms=4, color="k", zorder=4)
    size = max(x1 - x0, z1 - z0)
    if not scene.jaws:
        for line in jaw_links(scene, 0.04 * size):
            ax.plot(*line.T, color="0.45", lw=1.4, zorder=4.5)
    for name, c, r in scene.tips:
        col = TIP_COLOURS.get(name, "k")
        rr = r if r > 0 else 0.01 * size
        ax.add_patch(Circle(c, rr, facecolor=col, edgecolor="k", lw=0.4, alpha=0.9, zorder=5))
        # above the tip, on its outer side (clear of the links)
        if labels:
            s = 1.0 if c[0] >= float(np.mean(scene.part[:, 0])) else -1.0
            ax.annotate(TIP_LABELS.get(name, name), c, xytext=(3 * s, 3), textcoords="offset points",
                        fontsize=fontsize, color=col, ha="left" if s > 0 else "right", va="bottom",
                        fontweight="bold", zorder=6)
    ax.set_xlim(x0, x1)
    ax.set_ylim(z0, z1)
    ax.set_aspect("equal")
    ax.tick_params(labelsize=6)
    if scene.label:
        ax.set_title(scene.label, fontsize=fontsize + 1)


def grasp_strip_figure(scenes, units: str, *, ncols: int = 4, bounds=None, title=None, panel_in: float = 2.6,
                       dpi: int = 100):
    """A grid of grasp pictures (Scenes) with shared limits, `ncols` per row, part units.  The layout is fixed
    in inches (no tight_layout: it costs more than drawing)."""
    scenes = list(scenes)
    bounds = bounds or scene_bounds(scenes)
    ncols = max(1, min(ncols, len(scenes)))
    nrows = -(-len(scenes) // ncols)
    x0, z0, x1, z1 = bounds
    panel_h = panel_in * (z1 - z0) / (x1 - x0)
    left, right, gap_w, gap_h, bottom, top = 0.55, 0.12, 0.3, 0.62, 0.45, 0.28 + (0.3 if title else 0.0)
    fig_w = left + right + ncols * panel_in + (ncols - 1) * gap_w
    fig_h = bottom + top + nrows * panel_h + (nrows - 1) * gap_h
    fig = new_figure((fig_w, fig_h), dpi)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    fig.subplots_adjust(left=left / fig_w, right=1 - right / fig_w, bottom=bottom / fig_h,
                        top=1 - top / fig_h,
                        wspace=gap_w / panel_in, hspace=gap_h / panel_h)
    for ax, s in zip(axes.flat, scenes, strict=False):  # the grid's last row may have empty panels
        draw_scene(ax, s, bounds)
    for ax in list(axes.flat)[len(scenes):]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel(f"x ({units})", fontsize=7, labelpad=1)
    for ax in axes[:, 0]:
        ax.set_ylabel(f"z ({units})", fontsize=7, labelpad=1)
    if title:
        fig.suptitle(title, fontsize=10)
    place_labels(fig)
    return fig


def part_figure(vertices, com, units: str, *, tips=(), title=None, figsize=(5.6, 4.2), dpi=100):
    """The part as the part file gives it (its frame and units): outline with the vertices v1..vn and edges
    e1..en of the paper's numbering (v1 the pivot, e1 on the table, counter-clockwise in the canonical frame),
    the COM, and optional tip heights `tips` ((name, centre (2,), radius), ...) drawn as discs."""
    from matplotlib.patches import Circle
    from matplotlib.patches import Polygon as MPolygon

    V = np.asarray(vertices, float)
    com = np.asarray(com, float)
    lo, hi = V.min(axis=0), V.max(axis=0)
    size = float(max(hi - lo))
    aspect = (hi[1] - lo[1] + 0.38 * size) / (hi[0] - lo[0] + 0.3 * size)
    figsize = (figsize[0], float(np.clip(figsize[0] * aspect * 0.95 + 0.7, 2.4, figsize[1] * 1.6)))
    fig = new_figure(figsize, dpi)
    ax = fig.subplots()
    z_table = float(lo[1])
    ax.axhspan(z_table - 0.08 * size, z_table, color="#eeeeee", zorder=0)
    ax.axhline(z_table, color="0.35", lw=1.0)
    ax.add_patch(MPolygon(V, closed=True, facecolor=PART_FACE, edgecolor=PART_EDGE, lw=1.4, zorder=2))
    centroid = V.mean(axis=0)
    n = len(V)
    for i in range(n):
        out = V[i] - centroid
        out = out / (np.linalg.norm(out) or 1.0)
        ax.plot(*V[i], "o", ms=3, color=PART_EDGE, zorder=3)
        ax.annotate(f"v{i + 1}", V[i] + 0.06 * size * out, fontsize=8, ha="center", va="center",
                    color=PART_EDGE)
        m = 0.5 * (V[i] + V[(i + 1) % n])
        d = V[(i + 1) % n] - V[i]
        nrm = np.array([d[1], -d[0]]) / (np.linalg.norm(d) or 1.0)
        if np.dot(nrm, m - centroid) < 0:
            nrm = -nrm
        ax.annotate(f"e{i + 1}", m + 0.05 * size * nrm, fontsize=8, ha="center", va="center", color="0.25",
                    style="italic")
    ax.plot(*com, marker="o", ms=7, mfc="white", mec="k", zorder=4)
    ax.plot(*com, marker="+", ms=7, color="k", zorder=5)
    ax.annotate("COM", com, xytext=(5, 5), textcoords="offset points", fontsize=8)
    for name, c, r in tips:
        col = TIP_COLOURS.get(name, "k")
        ax.add_patch(Circle(c, max(r, 0.006 * size), facecolor=col, edgecolor="k", lw=0.4, zorder=5))
        ax.annotate(TIP_LABELS.get(name, name), c, xytext=(6 if c[0] > centroid[0] else -6, 0),
                    textcoords="offset points", fontsize=8, color=col, fontweight="bold",
                    ha="left" if c[0] > centroid[0] else "right", va="center")
    pts = np.concatenate([V] + [np.atleast_2d(c) for _, c, _ in tips]) if tips else V
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = 0.15 * size
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(z_table - 0.08 * size, hi[1] + pad)
    ax.set_aspect("equal")
    ax.set_xlabel(f"x ({units})")
    ax.set_ylabel(f"z ({units})")
    ax.grid(alpha=0.25)
    ax.set_title(title or "The part (part-file frame)", fontsize=10)
    fig.tight_layout()
    place_labels(fig)
    return fig


# ------------------------------------------------------------------------------------- dimensioned drawing
def _decimals(units: str) -> int:
    return {"mm": 2, "cm": 3, "in": 4, "m": 5}.get(units, 3)


@functools.cache
def _arrow_artist():
    """The matplotlib class of a dimension's double arrow (made once, on first use: matplotlib is imported
    only when a figure is made): a FancyArrowPatch that draws what `ax.annotate("", a, xytext=b,
    arrowprops=...)` draws (its arrow from b to a placed in display pixels when drawn, unclipped, nothing
    when a lies outside the axes, at an annotation's zorder 3), without an annotation's text layout and
    position updates."""
    from matplotlib.patches import FancyArrowPatch
    from matplotlib.transforms import IdentityTransform

    class DimensionArrow(FancyArrowPatch):
        """A FancyArrowPatch (arrowprops) from data point b to a."""

        def __init__(self, a, b, **arrowprops):
            super().__init__((0, 0), (1, 1), transform=IdentityTransform(), clip_on=False, zorder=3,
                             **arrowprops)
            self.ends = (a, b)

        def draw(self, renderer):
            ax = self.axes
            a, b = ax.transData.transform(self.ends)
            if self.get_visible() and ax.contains_point(a):         # an annotation's clip (annotation_clip)
                self.set_positions(tuple(b), tuple(a))
                super().draw(renderer)

    return DimensionArrow


def _line(ax, x, y, **kw) -> None:
    """A Line2D through the points x, y (data coordinates) added to ax as `ax.plot` adds it, but without
    plot's argument parsing and data-limit update (a drawing sets its limits itself, `jaw_drawing_figure`;
    the same for its circles, added with add_artist): the same artist, drawn the same."""
    from matplotlib.lines import Line2D

    ax.add_artist(Line2D(x, y, **kw))


def _dim(ax, p0, p1, at: float, text: str, horizontal: bool, ext: tuple = (None, None), fontsize=7,
         color="k"):
    """A dimension between p0 and p1 (display coords): a double arrow at `at` (z for horizontal dims, x for
    vertical ones), extension lines from the measured points (or from ext[i] if given) to the arrow, text at
    its middle."""
    (x0, z0), (x1, z1) = p0, p1
    kw = dict(color=color, lw=0.5)
    if horizontal:
        for x, z, e in ((x0, z0, ext[0]), (x1, z1, ext[1])):
            zf = z if e is None else e
            _line(ax, [x, x], [zf, at], **kw)
        a, b = (x0, at), (x1, at)
        mid = (0.5 * (x0 + x1), at)
        rot, va, ha = 0, "bottom", "center"
    else:
        for x, z, e in ((x0, z0, ext[0]), (x1, z1, ext[1])):
            xf = x if e is None else e
            _line(ax, [xf, at], [z, z], **kw)
        a, b = (at, z0), (at, z1)
        mid = (at, 0.5 * (z0 + z1))
        rot, va, ha = 90, "center", "right"
    ax.add_artist(_arrow_artist()(a, b, arrowstyle="<|-|>", color=color, lw=0.6, shrinkA=0, shrinkB=0,
                                  mutation_scale=6))
    off = (0, 1.5) if horizontal else (-1.5, 0)
    ax.annotate(text, mid, xytext=off, textcoords="offset points", rotation=rot, va=va, ha=ha,
                fontsize=fontsize,
                color=color, bbox=dict(boxstyle="square,pad=0.1", fc="white", ec="none", alpha=0.8))


def jaw_drawing_figure(profile, *, scale: float, units: str, xsign: float = 1.0,
                       open_dir: float | None = None,
                       title: str = "", width_in: float = 7.2, dpi: int = 100,
                       tolerance: float | None = None):
    """A dimensioned drawing of one jaw profile (a `jawgen.cad.profiles.JawProfile`, jaw frame, mm), in part
    units (mm / `scale`), x multiplied by `xsign` (−1 draws a mirrored part as the user sees it).  open_dir:
    +1 or −1, the drawing's x direction from the jaw's body towards the part (the tips' side); default from
    profile.side.

    Datum: x = 0 where the jaw's first tip touches the part at θ = 0, z = 0 the table.  Dimensioned: every tip
    centre's height above the table, the x offset from the first tip centre to the second, the overall width
    and height, the bottom face's height (table gap), the mount holes' height, their distances from the back
    face, and the back face's distance from the datum; a note gives the tip radii, the tool radius (smallest
    inside corner), the clearance, the finger width along Y and the holes.  tolerance (mm, optional): printed
    as ± after every tip dimension (the tip heights and the offset; `grasp.tolerance`)."""
    view = _jaw_view(profile, scale, units, xsign, open_dir, tolerance)
    fig, ax, fig_h = _drawing_axes(view, profile, width_in, dpi)
    _draw_outline_and_datum(ax, view)
    _draw_carried_and_web(ax, view, profile)
    _draw_tips_and_holes(ax, view, scale)
    _dimension_jaw(ax, view, profile)
    ax.set_xlim(*view.xlim)
    ax.set_ylim(*view.ylim)
    ax.set_aspect("equal")
    ax.axis("off")
    fig.suptitle(title, fontsize=10, y=1 - 0.1 / fig_h, va="top")
    notes = _drawing_notes(ax, view, profile, units, scale)
    fig.text(0.02, 0.08 / fig_h, "\n".join(notes), fontsize=7, va="bottom", ha="left")
    place_labels(fig)
    return fig


@dataclass(frozen=True)
class _JawView:
    """A jaw profile as its drawing shows it (part units, x times xsign): the rings, their extents, the side
    towards the part `towards_part` (+1/−1) with the x of the open and back faces, the dimension spacing
    `gap`, the holes (nearest the back face first) and teeth (lowest first), the axes' limits, and the number
    format (`decimals` for the units; `plus_minus` the tip dimensions' tolerance text)."""

    to_drawing: np.ndarray                # (2,) multiplies jaw-frame mm into drawing coordinates
    rings: list
    xmin: float
    zmin: float
    xmax: float
    zmax: float
    towards_part: float
    x_open: float
    x_back: float
    gap: float
    holes: list
    teeth: list
    xlim: tuple
    ylim: tuple
    decimals: int
    plus_minus: str

    def tr(self, points) -> np.ndarray:
        """Jaw-frame points (..., 2) mm in drawing coordinates."""
        return np.asarray(points, float) * self.to_drawing

    def fmt(self, value: float) -> str:
        """A length in the drawing's units, to its decimals (a value that rounds to zero prints as 0)."""
        dec = self.decimals
        return f"{value:.{dec}f}" if abs(value) >= 0.5 * 10 ** -dec else f"{0.0:.{dec}f}"


def _jaw_view(profile, scale, units, xsign, open_dir, tolerance) -> _JawView:
    """The _JawView of a profile (arguments as jaw_drawing_figure's)."""
    dec = _decimals(units)
    to_drawing = np.array([xsign, 1.0]) / scale
    rings = []
    for p in list(getattr(profile.polygon, "geoms", [profile.polygon])):
        rings += [np.asarray(p.exterior.coords)[:-1] * to_drawing]
        rings += [np.asarray(r.coords)[:-1] * to_drawing for r in p.interiors]
    points = np.concatenate(rings)
    xmin, zmin = points.min(axis=0)
    xmax, zmax = points.max(axis=0)
    if open_dir is None:
        open_dir = (-1.0 if profile.side == "right" else 1.0) * xsign
    towards = 1.0 if open_dir > 0 else -1.0                  # towards the part (the tips' side)
    x_open, x_back = (xmax, xmin) if towards > 0 else (xmin, xmax)
    gap = 0.07 * max(xmax - xmin, zmax - zmin)
    holes = sorted(profile.holes, key=lambda h: abs((np.asarray(h.centre, float) * to_drawing)[0] - x_back))
    teeth = sorted(profile.teeth, key=lambda t: t.centre[1])
    n_below = len(holes) + 1
    xlim = (min(xmin, 0.0) - (1.6 + 1.1 * len(teeth)) * gap if towards < 0 else min(xmin, 0.0) - 4.2 * gap,
            max(xmax, 0.0) + (1.6 + 1.1 * len(teeth)) * gap if towards > 0 else max(xmax, 0.0) + 4.2 * gap)
    ylim = (min(zmin, 0.0) - (1.0 + 1.1 * n_below) * gap, zmax + 3.2 * gap)
    plus_minus = "" if tolerance is None else f" ±{tolerance / scale:.{dec + 1}g}"
    return _JawView(to_drawing=to_drawing, rings=rings, xmin=xmin, zmin=zmin, xmax=xmax, zmax=zmax,
                    towards_part=towards, x_open=x_open, x_back=x_back, gap=gap, holes=holes, teeth=teeth,
                    xlim=xlim, ylim=ylim, decimals=dec, plus_minus=plus_minus)


def _drawing_axes(view: _JawView, profile, width_in: float, dpi: int):
    """(figure, axes, figure height in inches): the view's axes at equal aspect, at most 8.5 in tall, with
    room below for the notes (a line per interface hole) and above for the title."""
    named = sum(1 for h in profile.holes if h.name)           # interface holes: a note line each, plus two
    notes_h, title_h = 0.72 + (0.12 * (named + 1) if named else 0.0), 0.35
    if profile.carried and profile.web is not None:
        notes_h += 0.24                                 # the web's note (two lines at most)
    ax_w = width_in
    ax_h = ax_w * (view.ylim[1] - view.ylim[0]) / (view.xlim[1] - view.xlim[0])
    if ax_h > 8.5:                                      # a tall jaw: keep the page height reasonable
        ax_w *= 8.5 / ax_h
        ax_h = 8.5
    fig_h = ax_h + notes_h + title_h
    fig = new_figure((width_in, fig_h), dpi)
    ax = fig.add_axes(((1 - ax_w / width_in) / 2, notes_h / fig_h, ax_w / width_in, ax_h / fig_h))
    return fig, ax, fig_h


def _draw_outline_and_datum(ax, view: _JawView) -> None:
    """The jaw's section (grey), the table line and the datum's cross at (0, 0)."""
    from matplotlib.patches import Circle, PathPatch

    gap, towards = view.gap, view.towards_part
    ax.add_artist(PathPatch(_ring_path(view.rings), facecolor="#e6e6e6", edgecolor="k", lw=1.0, zorder=2))
    ax.axhline(0.0, color="0.4", lw=0.8, ls=(0, (6, 3)), zorder=1)
    ax.annotate("table z = 0", (view.xlim[0] if towards < 0 else view.xlim[1], 0.0),
                xytext=(4 if towards < 0 else -4, 3), textcoords="offset points", fontsize=7, color="0.35",
                ha="left" if towards < 0 else "right")
    _line(ax, [0, 0], [-0.5 * gap, 0.5 * gap], color="tab:blue", lw=0.8, zorder=5)
    _line(ax, [-0.5 * gap, 0.5 * gap], [0, 0], color="tab:blue", lw=0.8, zorder=5)
    ax.add_artist(Circle((0, 0), 0.22 * gap, fill=False, ec="tab:blue", lw=0.8, zorder=5))
    ax.annotate("datum", (0, 0), xytext=(0, -0.5 * gap), textcoords="data", fontsize=7, color="tab:blue",
                ha="center", va="top")


def _draw_carried_and_web(ax, view: _JawView, profile) -> None:
    """The islands of teeth the sweep cuts off (`JawProfile.carried`, cut from the same plate: grey like the
    section) and the web that carries them (`JawProfile.web`, on one face beside the slab: dash-dotted, a
    hidden outline in this view); issue 15, item 1.  Nothing without carried teeth."""
    from matplotlib.patches import PathPatch

    islands = profile.carried
    for island in islands:
        rings = [view.tr(np.asarray(island.exterior.coords)[:-1])]
        rings += [view.tr(np.asarray(r.coords)[:-1]) for r in island.interiors]
        ax.add_artist(PathPatch(_ring_path(rings), facecolor="#e6e6e6", edgecolor="k", lw=1.0, zorder=2))
    web = profile.web
    if islands and web is not None and not web.is_empty:
        for k, poly in enumerate(getattr(web, "geoms", [web])):
            ring = view.tr(np.asarray(poly.exterior.coords))
            ax.plot(ring[:, 0], ring[:, 1], color="tab:green", lw=1.0, ls="-.", zorder=4,
                    label="web" if k == 0 else None)


def _draw_tips_and_holes(ax, view: _JawView, scale: float) -> None:
    """Each tip's disc with its centre and label (name, radius), each mount hole with its counterbore."""
    from matplotlib.patches import Circle

    towards = view.towards_part
    for t in view.teeth:
        c, r = view.tr(t.centre), t.radius / scale
        col = TIP_COLOURS.get(t.name, "k")
        ax.add_artist(Circle(c, max(r, 1e-9), fill=False, ec=col, lw=1.1, zorder=3))
        _line(ax, [c[0]], [c[1]], ls="None", marker="+", color=col, ms=6, zorder=4)
        ax.annotate(f"{TIP_LABELS.get(t.name, t.name)} R{view.fmt(r)}", c, xytext=(8 * towards, 6),
                    textcoords="offset points", fontsize=7.5, color=col, fontweight="bold",
                    ha="left" if towards > 0 else "right", va="bottom",
                    bbox=dict(boxstyle="square,pad=0.1", fc="white", ec="none", alpha=0.85), zorder=6)
    for h in view.holes:
        c = view.tr(h.centre)
        ax.add_artist(Circle(c, h.diameter / 2 / scale, fill=False, ec="k", lw=0.8, zorder=3))
        ax.add_artist(Circle(c, h.cbore_diameter / 2 / scale, fill=False, ec="k", lw=0.5, ls="--", zorder=3))
        _line(ax, [c[0]], [c[1]], ls="None", marker="+", color="k", ms=6, zorder=4)


def _dimension_jaw(ax, view: _JawView, profile) -> None:
    """The dimensions: tip heights on the open side, the tip offset and the overall width above, the overall
    height, the holes' and the bottom face's heights on the back side, the holes and the back face from the
    datum below."""
    f, pm, gap, so = view.fmt, view.plus_minus, view.gap, view.towards_part
    x_open, x_back = view.x_open, view.x_back
    xmin, xmax, zmin, zmax = view.xmin, view.xmax, view.zmin, view.zmax
    for k, t in enumerate(view.teeth):                 # one level per tip
        c = view.tr(t.centre)
        at = x_open + so * (1.0 + 1.1 * k) * gap
        _dim(ax, (c[0], 0.0), (c[0], c[1]), at, f(c[1]) + pm, horizontal=False, ext=(x_open, None),
             color=TIP_COLOURS.get(t.name, "k"))
    names = [t.name for t in profile.teeth]
    if len(names) >= 2:
        a, b = view.tr(profile.teeth[0].centre), view.tr(profile.teeth[1].centre)
        offset = f"x{TIP_LABELS.get(names[0], names[0])}{TIP_LABELS.get(names[1], names[1])}"
        _dim(ax, (a[0], a[1]), (b[0], b[1]), zmax + 1.0 * gap, f"{offset} = {f(b[0] - a[0])}{pm}",
             horizontal=True)
    _dim(ax, (xmin, zmax), (xmax, zmax), zmax + 2.2 * gap, f"overall {f(xmax - xmin)}", horizontal=True)
    _dim(ax, (x_back, zmin), (x_back, zmax), x_back - so * 2.2 * gap, f"overall {f(zmax - zmin)}",
         horizontal=False)
    if view.holes:
        c0 = view.tr(view.holes[0].centre)
        _dim(ax, (x_back, 0.0), (c0[0], c0[1]), x_back - so * 1.1 * gap, f(c0[1]), horizontal=False,
             ext=(x_back, None))
    if zmin > 0:
        _dim(ax, (x_back, 0.0), (x_back, zmin), x_back - so * 3.3 * gap, f(zmin), horizontal=False)
    z_low = min(zmin, 0.0)
    for k, h in enumerate(view.holes):
        c = view.tr(h.centre)
        _dim(ax, (x_back, zmin), (c[0], c[1]), z_low - (1.0 + 1.1 * k) * gap, f(abs(x_back - c[0])),
             horizontal=True)
    _dim(ax, (0.0, 0.0), (x_back, zmin), z_low - (1.0 + 1.1 * len(view.holes)) * gap,
         f"back face {f(abs(x_back))} from datum", horizontal=True)


def _drawing_notes(ax, view: _JawView, profile, units: str, scale: float) -> list:
    """The drawing's notes (lines): units and datum, tip radii, tool radius and clearance, the finger's width,
    and the holes (an interface's are marked on the view too, `interface_notes`)."""
    f, holes = view.fmt, view.holes
    notes = [f"Lengths in {units}.  Datum x = 0: the first tip's contact with the part at θ = 0;  z = 0: the "
             f"table."]
    radii = sorted({round(t.radius / scale, 9) for t in profile.teeth})
    notes.append("Tip discs R " + ", ".join(f(r) for r in radii) + f";  every inside corner ≥ R"
                 f"{f(profile.tool_radius / scale)} (tool radius);  clearance to the part "
                 f"{f(profile.clearance / scale)}.")
    notes.append(f"Finger width along Y {f(profile.width / scale)} (mount strip "
                 f"{f(profile.base_width / scale)}), centred on the part's mid-plane.")
    web = profile.web
    if profile.carried and web is not None:
        face = "−Y" if profile.side == "right" else "+Y"
        wx0, wz0, wx1, wz1 = web.bounds
        xa, xb = sorted(float(v) for v in view.tr(np.array([[wx0, wz0], [wx1, wz1]]))[:, 0])
        notes.append(f"Web (dash-dotted) on the {face} face: {f(xb - xa)} × {f((wz1 - wz0) / scale)}, "
                     f"{f(profile.web_thickness / scale)} thick; carries {len(profile.carried)} "
                     "cut-off tooth island(s) (DXF layer WEB).")
    if holes and any(h.name for h in holes):
        notes += interface_notes(ax, profile, view.tr, f, scale)
    elif holes:
        h = holes[0]
        notes.append(f"{len(holes)} holes ⌀{f(h.diameter / scale)} through along Y, counterbore "
                     f"⌀{f(h.cbore_diameter / scale)} × {f(h.cbore_depth / scale)} deep on the −Y face "
                     "(dashed).")
    return notes


def interface_notes(ax, profile, tr, f, scale: float) -> list:
    """Mark each gripper-interface hole of a jaw drawing (its short name beside it, the mounting face's
    origin) and return the notes that dimension them: each hole's position (u, v) on the mounting face, from
    the face's top back corner (u towards the part, v down, `jawgen.part.Interface`), its thread or fit and
    depth."""
    x0, _, x1, z1 = profile.mount
    x_corner = x1 if profile.side == "right" else x0       # the face's back edge: away from the part
    corner = tr((x_corner, z1))
    ax.plot(*corner, "s", color="tab:purple", ms=4, zorder=6)
    ax.annotate("face origin (u, v) = (0, 0)", corner, xytext=(0, 6), textcoords="offset points",
                fontsize=6.5,
                color="tab:purple", ha="center", va="bottom")
    notes = ["Gripper interface on the +Y mounting face, (u, v) from its top back corner (■), u towards the "
             "part, v down;", "counterbores (dashed) on the −Y face, tapped and pin holes blind from the +Y "
                              "face:"]
    rows = []
    for h in profile.holes:
        if not h.name:
            continue
        short = ("S" if h.kind != "pin" else "P") + h.name.split(" ")[-1]
        ax.annotate(short, tr(h.centre), xytext=(5, 5), textcoords="offset points", fontsize=6.5,
                    color="tab:purple", zorder=6)
        u, v = abs(h.centre[0] - x_corner), z1 - h.centre[1]
        rows.append(f"{short} (u, v) = ({f(u / scale)}, {f(v / scale)}) "
                    f"{h.interface.label(scale).split(': ', 1)[-1]}")
    return notes + ["   " + row for row in rows]


# --------------------------------------------------------------------------------------------------- GIF
def _rgb(hex_colour: str) -> tuple:
    h = hex_colour.lstrip("#")
    return tuple(int(h[i:i + 2], 16) for i in (0, 2, 4))


def _gif_palette():
    """A fixed palette (Pillow "P" image): the drawing colours and three blends of every pair (the smoothed
    edges), so every frame maps to the same colours."""
    from PIL import Image

    base = [(255, 255, 255), (0, 0, 0), (235, 235, 235), (90, 90, 90), (110, 110, 110), _rgb(JAW_FACE),
            _rgb(JAW_EDGE), _rgb(PART_FACE), _rgb(PART_EDGE)] + [_rgb(c) for c in TIP_COLOURS.values()]
    cols = list(base)
    for i in range(len(base)):
        for j in range(i + 1, len(base)):
            for f in (0.25, 0.5, 0.75):
                cols.append(tuple(int(round((1 - f) * a + f * b)) for a, b in zip(base[i], base[j],
                                                                                  strict=True)))
    flat = [v for c in cols[:256] for v in c]
    flat += [0] * (768 - len(flat))
    pal = Image.new("P", (1, 1))
    pal.putpalette(flat)
    return pal


def _gif_font(size: int):
    """DejaVu Sans (shipped with matplotlib: it has θ) at `size` px, else Pillow's default font."""
    from PIL import ImageFont

    try:
        from pathlib import Path

        import matplotlib

        return ImageFont.truetype(str(Path(matplotlib.get_data_path()) / "fonts" / "ttf" / "DejaVuSans.ttf"),
                                  size)
    except Exception:                                   # pragma: no cover - a matplotlib without its fonts
        return ImageFont.load_default()


def gif_bytes(scenes, bounds, *, width: int = 480, durations=None, supersample: int = 2,
              font_size: int = 13) -> bytes:
    """An animated GIF of `scenes` (Pillow), all framed by `bounds` (xmin, zmin, xmax, zmax, part units),
    `width` pixels wide.  durations: ms per frame (default 60).  Frames are drawn `supersample` times larger,
    reduced (smooth edges) and mapped to one fixed palette; identical scenes give identical bytes."""
    from PIL import Image, ImageDraw

    x0, z0, x1, z1 = bounds
    bar = 22
    height = int(round(width * (z1 - z0) / (x1 - x0))) + bar
    ss = supersample
    W, H = width * ss, height * ss
    k = W / (x1 - x0)

    def px(pts):
        pts = np.atleast_2d(np.asarray(pts, float))
        return [(float((p[0] - x0) * k), float(H - bar * ss - (p[1] - z0) * k)) for p in pts]

    font = _gif_font(font_size * ss)
    pal = _gif_palette()
    frames = []
    for s in scenes:
        im = Image.new("RGB", (W, H), (255, 255, 255))
        d = ImageDraw.Draw(im)
        ztab = px([(x0, 0.0)])[0][1]
        d.rectangle([0, ztab, W, H - bar * ss], fill=(235, 235, 235))
        d.line([(0, ztab), (W, ztab)], fill=(90, 90, 90), width=ss)
        for _, rings, _holes in s.jaws:
            d.polygon(px(rings[0]), fill=_rgb(JAW_FACE))
            for r in rings[1:]:
                d.polygon(px(r), fill=(255, 255, 255))
        d.polygon(px(s.part), fill=_rgb(PART_FACE), outline=_rgb(PART_EDGE), width=2 * ss)
        for _, rings, holes in s.jaws:                   # outlines over the part: an overlap would show
            for r in rings:
                d.line(px(np.vstack([r, r[:1]])), fill=_rgb(JAW_EDGE), width=ss)
            for c, dia in holes:
                (cx, cz), rr = px([c])[0], dia / 2 * k
                d.ellipse([cx - rr, cz - rr, cx + rr, cz + rr], fill=(255, 255, 255), outline=_rgb(JAW_EDGE),
                          width=ss)
        cx, cz = px([s.com])[0]
        d.ellipse([cx - 3 * ss, cz - 3 * ss, cx + 3 * ss, cz + 3 * ss], fill=_rgb(PART_EDGE))
        if not s.jaws:
            for line in jaw_links(s, 0.04 * (x1 - x0)):
                d.line(px(line), fill=(110, 110, 110), width=3 * ss, joint="curve")
        for name, c, r in s.tips:
            (cx, cz), rr = px([c])[0], max(r * k, 2.5 * ss)
            d.ellipse([cx - rr, cz - rr, cx + rr, cz + rr], fill=_rgb(TIP_COLOURS.get(name, "#000000")),
                      outline=(0, 0, 0), width=1)
        d.text((6 * ss, H - (bar - 3) * ss), s.label, fill=(0, 0, 0), font=font)
        # the box average of ss × ss samples: a tenth of LANCZOS's time
        small = im.reduce(ss)
        frames.append(small.quantize(palette=pal, dither=Image.Dither.NONE))
    durations = list(durations) if durations is not None else [60] * len(frames)
    buf = io.BytesIO()
    frames[0].save(buf, format="GIF", save_all=True, append_images=frames[1:], duration=durations, loop=0,
                   optimize=False, disposal=1)
    return buf.getvalue()
