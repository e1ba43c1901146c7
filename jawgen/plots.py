"""Plots (matplotlib, imported only here so the analysis stays fast): the constrained toppling graph (the paper's
Figures 5 and 7) and pictures of the grasp.  All functions take part-unit values and return a matplotlib Figure."""
from __future__ import annotations

import numpy as np


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def toppling_graph_figure(analysis, candidate=None, d_A=None, title=None):
    """The constrained toppling graph of one A' candidate: R(θ), the right-chain vertex heights V_ir(θ), the rolling
    heights H_i(θ) (solid, per edge), the jamming heights J_i(θ) (dashed), the height h_s below which closing turns the
    part back (dotted), the feasible dA band shaded, A' and (optionally) the chosen dA drawn as lines."""
    plt = _plt()
    part = analysis.part
    sc = part.scale
    if candidate is None:
        candidate = max(analysis.candidates, key=lambda c: sum(hi - lo for lo, hi in c.feasible_d_A) if c.feasible_d_A
                        else -1)
    G = candidate.graph
    th = np.degrees(G.thetas)
    sign = -1.0 if part.geometry.mirrored else 1.0
    fig, ax = plt.subplots(figsize=(8.5, 5.2), dpi=110)
    n = G.V.shape[1]
    colors = plt.cm.tab10(np.arange(n) % 10)
    for i in range(n):
        # V_i on the right chain: vertex i is the lower end of right edge i or the upper end of right edge i-1
        on_right = G.right[:, i] | G.right[:, (i - 1) % n]
        v = np.where(on_right, G.V[:, i], np.nan) / sc
        if np.isfinite(v).any():
            ax.plot(th, v, color="0.55", lw=0.9, zorder=1)
            j = np.nanargmax(np.where(np.isfinite(v), th, -np.inf))
            ax.annotate(f"V{i + 1}", (th[j], v[j]), fontsize=7, color="0.4", xytext=(2, 0), textcoords="offset points")
    for i in range(n):
        h = G.H[:, i] / sc
        h = np.where(h > G.V[:, i] / sc + 1e-9, h, np.nan)   # H_i = V_i (every contact rolls) adds nothing to V_i
        if np.isfinite(h).any():
            ax.plot(th, h, color=colors[i], lw=1.8, label=f"H{i + 1} (rolling, e{i + 1})", zorder=3)
        j = G.J[:, i] / sc
        settling = (G.g < 0) & ~G.holds
        j = np.where(settling, j, np.nan)
        if np.isfinite(j).any():
            ax.plot(th, j, color=colors[i], lw=1.6, ls="--", label=f"J{i + 1} (jamming, e{i + 1})", zorder=3)
        c = np.where(G.right[:, i], G.closing[:, i], np.nan) / sc
        lo_e, hi_e = G.V[:, i] / sc, np.roll(G.V, -1, axis=1)[:, i] / sc
        c = np.where((c > lo_e) & (c < hi_e), c, np.nan)
        if np.isfinite(c).any():
            ax.plot(th, c, color=colors[i], lw=1.0, ls=":", zorder=2)
    ax.plot(th, G.R / sc, color="k", lw=2.0, label="R (COM height)", zorder=4)
    for lo, hi in candidate.feasible_d_A:
        ax.axhspan(lo, hi, color="tab:green", alpha=0.13, zorder=0)
    if candidate.feasible_d_A:
        ax.plot([], [], color="tab:green", alpha=0.3, lw=8, label="feasible dA")
    ax.axhline(candidate.d_A_prime, color="tab:purple", lw=1.2, ls="-.", label=f"dA' = {candidate.d_A_prime:.3g}")
    if d_A is not None:
        ax.axhline(d_A, color="tab:red", lw=1.4, label=f"dA = {d_A:.3g}")
    rng = analysis.range
    for a, piv in rng.landings:
        if a <= analysis.theta_d + 1e-9:
            ax.axvline(np.degrees(a), color="0.3", lw=0.8, ls=(0, (4, 3)))
            ax.annotate(f"pivot → v{piv + 1}", (np.degrees(a), 0), fontsize=7, rotation=90, va="bottom",
                        xytext=(2, 2), textcoords="offset points")
    if rng.theta_t < analysis.theta_d:
        ax.axvline(np.degrees(rng.theta_t), color="tab:orange", lw=1.0)
        ax.annotate("θt", (np.degrees(rng.theta_t), ax.get_ylim()[1]), color="tab:orange", fontsize=8,
                    va="top", xytext=(2, -2), textcoords="offset points")
    ax.set_xlim(0, np.degrees(analysis.theta_d))
    ax.set_ylim(bottom=0)
    lab = "θ (deg, clockwise)" if sign < 0 else "θ (deg)"
    ax.set_xlabel(lab)
    ax.set_ylabel(f"height above the table ({part.units})")
    ax.set_title(title or f"Constrained toppling graph: {part.name}, dA' = {candidate.d_A_prime:.3g} {part.units}")
    ax.grid(alpha=0.25)
    ax.legend(fontsize=7, loc="upper left", ncol=2, framealpha=0.85)
    fig.tight_layout()
    return fig
