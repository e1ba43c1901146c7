"""`jawgen analyze PART` and `jawgen plot-graph PART -o FILE`: the constrained toppling analysis (paper
Section 4) as text or JSON, and its graph (the paper's Figure 7)."""
from __future__ import annotations

from pathlib import Path

from ..mechanics.analysis import analyze
from ..plots import toppling_graph_figure
from ._args import add_strict, load_part_checked
from ._output import EXIT_NO_DESIGN, EXIT_OK, emit_json, log

ANALYZE_DESCRIPTION = ("Pivots, stable orientations, θt, θn and the feasible toppling-tip heights dA for "
                       "each constraining-tip height dA' (paper Section 4).")
PLOT_GRAPH_DESCRIPTION = "Draw R, V_i, H_i, J_i over θ with the feasible dA band (the paper's Figure 7)."


def analyze_arguments(a) -> None:
    a.add_argument("part", help="part file (.toml)")
    a.add_argument("--json", action="store_true", help="print JSON only")
    a.add_argument("--d-A-prime", dest="d_A_prime", type=float, action="append",
                   help="also analyse this constraining-tip height (part units); repeatable")
    add_strict(a)


def cmd_analyze(args) -> int:
    part = load_part_checked(args.part, args.strict)
    res = analyze(part, d_A_prime=args.d_A_prime)
    d = res.to_dict()
    if args.json:
        emit_json(d)
    else:
        u = part.units
        log(args, f"{part.name}: {len(part.geometry.vertices)} hull vertices ({u}), toppling "
                  f"{d['direction']} to {d['target_angle_deg']:.2f}°", 0)
        if d["dropped_points"]:
            log(args, f"  note: {d['dropped_points']} outline point(s) inside the convex hull or collinear "
                      f"were dropped")
        piv = ", ".join(f"v{p['vertex']} [{p['from_deg']:.1f}°, {p['to_deg']:.1f}°)" for p in d["pivots"])
        log(args, f"  pivots: {piv}")
        log(args, f"  stable at {', '.join(f'{a:.2f}°' for a in d['stable_angles_deg'])}; "
                  f"θt = {d['theta_t_deg']:.2f}°, θn = {d['theta_n_deg']:.2f}°")
        log(args, f"  jaw drive: {d['drive']} (the verdicts assume it; [gripper] drive)")
        for c in d["candidates"]:
            feas = ", ".join(f"[{lo:.4g}, {hi:.4g}]" for lo, hi in c["feasible_d_A"]) or "none"
            tag = " (requested)" if c["requested"] else ""
            edge = f"e{c['edge']}" if c["edge"] else "—"
            log(args, f"  dA' = {c['d_A_prime']:.4g} {u} on {edge}{tag}: feasible dA {feas}")
        if not d["feasible"]:
            log(args, "  no toppling-tip height works for any A' candidate (see `jawgen plot-graph`)")
    return EXIT_OK if res.feasible else EXIT_NO_DESIGN


def plot_graph_arguments(g) -> None:
    g.add_argument("part", help="part file (.toml)")
    g.add_argument("-o", "--output", required=True, help="image file to write (.png, .svg, .pdf)")
    g.add_argument("--d-A-prime", dest="d_A_prime", type=float, action="append",
                   help="constraining-tip height to draw (default: the candidate with the widest feasible "
                        "band)")
    g.add_argument("--d-A", dest="d_A", type=float, help="draw this toppling-tip height")
    add_strict(g)


def cmd_plot_graph(args) -> int:
    part = load_part_checked(args.part, args.strict)
    res = analyze(part, d_A_prime=args.d_A_prime)
    cand = None
    if args.d_A_prime:
        want = args.d_A_prime[-1]
        cand = min(res.candidates, key=lambda c: abs(c.d_A_prime - want))
    fig = toppling_graph_figure(res, cand, d_A=args.d_A)
    out = Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".tmp")
    fig.savefig(tmp, format=out.suffix.lstrip(".") or "png")
    tmp.replace(out)
    log(args, f"wrote {out}")
    return EXIT_OK
