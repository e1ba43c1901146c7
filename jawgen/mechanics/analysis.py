"""The toppling analysis of a part, in the part's own units: what `jawgen analyze` prints and notebooks call.

`analyze(part)` runs the constrained toppling graph for every A' candidate (the paper's ε-above-a-vertex
heights plus any the part file or caller asks for) and returns the feasible dA intervals;
`toppling_verdict(part, d_A, d_A_prime)` checks one pair of heights.  Lengths in and out are in `part.units`,
angles in degrees; the mechanics underneath work in millimetres and radians on `part.geometry`.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..part import Part, PartError
from . import toppling
from .radius import ToppleRange, check_target_angle, pivot_segments, resolve_target, toppling_range

__all__ = ["Candidate", "Analysis", "analyze", "toppling_verdict"]


@dataclass(frozen=True, eq=False)
class Candidate:
    """One constraining-tip height and the toppling-tip heights that work with it (part units)."""

    d_A_prime: float
    edge: int | None            # 1-based left-chain edge A' starts on (None if it touches none at θ = 0)
    feasible_d_A: list          # [[lo, hi], ...]
    graph: toppling.ToppleGraph = field(repr=False)
    requested: bool = False

    def to_dict(self) -> dict:
        return {"d_A_prime": self.d_A_prime, "edge": self.edge, "requested": self.requested,
                "feasible_d_A": [[lo, hi] for lo, hi in self.feasible_d_A]}


@dataclass(frozen=True, eq=False)
class Analysis:
    """The toppling analysis of a part: range, target, candidates.  Lengths
    in part units, angles in degrees."""

    part: Part
    range: ToppleRange
    theta_d: float               # rad, canonical (positive)
    candidates: tuple

    @property
    def sign(self) -> float:
        return -1.0 if self.part.geometry.mirrored else 1.0

    @property
    def feasible(self) -> bool:
        return any(c.feasible_d_A for c in self.candidates)

    def to_dict(self) -> dict:
        g, s = self.part.geometry, self.sign
        deg = lambda a: float(np.round(s * np.degrees(a), 6))
        segs = pivot_segments(g.vertices, self.range.theta_n)
        return {
            "part": self.part.name,
            "units": self.part.units,
            "direction": "clockwise" if g.mirrored else "counter-clockwise",
            "vertices": np.round(g.to_file_frame(g.vertices), 9).tolist(),
            "dropped_points": g.dropped_points,
            "pivots": [{"vertex": p + 1, "from_deg": deg(a), "to_deg": deg(b)} for a, b, p in segs],
            "stable_angles_deg": [deg(a) for a in self.range.stable],
            "unstable_angles_deg": [deg(a) for a in self.range.unstable],
            "theta_t_deg": deg(self.range.theta_t),
            "theta_n_deg": deg(self.range.theta_n),
            "target_angle_deg": deg(self.theta_d),
            "drive": self.part.gripper.drive,
            "feasible": self.feasible,
            "candidates": [c.to_dict() for c in self.candidates],
        }


def _to_units(part: Part, intervals) -> list:
    return [[round(lo / part.scale, 9), round(hi / part.scale, 9)] for lo, hi in intervals]


def analyze(part: Part, d_A_prime=None, *, mu_table=None, mu_tip=None) -> Analysis:
    """The constrained toppling graph and feasible toppling-tip heights for every A' candidate.

    d_A_prime: extra constraining-tip heights (part units) to analyse besides the ε
    candidates and the part file's.
    """
    g = part.geometry
    rng = toppling_range(g)
    theta_d = resolve_target(g, rng)
    asked = list(part.d_A_prime)
    if d_A_prime is not None:
        asked += list(np.atleast_1d(d_A_prime).astype(float))
    heights = [(h, k, False) for h, k in toppling.candidate_heights(g)]
    for h in asked:
        if not (np.isfinite(h) and h > 0):
            raise PartError("d_A_prime", f"constraining-tip heights must be finite and > 0, got {h}")
        heights.append((h * part.scale, None, True))
    cands, seen = [], set()
    thetas = toppling.theta_grid(g, theta_d)
    # what toppling_graph computes before it knows dA' (pose, tip A's terms on the right
    # chain), once per θ grid
    alpha_t, alpha_b = toppling.friction_angles(g, mu_table, mu_tip)
    frames = {}

    def frame(step):
        if step not in frames:
            frames[step] = toppling.graph_frame(g, thetas[::step], alpha_t, alpha_b)
        return frames[step]

    for h_mm, k, requested in heights:
        key = round(h_mm, 9)
        if key in seen:
            continue
        seen.add(key)
        # exact pruning: the feasible set is an intersection over θ rows, so if a quarter
        # of the rows already leave nothing, all of them do; only the candidates that
        # survive get the full graph
        graph = toppling.toppling_graph_on(g, h_mm, frame(4))
        if graph.feasible:
            graph = toppling.toppling_graph_on(g, h_mm, frame(1))
        edge0 = int(graph.edge_A_prime[0]) + 1 if graph.edge_A_prime[0] >= 0 else None
        cands.append(Candidate(round(h_mm / part.scale, 9), edge0 if k is None else k + 1,
                               _to_units(part, graph.feasible), graph, requested))
    return Analysis(part, rng, theta_d, tuple(cands))


def toppling_verdict(part: Part, d_A: float, d_A_prime: float, target_angle_deg: float | None = None, *,
                     mu_table=None, mu_tip=None) -> toppling.Verdict:
    """Does a toppling tip at d_A with the constraining tip at d_A_prime (part units) roll
    the part to the target?

    Returns a Verdict with `ok` and, when not ok, `criterion` (one of toppling.CRITERIA), `edge` (1-based),
    `angle_deg` and `message`; `margins` in part units.  target_angle_deg overrides the part's target
    (same sign convention).
    """
    for name, v in (("d_A", d_A), ("d_A_prime", d_A_prime)):
        if isinstance(v, bool) or not isinstance(v,
                                                 (int, float,
                                                  np.floating, np.integer)) or not np.isfinite(v) \
                or v <= 0:
            raise PartError(name, f"must be a positive height in {part.units}, got {v!r}")
    g = part.geometry
    rng = toppling_range(g)
    if target_angle_deg is None:
        theta_d = resolve_target(g, rng)
    else:
        theta_d = check_target_angle(abs(np.radians(float(target_angle_deg))), rng, target_angle_deg < 0)
    sc = part.scale
    fmt = lambda v: f"{v / sc:.4g} {part.units}"
    v = toppling.verdict(g, d_A * sc, d_A_prime * sc, theta_d, fmt=fmt, mu_table=mu_table, mu_tip=mu_tip)
    margins = {k: (None if m is None else m / sc) for k, m in v.margins.items()}
    sign = -1.0 if g.mirrored else 1.0
    angle = None if v.angle_deg is None else sign * v.angle_deg
    return toppling.Verdict(v.ok, v.criterion, v.edge, angle, v.message, margins)
