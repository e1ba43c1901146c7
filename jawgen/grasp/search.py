"""The tip design search: from the toppling graph to complete, ranked four-tip
designs (paper Sections 3 and 5).

For every A' candidate with feasible toppling heights, the most robust dA values (largest height margin to
every toppling criterion over θ) are re-checked with the true contact of the round tips; for each such (dA,
dA') the accessible fixturing placements B (right jaw) and B' (left jaw) are found on the final pose, and
every pair is scored by frictionless form closure.

Robustness score (documented in docs/mechanics.md): the smallest of the normalised margins
    toppling height margin / L,  B clearance to earlier poses / L,  B' clearance / L,  closure margin,
with L the part's size; a design is valid only if all are positive.  The best design and up to 10
alternatives are returned; when none exists, `reasons` says which phase fails where, and what would help.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import shapely
import shapely.affinity

from .. import constants
from .._version import __version__
from ..constants import just_before
from ..errors import InfeasibleGeometry
from ..mechanics import pushing, toppling
from ..mechanics.analysis import Analysis, analyze
from ..mechanics.heights import disc_contact, pose
from ..part import Gripper, Part, interface_to_table
from .accessibility import ACCESS_MIN_GAP, fixturing_candidates
from .closure import closure_margin, contact_wrenches
from .motion import JAW_GAP, check_angles, jaw_gap_need, jaw_opening
from .tolerance import tolerance, tolerance_context
from .trajectory import Trajectory, trajectory

__all__ = ["TipDesign", "Design", "design", "tips_to_dict", "JAW_GAP", "a_prime_centre", "jaw_screen"]


def nose_radius(grip) -> float:
    """Radius (mm) of the nose a jaw carries for a point tip (radius 0, the paper's ideal contact, which
    the mechanics keep): max(tool_radius, 0.75 wall_min), a tooth a tool cuts whose neck (1.5 wall_min
    wide) keeps the minimum wall up to it where the air cuts its sides (a nose of radius wall_min / 2
    erodes to nothing under the wall check; one of 0.55 wall_min still hung on necks thinner than the
    wall on 5 of 50 bench parts), and that strays from the point-tip path less than the clearance (the
    lever's 1 mm nose overlapped its point-tip poses by 0.31 mm, its 0.75 mm nose by less).  grip: any
    object with tool_radius and wall_min (mm)."""
    return max(float(grip.tool_radius), 0.75 * float(grip.wall_min))


#: a tooth's deflection at its contact under the grip force may be at most this fraction of the clearance (the
#: tooth_deflection check's limit, issue 15 item 5; `cad.profiles.neck_half_width` makes necks stiff enough)
DEFLECTION_FRACTION = 0.1

#: mm, how far a design tip may enter a sampled pose (the jaw checks' TOL, `tip_penetration`)
PENETRATION_TOL = constants.tol.jaw_check

#: rad, the pose step of the jaw screen (`jaw_screen`): the jaw checks' poses (`cad.build.jaw_inputs`)
SCREEN_POSE_STEP = np.radians(0.1)

#: the neck directions (degrees from the body's side, up positive) a tips-style tooth tries (`cad.profiles`)
NECK_ANGLES = (0.0, 20.0, -20.0, 40.0, -40.0, 60.0, -60.0, 90.0)


def machined_radius(grip) -> float:
    """Radius (mm) of the teeth a jaw carries: the tip radius, or a point tip's `nose_radius`."""
    return float(grip.tip_radius) if grip.tip_radius > 0 else nose_radius(grip)


#: smallest closure margin a design may have (the ε-quality, dimensionless): below it
#: a simulated grasp slips out
MIN_CLOSURE = 0.005

#: the designs tied with the best score whose tolerance is computed (the best among them), to bound its cost
MAX_TOLERANCES = 5


@dataclass(frozen=True, eq=False)
class TipDesign:
    """One four-tip design, canonical frame, mm.  Heights are tip-centre heights above the table; x_AB = x_B
    − x_A (right jaw), x_ApBp = x_B' − x_A' (left jaw), world X; contacts at θd relative to the pivot."""

    d_A: float
    d_A_prime: float
    d_B: float
    d_B_prime: float
    x_AB: float
    x_ApBp: float
    tip_radius: float
    centres: dict            # name -> (2,) tip centre in its jaw frame
    # name -> {"point": (2,) rel. C at θd, "normal": (2,), "edge": int, "vertex": int}
    contacts: dict
    edges_A: tuple           # edges A touches over the motion (0-based), in order
    edges_A_prime: tuple
    margins: dict            # mm except form_closure (dimensionless)
    score: float
    traj: Trajectory = field(repr=False)
    # mm: the box ±t of the six numbers every criterion survives (grasp.tolerance)
    tolerance: float | None = None


@dataclass(frozen=True, eq=False)
class Design:
    """The result of the search for one part."""

    part: Part
    analysis: Analysis
    best: TipDesign | None
    alternatives: tuple
    reasons: tuple

    @property
    def feasible(self) -> bool:
        return self.best is not None

    def to_dict(self) -> dict:
        """design.json (DESIGN.md contract): lengths in the part's units, angles in degrees, edges 1-based."""
        p, g = self.part, self.part.geometry
        sign = -1.0 if g.mirrored else 1.0
        out = {
            "part": p.name, "units": p.units, "feasible": self.feasible,
            "target_angle_deg": float(round(sign * np.degrees(self.analysis.theta_d), 9)),
            "direction": "clockwise" if g.mirrored else "counter-clockwise",
            "tip_radius": round(p.gripper.tip_radius / p.scale, 9),
            # the jaw drive the verdict assumes (`[gripper] drive`, the file's frame)
            "drive": p.gripper.drive,
        }
        if self.best is not None:
            out.update(tips_to_dict(self.best, p))
        else:
            out.update({"tips": None, "contacts": {}, "contact_edges": {}, "margins": {}})
            out["tolerance"] = 0.0                 # no design: nothing survives a move
        out["alternatives"] = [tips_to_dict(t, p) for t in self.alternatives]
        out["reasons"] = list(self.reasons)
        # outline points the convex hull left out (inside it, or collinear): the design is for the hull
        out["dropped_points"] = int(g.dropped_points)
        out["part_input"] = part_input(p)
        # the jaws are rebuilt from this file by `jawgen check`: their geometry may change between versions
        out["jawgen_version"] = __version__
        return out


def part_input(p: Part) -> dict:
    """The part as a part-file table (its own units), so design.json is self-contained (`jawgen verify`)."""
    grip = {
        k: (
            getattr(p.gripper, k) / p.scale
            if k in p.gripper.LENGTHS and getattr(p.gripper, k) is not None
            else getattr(p.gripper, k)
        )
        for k in (
            "tip_radius",
            "clearance",
            "tool_radius",
            "table_gap",
            "stroke",
            "grip_force",
            "wall_min",
            "finger_margin",
        )
    }
    grip = {k: float(round(v, 12)) for k, v in grip.items() if v is not None}
    grip["angle_tol_deg"] = float(round(np.degrees(p.gripper.angle_tol), 12))
    grip["material"] = p.gripper.material                  # the teeth's strength checks (issue 15, item 5)
    grip.update({k: float(getattr(p.gripper, k)) for k in ("youngs_modulus", "yield_strength")
                 if getattr(p.gripper, k) is not None})
    grip.update(gripper_interface_input(p))
    d = {
        "name": p.name,
        "units": p.units,
        "outline": p.outline.tolist(),
        "com": p.com.tolist(),
        "thickness": p.thickness,
        "mu_table": list(p.mu_table),
        "mu_tip": list(p.mu_tip),
        "epsilon": p.epsilon,
        "com_uncertainty": p.com_uncertainty,
        "gripper": grip,
    }
    if p.target_angle is not None:
        d["target_angle"] = p.target_angle
    if p.target_edge is not None:
        d["target_edge"] = p.target_edge
    if p.d_A_prime:
        d["d_A_prime"] = list(p.d_A_prime)
    return d


def gripper_interface_input(p: Part) -> dict:
    """The part's interface and datasheet limits as `[gripper]` keys in its units (only those it sets)."""
    g, out, default = p.gripper, {}, Gripper()
    mount = ("mount_bolt", "mount_cbore_dia", "mount_cbore_depth", "mount_spacing", "mount_base_thickness")
    for k in ("max_finger_length", "max_finger_mass", "guide_offset", "max_moment") + mount:
        v = getattr(g, k)
        # the shorthand's mount keys only when not the defaults
        if v is not None and v != getattr(default, k):
            out[k] = float(round(v / p.scale if k in g.LENGTHS else v, 12))
    if g.interface is not None:
        out["interface"] = interface_to_table(g.interface, p.scale)
    return out


def _r(v, scale):
    return None if v is None else float(round(v / scale, 9)) + 0.0


def tips_to_dict(t: TipDesign, part: Part) -> dict:
    g, scale = part.geometry, part.scale
    sign = -1.0 if g.mirrored else 1.0
    theta = just_before(t.traj.theta_d)
    contacts = {}
    for name, c in t.contacts.items():
        body = t.traj.to_body(np.asarray(c["point"])[None], theta)[0]
        filept = g.to_file_frame(body)
        contacts[name] = {"point": [float(round(x, 9)) + 0.0 for x in filept],
                          "edge": int(c["edge"]) + 1 if c["edge"] >= 0 else None,
                          "vertex": int(c["vertex"]) + 1 if c["vertex"] >= 0 else None}
    margins = {k: (None if v is None else float(round(v, 9)) if k == "form_closure" else _r(v, scale))
               for k, v in t.margins.items()}
    return {
        "tips": {"d_A": _r(t.d_A, scale), "d_A_prime": _r(t.d_A_prime, scale), "d_B": _r(t.d_B, scale),
                 "d_B_prime": _r(t.d_B_prime, scale), "x_AB": _r(sign * t.x_AB, scale),
                 "x_A_prime_B_prime": _r(sign * t.x_ApBp, scale)},
        "contacts": contacts,
        "contact_edges": {"A": [e + 1 for e in t.edges_A], "A_prime": [e + 1 for e in t.edges_A_prime],
                          "B": contacts["B"]["edge"], "B_prime": contacts["B_prime"]["edge"]},
        "margins": margins,
        "score": float(round(t.score, 9)),
        "tolerance": _r(t.tolerance, scale),
    }


def _edge_sequence(ids) -> tuple:
    seq = []
    for e in ids:
        e = int(e)
        if e >= 0 and (not seq or seq[-1] != e):
            seq.append(e)
    return tuple(seq)


def _toppling_choices(graph: toppling.ToppleGraph, intervals_mm, per_interval: int = 25, keep: int = 7):
    """Toppling heights spread over the feasible intervals (mm), with their height margin over θ: the most
    robust one and others across the band whose margin is at least a quarter of the best (closure and
    accessibility, not only toppling, decide the final choice)."""
    out = []
    for lo, hi in intervals_mm:
        if not np.isfinite(hi) or hi <= lo:
            continue
        hs = np.linspace(lo, hi, per_interval + 2)[1:-1]
        out += [
            (float(m), float(h))
            for m, h in zip(toppling.height_margins(graph, hs).min(axis=1), hs, strict=True)
        ]
    if not out:
        return []
    best = max(m for m, _ in out)
    good = sorted((h, m) for m, h in out if m >= 0.25 * best)
    idx = np.unique(np.linspace(0, len(good) - 1, min(keep, len(good))).round().astype(int))
    return [good[i] for i in idx]                                 # (height, margin)


def access_margin(heights, accessible, low: float | None = None, high: float | None = None) -> np.ndarray:
    """(k,) for each accessible height, how far (mm) the tip may move up or down before it is inaccessible
    (the distance to the nearest inaccessible sample, or to the ends of the admissible range [low, high], by
    default the sampled range); 0 where inaccessible.  heights (k,) increasing."""
    h = np.asarray(heights, float)
    low = h[0] if low is None else low
    high = h[-1] if high is None else high
    ok = np.asarray(accessible, bool)
    bad = h[~ok]
    # the nearest inaccessible sample below and above each height (heights increase, so bad does too)
    j = np.searchsorted(bad, h)                                  # bad[j - 1] < h <= bad[j]
    below = np.where(j > 0, bad[np.maximum(j - 1, 0)] if bad.size else 0.0, np.nan)
    above = np.where(j < bad.size, bad[np.minimum(j, bad.size - 1)] if bad.size else 0.0, np.nan)
    d_lo = np.where(np.isnan(below), h - low, h - below)
    d_hi = np.where(np.isnan(above), high - h, above - h)
    return np.where(ok, np.minimum(d_lo, d_hi), 0.0)


def design(
    part: Part,
    *,
    d_A: float | None = None,
    d_A_prime: float | None = None,
    max_alternatives: int = 10,
    per_side: int = 160,
    exhaustive: bool = False,
    explain: bool = True,
) -> Design:
    """Search complete four-tip designs for a part; the best first.  See the module docstring.

    d_A, d_A_prime (part units, optional) pin the toppling / constraining tip heights (tip centres): the
    search then only chooses what is left free.  The (dA, dA') choices are visited best toppling margin
    first and skipped once they cannot enter the returned designs (branch and bound on the score);
    exhaustive=True visits every one (the same result, slower: for checking the bound).  explain=False
    leaves a part with no design without reasons (an empty tuple): the explanations and the other drives'
    searches can take longer than the search itself, and a caller that keeps only designs (a sweep over
    random parts) does not read them; a design found is the same.

    The steps: the analysis (with the lowest admissible A' for round tips, `_low_a_prime_heights`), the
    (dA, dA') choices (`_choices`), the branch and bound over them (`_search`), then the ranked designs
    with their tolerances (`_ranked`, `_with_tolerances`) or the reasons there is none
    (`_pinned_reasons`, `_no_design_reasons`).
    """
    g = part.geometry
    asked = [] if d_A_prime is None else [d_A_prime]
    if d_A_prime is None and part.gripper.tip_radius > 0:
        asked = _low_a_prime_heights(part)
    analysis = analyze(part, d_A_prime=asked or None)
    theta_d = analysis.theta_d
    thetas = toppling.theta_grid(g, theta_d)
    frame = toppling.pose_frame(g, thetas)             # poses and tip contacts shared by every verdict below
    log = _SearchLog()
    choices = _choices(part, analysis, d_A, d_A_prime, log)
    designs = _search(part, analysis, choices, thetas, frame, max_alternatives + 1, per_side, exhaustive, log)
    if designs:
        best, alts = _ranked(designs, max_alternatives)
        best, alts = _with_tolerances(part, theta_d, thetas, frame, jaw_opening(part), best, alts)
        return Design(part, analysis, best, tuple(alts), ())
    if d_A is not None and not log.any_topple:
        return Design(part, analysis, None, (), _pinned_reasons(part, analysis, d_A, d_A_prime, thetas))
    if not explain:
        return Design(part, analysis, None, (), ())
    reasons = _no_design_reasons(part, analysis, log)
    if part.gripper.drive == "any" and d_A is None and d_A_prime is None:
        reasons += _other_drives(part, max_alternatives, per_side)
    return Design(part, analysis, None, (), tuple(reasons))


def _low_a_prime_heights(part: Part) -> list:
    """[h] (part units): the lowest admissible A' centre height, table_gap + r (mm, rounded to 1e-9
    part units), when some A' candidate height (the paper's ε candidates of
    `toppling.candidate_heights` and the part's d_A_prime list) puts a round tip's centre
    (`_centre_height`) below it (its disc would enter the table gap); else []."""
    g, grip = part.geometry, part.gripper
    low = grip.table_gap + grip.tip_radius
    heights = [(h, False) for h, _ in toppling.candidate_heights(g)] + \
              [(h * part.scale, True) for h in part.d_A_prime]
    return sorted({round(low / part.scale, 9) for h, req in heights if _centre_height(part, h, req) < low})


@dataclass
class _SearchLog:
    """What the search met on its way, for the reasons of a part with no design
    (`_no_design_reasons`); filled in place by `_choices` and `_search` (a mutable record: one per
    `design` call).  Heights in mm unless said."""

    any_topple: bool = False       # some choice topples the part (its verdict holds and its push slides)
    low_tips: list = field(default_factory=list)    # heights (part units) whose tip disc dips below table_gap
    push_fail: list = field(default_factory=list)   # `pushing.PushSide.message` of pushes that do not slide
    traj_fail: list = field(default_factory=list)   # messages of trajectories whose tip loses the part
    access_fail: list = field(default_factory=list)  # (dA, dA') with no accessible B or B'
    closure_fail: int = 0          # choices with accessible B and B' but no closing pair
    low_noses: int = 0             # point-tip choices whose contacts sit too low for the jaws' noses
    jaw_fail: list = field(default_factory=list)    # why designs were dropped by `jaw_screen`


def _choices(part: Part, analysis: Analysis, d_A, d_A_prime, log: _SearchLog) -> list:
    """[(dA, ap_centre, margin)], best first: every (toppling, constraining) tip-centre height pair (mm)
    worth a look, with its point-tip height margin over θ (mm: an upper bound of the score times L of any
    design made from it, the score being the smallest normalised margin, the toppling one among them).  The
    A' candidates are the analysis' (only the requested d_A_prime, part units, when given); dA is pinned to
    d_A (part units) or spread over the feasible intervals (`_toppling_choices`).  A tip whose disc (a
    point tip's nose) would dip below the table gap is left out, its height noted in log.low_tips.  Sorted
    by margin descending, then the heights."""
    grip = part.gripper
    # a tip's disc (a point tip's nose) stays above the table gap
    low = grip.table_gap + machined_radius(grip)
    choices = []
    for cand in analysis.candidates:
        if d_A_prime is not None and not (cand.requested
                                          and abs(cand.d_A_prime - d_A_prime) < constants.tol.coincident):
            continue
        if not cand.feasible_d_A and d_A is None:
            continue
        ap_centre = a_prime_centre(part, cand)
        if ap_centre < low:
            log.low_tips.append(cand.d_A_prime)
            continue
        intervals = [(lo * part.scale, hi * part.scale) for lo, hi in cand.feasible_d_A]
        if d_A is not None:
            h = d_A * part.scale
            picks = [(h, float(np.min(toppling.height_margin(cand.graph, h))))]
        else:
            picks = _toppling_choices(cand.graph, intervals)
        for dA, margin_pt in picks:
            if dA < low:
                log.low_tips.append(dA / part.scale)
                continue
            choices.append((dA, ap_centre, margin_pt))
    choices.sort(key=lambda c: (-c[2], c[0], c[1]))
    return choices


def _search(
    part: Part,
    analysis: Analysis,
    choices,
    thetas,
    frame,
    keep: int,
    per_side: int,
    exhaustive: bool,
    log: _SearchLog,
) -> list:
    """Every TipDesign found from `choices` (`_choices`: visited in order), each choice through
    the phases: the toppling verdict, the fixed drive's push, the trajectory, the accessible
    fixturing pairs and their closure (`_fixturing`), the round tips' own margin, the designs
    (`_designs`) and the jaw screen (`jaw_screen`).

    Branch and bound: once `keep` distinct designs are found (unless exhaustive), a choice whose bound margin
    / L is below the keep-th best score cannot enter the returned list, and neither can pairs whose access
    margin / L is below it (scores compared rounded to 1e-9, as in `_ranked`).  Failures are noted in log."""
    g, grip = part.geometry, part.gripper
    r, L, theta_d = grip.tip_radius, g.size, analysis.theta_d
    opening = jaw_opening(part)
    found_scores = {}                                  # design key -> score
    side_cache = {}                                    # (side, first-tip height) -> FixturingCandidates
    # each jaw's own motion, per first-tip height (`trajectory`)
    motions = {}
    pushes = {}                                        # first-tip height -> pushing.PushSide (fixed drives)
    screens = {}                   # id(trajectory) -> (trajectory, its `jaw_screen` cache)
    designs = []
    for dA, ap_centre, margin_pt in choices:
        bounded = len(found_scores) >= keep and not exhaustive
        if bounded:
            kth = sorted(found_scores.values(), reverse=True)[keep - 1]
            if margin_pt / L < kth - constants.tol.score_tie:
                break
        v = toppling.verdict(g, dA, ap_centre, theta_d, thetas=thetas, tip_radius=r, frame=frame)
        if not v.ok:
            continue
        push = _fixed_drive_push(part, dA, ap_centre, pushes)
        if push is not None and not push.slides:
            log.push_fail.append(push.message)
            continue
        log.any_topple = True
        try:
            traj = trajectory(g, theta_d, dA, ap_centre, r, memo=motions)
        except InfeasibleGeometry as exc:  # a tip loses the part between the verdict's samples
            log.traj_fail.append(str(exc))
            continue
        fixturing = _fixturing(part, traj, opening, grip.angle_tol, per_side, L, side_cache,
                        min_score=kth - constants.tol.score_tie if bounded else None)
        if fixturing is None:
            log.access_fail.append((dA, ap_centre))
            continue
        if not fixturing.pairs:
            log.closure_fail += 1
            continue
        # the round tips' own margin (bisection on the exact verdict) only where it can change the ranking
        if bounded and fixturing.best_other < kth - constants.tol.score_tie:
            continue
        topple_margin = (
            margin_pt
            if r == 0
            else min(margin_pt, _disc_margin(g, thetas, dA, ap_centre, r, theta_d, frame=frame))
        )
        state = v.state                  # `toppling.evaluate` of these tips, as the verdict read it
        found = _designs(fixturing, traj, state, topple_margin, v, L,
                         min_contact_z=grip.table_gap + 2 * nose_radius(grip) if r == 0 else None)
        if r == 0 and not found and fixturing.pairs:
            log.low_noses += 1
        # designs whose jaws would fail their checks are dropped here, before any jaw is built (issue 15, item
        # 6) the trajectory is kept with its cache: a freed one's id could be reused by the next (stale poses)
        screen = screens.setdefault(id(traj), (traj, {}))[1]
        why = [jaw_screen(part, t, screen) for t in found]
        log.jaw_fail += [w for w in why if w is not None]
        found = [t for t, w in zip(found, why, strict=True) if w is None]
        designs.extend(found)
        for t in found:
            found_scores[_key(t)] = max(t.score, found_scores.get(_key(t), -np.inf))
    return designs


def _ranked(designs: list, max_alternatives: int) -> tuple:
    """(best, [alternatives]): the designs by score (ties, equal to float noise, break on the closure margin,
    then the heights: a scale-invariant order), the alternatives up to max_alternatives designs distinct from
    the best and each other (`_key`)."""
    designs = sorted(designs, key=lambda d: (-round(d.score, 9), -round(d.margins["form_closure"], 9),
                                             round(d.d_A, 6), round(d.d_A_prime, 6), round(d.d_B, 6),
                                             round(d.d_B_prime, 6)))
    best = designs[0]
    alts = []
    seen = {_key(best)}
    for d in designs[1:]:
        key = _key(d)
        if key not in seen:
            seen.add(key)
            alts.append(d)
        if len(alts) >= max_alternatives:
            break
    return best, alts


def _pinned_reasons(part: Part, analysis: Analysis, d_A: float, d_A_prime, thetas) -> tuple:
    """Why a pinned toppling height d_A (part units) topples the part with no A' candidate (the requested
    d_A_prime only, when given): each candidate's verdict, one line each."""
    g, r = part.geometry, part.gripper.tip_radius
    reasons = []
    for cand in analysis.candidates:
        if d_A_prime is not None and not (cand.requested
                                          and abs(cand.d_A_prime - d_A_prime) < constants.tol.coincident):
            continue
        v = toppling.verdict(g, d_A * part.scale, a_prime_centre(part, cand), analysis.theta_d, thetas=thetas,
                             tip_radius=r, fmt=lambda x: f"{x / part.scale:.4g} {part.units}")
        reasons.append(f"{v.criterion}: with dA = {d_A:.4g} {part.units} and dA' = {cand.d_A_prime:.4g} "
                       f"{part.units}: {v.message}")
    return tuple(reasons)


def _no_design_reasons(part: Part, analysis: Analysis, log: _SearchLog) -> list:
    """The reasons a user can act on for a part with no design, the most actionable first: `_explain`'s by
    phase, then the push of a fixed drive, low tips and noses, the jaw screen's drops and lost tips (log)."""
    grip, r = part.gripper, part.gripper.tip_radius
    reasons = _explain(
        part, analysis, log.any_topple and not log.push_fail, log.access_fail, log.closure_fail
    )
    if log.push_fail and not log.any_topple:
        reasons.insert(
            0,
            f"pushing: with one jaw still ({grip.drive}) the moving jaw's first tip pushes the part "
            f"to the still one first, and for every toppling design it does not slide flat: "
            f"{log.push_fail[0]}",
        )
    if log.low_tips and not log.any_topple:
        reasons.append(
            f"contact: some feasible tip heights (e.g. {log.low_tips[0]:.4g} {part.units}) put a tip's "
            f"disc below the table gap ({(grip.table_gap + r) / part.scale:.4g} {part.units} for the "
            f"centre); use a smaller {'tip_radius or ' if r > 0 else ''}table_gap"
        )
    if log.low_noses:
        reasons.append(
            f"contact: point tips (tip_radius = 0) are machined as noses of radius "
            f"{nose_radius(grip) / part.scale:.4g} {part.units}, and every design found touches the part "
            f"lower than {(grip.table_gap + 2 * nose_radius(grip)) / part.scale:.4g} {part.units}, where a "
            f"nose would dip below the table gap; use disc tips (tip_radius > 0) or a smaller table_gap"
        )
    if log.jaw_fail:  # every design found was dropped for its jaws: that is the reason to act on
        reasons.insert(
            0, f"{log.jaw_fail[0]} ({len(log.jaw_fail)} designs dropped before their jaws were built)"
        )
    if log.traj_fail:
        reasons.append(
            f"contact: {log.traj_fail[0]} (between the analysis samples); the band of toppling heights "
            f"is too narrow there: try a smaller target angle"
        )
    if not reasons:
        reasons.append(
            "no design satisfies every phase (rolling, accessibility, closure) at once; try another "
            "target angle or smaller tips"
        )
    return reasons


def _signed_distances(point, polys) -> np.ndarray:
    """(m,) signed distance (mm) from a point (2,) to each polygon of polys (m,):
    negative inside (the depth)."""
    centre = shapely.points(np.asarray(point, dtype=np.float64))
    dist = shapely.distance(centre, polys)
    inside = shapely.contains_xy(polys, float(point[0]), float(point[1]))
    if np.any(inside):
        dist[inside] = -shapely.distance(centre, shapely.get_exterior_ring(polys[inside]))
    return dist


def _screen_poses(traj: Trajectory, side: str) -> np.ndarray:
    """(m,) the part's poses (shapely Polygons) in the side's jaw frame at the jaw checks' angles: θ from 0
    to θd in SCREEN_POSE_STEP steps, as `cad.build.jaw_inputs` samples them."""
    return shapely.polygons(traj.part_vertices(side, check_angles(traj.theta_d, SCREEN_POSE_STEP)))


def jaw_body(polys, side, deepest_x, grip) -> tuple:
    """(air, body): a cheap image of a tips-style jaw's construction (`cad.profiles`), mm: the air is
    the union of every fifth pose (0.5° apart) dilated by the clearance; the body is the block from
    the front face at deepest_x (the deepest nose centre) back past the air by two walls and from the
    table gap to two walls above the part, minus the air, opened by wall_min / 2, its pieces that
    reach the top wall (where the mount is) kept."""
    c, wall = grip.clearance, grip.wall_min
    air = shapely.union_all(polys[::5]).buffer(c)
    x0, z0, x1, z1 = air.bounds
    back = x1 + 2 * wall if side == "right" else x0 - 2 * wall
    top = z1 + 2 * wall
    lo, hi = min(deepest_x, back), max(deepest_x, back)
    body = shapely.box(lo, grip.table_gap, hi, top).difference(air)
    body = body.buffer(-wall / 2).buffer(wall / 2)
    mount = shapely.box(lo, top - wall, hi, top)
    pieces = [g for g in shapely.get_parts(body) if g.intersects(mount)]
    return air, shapely.union_all(pieces) if pieces else None


def nose_cut_off(centre, radius, side, deepest_x, air, body, grip) -> bool:
    """Whether the sweep would cut a nose (centre (2,), radius mm) off its jaw's body in XZ (then a web
    carries it): none of the necks `cad.profiles` tries (NECK_ANGLES, towards the body: +x for the right
    jaw, −x for the left; the hull of the nose and a disc of half-width max(r, 0.55 wall_min) at the
    front face at deepest_x plus r + clearance + 2 half-widths, or straight up past the part) joins the
    nose to `jaw_body`'s body through the air."""
    if body is None:
        return False                     # the build reports a block the sweep cuts through
    c, h = grip.clearance, max(radius, 0.55 * grip.wall_min)
    sgn = 1.0 if side == "right" else -1.0
    nose = shapely.Point(*centre).buffer(radius)
    top = body.bounds[3]
    for angle in NECK_ANGLES:
        a = np.radians(angle)
        d = np.array([sgn * np.cos(a), np.sin(a)])
        if angle == 90.0:
            reach = max(top - centre[1], 0.0) + h
        else:
            reach = max(sgn * (deepest_x - centre[0]), 0.0) / max(np.cos(a), 0.3) + radius + c + 2 * h
        back = shapely.Point(*(centre + reach * d)).buffer(h)
        neck = shapely.convex_hull(shapely.union(nose, back)).difference(air)
        joined = shapely.union_all([nose, neck, body])
        if len(shapely.get_parts(joined)) == 1:
            return False
    return True


def jaw_screen(part: Part, t: TipDesign, cache: dict | None = None) -> str | None:
    """Why the jaws of design t would fail their checks, estimated before they are built (issue 15, item 6),
    or None.  In each jaw's frame, over the jaw checks' poses (`_screen_poses`):

    * tip penetration (every tip radius): a design tip's signed distance to a pose below −PENETRATION_TOL (the
      `tip_penetration` check itself: the same poses and distances);
    * for point tips (radius 0), the machined nose of radius `nose_radius` centred at contact + radius · n at
      θd (n the part's outward normal there, `cad.profiles.effective_teeth`):
      - nose deviation: the nose disc enters a pose by radius − distance of its centre at least the clearance
        (the `nose_deviation` check measures the nose with its fillets, never less);
      - a nose the sweep cuts off (`nose_cut_off`) is carried by the web as the bare nose disc at least: a
        cantilever along Y of length a = W/2 (W = thickness + 2 finger_margin) with I = π r⁴ / 4, deflecting
        F a³ / (3 E I) and stressed to F a r / I under the grip force F (`checks.tooth_beams`' web model):
        above DEFLECTION_FRACTION × clearance or the yield fails.
    The analysis stays the ideal point contact; only the machined nose is re-checked (issue 15, item 3).
    cache: a dict shared by the designs of one trajectory (their A and A' noses and poses are the same)."""
    cache = {} if cache is None else cache
    grip, traj, u = part.gripper, t.traj, part.units
    fmt = lambda x: f"{x / part.scale:.3g} {u}"  # noqa: E731
    td = traj.theta_d
    sides = (("right", ("A", "B")), ("left", ("A_prime", "B_prime")))
    for side, names in sides:
        if side not in cache:
            cache[side] = _screen_poses(traj, side)
        polys = cache[side]
        for name in names:
            # the first tips (A, A') are the same for every design of the trajectory: measured once
            key = ("distances", side, name, tuple(np.asarray(t.centres[name], dtype=float).tolist()))
            if key not in cache:
                cache[key] = _signed_distances(t.centres[name], polys)
            dist = cache[key] - t.tip_radius
            k = int(np.argmin(dist))
            if dist[k] < -PENETRATION_TOL * (1 + constants.tol.limit_rel):
                return (f"jaws: tip {name} would enter the part by {fmt(-dist[k])} at θ = "
                        f"{np.degrees(k * td / (len(polys) - 1)):.2f}° (more than {fmt(PENETRATION_TOL)})")
    if t.tip_radius > 0:
        return _cusp_reason(part, t, sides, cache)
    r = nose_radius(grip)
    noses, fronts = {}, {}
    for side, names in sides:
        xd = float(traj.offset(side, [td])[0])
        noses[side] = {
            n: np.asarray(t.contacts[n]["point"]) + [xd, 0.0] + r * np.asarray(t.contacts[n]["normal"])
            for n in names
        }
        fronts[side] = (max if side == "right" else min)(float(c[0]) for c in noses[side].values())
    for side, _ in sides:
        for name, centre in noses[side].items():
            key = (side, name, tuple(np.round(centre, 9)), fronts["right"], fronts["left"])
            if key not in cache:
                cache[key] = _nose_reason(part, traj, name, centre, r, side, fronts, cache)
            if cache[key] is not None:
                return cache[key]
    return None


#: quarter-circle segments of the buffers in `_cusp_reason`: those of the jaw's construction (`cad.profiles`
#: QUAD_SEGS), whose closing fills a little less than an exact one
CUSP_QUAD_SEGS = 16


def _cusp_reason(part: Part, t: TipDesign, sides, cache) -> str | None:
    """`jaw_screen`'s estimate for two round teeth of one jaw closer than the tool's diameter (mm), or None.

    A tool of radius R cannot cut between two discs of radius r whose gap |c1 − c2| − 2r is below 2R:
    the jaw's construction closes its material by R (`cad.profiles`), which fills the cusp between them
    with closing(disc1 ∪ disc2, R) − (disc1 ∪ disc2) at least (closing is monotone: the body only adds
    to it).  Where that fill enters a pose deeper than PENETRATION_TOL (the depth
    `checks.material_depth` measures: twice the largest inscribed circle of the overlap), the jaw's
    material_penetration check would fail: the part's corner between the two tips sits in the cusp
    (bench part rand-073 with 5 mm tips: tips A and B 0.27 mm apart, the fill 0.016 mm deep in the part
    at θd).  The buffers have the construction's segments; the fill within the discs' sagitta +
    PENETRATION_TOL of them is left out (their polygons' rounding)."""
    grip, traj, u = part.gripper, t.traj, part.units
    r, tool = float(t.tip_radius), float(grip.tool_radius)
    fmt = lambda x: f"{x / part.scale:.3g} {u}"  # noqa: E731
    for side, (n1, n2) in sides:
        c1, c2 = np.asarray(t.centres[n1], float), np.asarray(t.centres[n2], float)
        gap = float(np.hypot(*(c1 - c2))) - 2 * r
        if gap >= 2 * tool:
            continue
        discs = shapely.union(shapely.Point(*c1).buffer(r, quad_segs=CUSP_QUAD_SEGS),
                              shapely.Point(*c2).buffer(r, quad_segs=CUSP_QUAD_SEGS))
        closed = discs.buffer(tool, quad_segs=CUSP_QUAD_SEGS).buffer(-tool, quad_segs=CUSP_QUAD_SEGS)
        sagitta = r * (1 - np.cos(np.pi / (4 * CUSP_QUAD_SEGS)))        # the discs' polygons' rounding
        fill = closed.difference(discs.buffer(sagitta + PENETRATION_TOL, quad_segs=CUSP_QUAD_SEGS))
        if fill.is_empty:
            continue
        polys = cache[side]
        shapely.prepare(fill)
        depth, at = 0.0, 0
        for k in np.flatnonzero(shapely.intersects(fill, polys)):
            inter = shapely.intersection(fill, polys[k])
            pieces = [g for g in getattr(inter, "geoms", [inter]) if g.geom_type == "Polygon" and g.area > 0]
            if pieces:
                d = 2.0 * float(np.max(shapely.length(shapely.maximum_inscribed_circle(
                    np.array(pieces, dtype=object), constants.tol.inscribed_circle))))
                if d > depth:
                    depth, at = d, int(k)
        if depth > PENETRATION_TOL:
            return (f"jaws: tips {n1} and {n2} are {fmt(max(gap, 0.0))} apart, less than the tool's diameter "
                    f"{fmt(2 * tool)}: the material a tool of radius {fmt(tool)} leaves between them "
                    f"would enter the part by {fmt(depth)} at θ = "
                    f"{np.degrees(at * traj.theta_d / (len(polys) - 1)):.2f}° "
                    f"(more than {fmt(PENETRATION_TOL)}); smaller tips or a smaller tool_radius")
    return None


def _nose_reason(part: Part, traj, name, centre, r, side, fronts, cache) -> str | None:
    """`jaw_screen`'s nose deviation and web strength estimates for one nose (mm) of `side`,
    or None.  fronts: {side: x of its front face (the deepest nose centre)}; cache:
    `jaw_screen`'s (it keeps the `jaw_body`s)."""
    grip, u = part.gripper, part.units
    fmt = lambda x: f"{x / part.scale:.3g} {u}"  # noqa: E731
    polys = cache[side]
    deviation = float(r - np.min(_signed_distances(centre, polys)))
    if deviation >= grip.clearance * (1 - constants.tol.limit_rel):
        return (
            f"jaws: point tip {name} is machined as a nose of radius {fmt(r)}, which would enter the part's "
            f"point-tip poses by {fmt(deviation)}, at least the clearance {fmt(grip.clearance)}"
        )
    modulus, yield_mpa = grip.elastic
    arm = (part.geometry.thickness + 2 * grip.finger_margin) / 2
    inertia = np.pi * r ** 4 / 4
    deflection = grip.grip_force * arm ** 3 / (3 * modulus * inertia)
    stress = grip.grip_force * arm * r / inertia
    limit = DEFLECTION_FRACTION * grip.clearance
    if deflection <= limit * (1 + constants.tol.limit_rel) and stress <= yield_mpa * (
        1 + constants.tol.limit_rel
    ):
        # even a web would carry it: no need to know whether the sweep cuts it
        return None
    for s in ("right", "left"):
        if ("body", s, fronts[s]) not in cache:
            cache[("body", s, fronts[s])] = jaw_body(cache[s], s, fronts[s], grip)
    air, body = cache[("body", side, fronts[side])]
    other = "left" if side == "right" else "right"
    other_body = cache[("body", other, fronts[other])][1]
    if body is not None and other_body is not None:
        # the jaws of a style are trimmed clear of each other at θd (`cad.build.trimmed_pair`): the other
        # jaw's body, in this jaw's frame, is air too
        shift = float(traj.left_in_right([just_before(traj.theta_d)])[0])
        other_body = shapely.affinity.translate(other_body, xoff=shift if side == "right" else -shift)
        trim = other_body.buffer(max(jaw_gap_need(grip), grip.tool_radius))
        air = shapely.union(air, trim)
        body = body.difference(trim)
        mount = shapely.box(body.bounds[0], body.bounds[3] - grip.wall_min, body.bounds[2], body.bounds[3])
        pieces = [g for g in shapely.get_parts(body) if g.intersects(mount)]
        body = shapely.union_all(pieces) if pieces else None
    if not nose_cut_off(centre, r, side, fronts[side], air, body, grip):
        return None
    return (
        f"jaws: the sweep cuts point tip {name}'s nose (radius {fmt(r)}) off its jaw, and the web that "
        f"carries it across the finger would deflect {fmt(deflection)} (limit {fmt(limit)}) and be stressed "
        f"to {stress:.3g} MPa (yield {yield_mpa:g} MPa) under {grip.grip_force:g} N; use disc tips "
        f"(tip_radius > 0), a thinner part or a lower grip_force"
    )


def _with_tolerances(part, theta_d, thetas, frame, opening, best, alts):
    """The best design and the alternatives tied with its score, with their tolerances (`grasp.tolerance`,
    mm), the one with the largest tolerance first (equal margins: the one a machinist can hold best wins); at
    most MAX_TOLERANCES of them, the other alternatives keep tolerance None (not computed: the bisection
    costs about a fifth of a second per design, bench/bench_tolerance.py)."""
    grip, g = part.gripper, part.geometry
    ctx = tolerance_context(
        g,
        theta_d,
        angle_tol=grip.angle_tol,
        tip_radius=grip.tip_radius,
        opening=opening,
        min_gap=max(ACCESS_MIN_GAP, constants.tol.access_min_gap_rel * g.size),
        min_closure=MIN_CLOSURE,
        thetas=thetas,
        frame=frame,
    )
    ranked = [best] + list(alts)
    tied = [i for i, d in enumerate(ranked) if round(d.score, 9) == round(best.score, 9)][:MAX_TOLERANCES]
    for i in tied:
        ranked[i] = dataclasses.replace(ranked[i], tolerance=tolerance(ctx, ranked[i]))
    # a stable sort of the tied head by tolerance (round to 1e-9 mm so that float noise keeps the old order)
    head = sorted((ranked[i] for i in tied), key=lambda d: -round(d.tolerance, 9))
    ranked = head + [d for i, d in enumerate(ranked) if i not in set(tied)]
    return ranked[0], ranked[1:]


def _fixed_drive_push(part: Part, d_A: float, ap_centre: float, memo: dict):
    """With one jaw still (drive "left-fixed" / "right-fixed", canonical frame), the moving
    jaw's first tip pushes the part along the table until it meets the still jaw's first tip,
    where the toppling starts: the push (`pushing.pushing_side`, the part on its resting edge)
    must slide it flat.  None for the other drives.
    d_A, ap_centre: the first tips' centre heights (mm); memo: {(side, height): PushSide} for one search."""
    side = {"left-fixed": "A", "right-fixed": "A_prime"}.get(part.geometry.drive)
    if side is None:
        return None
    h = d_A if side == "A" else ap_centre
    key = (side, round(h, 9))
    if key not in memo:
        scale, u = part.scale, part.units
        memo[key] = pushing.pushing_side(part.geometry, h, side, tip_radius=part.gripper.tip_radius,
                                         fmt=lambda x: f"{x / scale:.4g} {u}")
    return memo[key]


def _other_drives(part: Part, max_alternatives: int, per_side: int) -> list:
    """For a part with no design under drive "any" (every split of the closing speed): the drives that would
    give one, as reasons (the design itself is not returned: it holds only for a gripper with that drive)."""
    out = []
    for drive in ("symmetric", "left-fixed", "right-fixed"):
        other = dataclasses.replace(part, gripper=dataclasses.replace(part.gripper, drive=drive))
        d = design(other, max_alternatives=max_alternatives, per_side=per_side)
        if d.feasible:
            scale, u = part.scale, part.units
            out.append(
                f'drive: a gripper with drive = "{drive}" would give a design (dA = {d.best.d_A / scale:.4g} '
                f"{u}, dA' = {d.best.d_A_prime / scale:.4g} {u}); set [gripper] drive if yours closes that "
                "way"
            )
    return out


def _key(t: TipDesign) -> tuple:
    """What makes two designs the same: their four heights (mm, to 1 nm)."""
    return (round(t.d_A, 6), round(t.d_A_prime, 6), round(t.d_B, 6), round(t.d_B_prime, 6))


def a_prime_centre(part, cand) -> float:
    """Tip-centre height above the table (mm) of an A' candidate `cand` (an Analysis candidate: its d_A_prime
    in part units, `requested` when the user gave it): the paper's ε placement is for the contact, so a round
    tip's centre is lifted by r n_z of the A' edge at θ = 0 (`_centre_height`)."""
    return _centre_height(part, cand.d_A_prime * part.scale, cand.requested)


def _centre_height(part, h: float, requested: bool) -> float:
    """Tip-centre height (mm) of an A' height h (mm): a requested height is the centre; the paper's ε
    placement is for the contact, so its centre is lifted by r·n_z of the A' edge at θ = 0."""
    r = part.gripper.tip_radius
    if requested or r == 0:
        return h
    c0 = disc_contact(pose(part.geometry, [0.0]), h, 0.0, "left")
    return h + r * float(c0.normal[0, 1]) if c0.found[0] else h


def _disc_margin(g, thetas, dA, dAp, r, theta_d, delta_frac=0.02, frame=None):
    """Toppling height margin (mm) for round tips: how far dA may move up and down with the exact verdict
    still ok, capped at the probe span 0.1·L; by bisection to 1/256 of the span (0.04 % of the part's size),
    the two sides stepped together in one `toppling.verdict_ok_many` call per step."""
    L = g.size
    span = delta_frac * L * 5
    sgn = np.array([1.0, -1.0])                                                # up, down

    def ok_at(offsets):                                                        # (2,) offsets -> (2,) bool
        return toppling.verdict_ok_many(g, dA + sgn * offsets, dAp, theta_d, thetas=thetas, tip_radius=r,
                                        frame=frame)

    whole = ok_at(np.full(2, span))
    lo, hi = np.zeros(2), np.full(2, span)
    if not whole.all():
        for _ in range(8):
            mid = 0.5 * (lo + hi)
            ok = ok_at(mid)
            lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
    return float(np.where(whole, span, lo).min())


@dataclass(frozen=True, eq=False)
class _Fixturing:
    """The accessible fixturing placements of one (dA, dA') and their closure margins (`_fixturing`)."""

    contact_A: object
    contact_A_prime: object
    candidates_B: object
    candidates_B_prime: object
    index_B: np.ndarray            # (kB,) accessible B indices into candidates_B
    index_B_prime: np.ndarray      # (kB',) accessible B' indices into candidates_B_prime
    closure: np.ndarray            # (kB, kB') closure margins
    access_B: np.ndarray           # (kB, 1) access margins (mm)
    access_B_prime: np.ndarray     # (1, kB')
    L: float

    @property
    def pairs(self) -> bool:
        """Some accessible pair closes the grasp."""
        return bool((self.closure > MIN_CLOSURE).any())

    @cached_property
    def other_scores(self) -> np.ndarray:
        """(kB, kB') the score of each pair without the toppling margin; −inf where it does not close."""
        ones = np.ones_like(self.closure)
        score = np.minimum.reduce([self.access_B / self.L * ones, self.access_B_prime / self.L * ones,
                                   self.closure])
        return np.where((self.closure > MIN_CLOSURE) & (score > 0), score, -np.inf)

    @property
    def best_other(self) -> float:
        return float(self.other_scores.max()) if self.closure.size else -np.inf


def _usable(candidates, first_centre, apart) -> np.ndarray:
    """(k,) bool: the fixturing candidates (FixturingCandidates of one jaw) that are accessible, touch an edge
    (a vertex contact has no definite normal) and whose disc centre is more than `apart` (mm) from that jaw's
    first tip centre `first_centre` (2,) (the two discs must not overlap)."""
    far = np.linalg.norm(candidates.centre - first_centre, axis=1) > apart
    return candidates.accessible & (candidates.edge >= 0) & far


def _fixturing(part, traj, opening, tol, per_side, L, cache=None, min_score=None):
    """Accessible B, B' placements for one (dA, dA') and the closure margin of every pair; None if B or
    B' has no accessible placement.  cache: an optional dict {(side, first-tip height):
    FixturingCandidates} shared by the calls of one search.  min_score: only the placements whose access
    margin / L reaches it are paired (a pair's score is at most either margin / L, so the others cannot
    score that much; the branch and bound's cut)."""
    g, r, grip = part.geometry, traj.tip_radius, part.gripper
    th_d = just_before(traj.theta_d)
    pose_d = pose(g, [th_d])
    top = float(pose_d.heights.max())
    # a point tip: its nose
    z0 = grip.table_gap + max(r if r > 0 else nose_radius(grip), constants.tol.point_tip_lift_rel * L)
    heights = np.linspace(z0, top + r, per_side + 2)[1:-1]
    # a first touch the physics can resolve, not a numerical one
    gap = max(ACCESS_MIN_GAP, constants.tol.access_min_gap_rel * L)
    # the earlier poses' region certified to an eighth of that gap: it overshoots the poses
    # by < 1/4 of the gap a jaw's motion, so its fixturing candidates, depend on its own
    # first tip only: B' is the same for every dA
    found = []
    for side in ("right", "left"):
        key = (side, traj.tip_height(side))
        if cache is None or key not in cache:
            c = fixturing_candidates(traj, side, heights, tol, opening, tol=gap / 8, min_gap=gap)
            if cache is None:
                found.append(c)
                continue
            cache[key] = c
        found.append(cache[key])
    candidates_B, candidates_B_prime = found
    # the first tips at θd
    contact_A = disc_contact(pose_d, traj.d_A, r, "right")
    contact_A_prime = disc_contact(pose_d, traj.d_A_prime, r, "left")
    empty = np.zeros((0, 0))
    if not (contact_A.found[0] and contact_A_prime.found[0]):
        none = np.zeros(0, int)
        return _Fixturing(contact_A, contact_A_prime, candidates_B, candidates_B_prime, none, none,
                          empty, empty, empty, L)
    # B must not overlap A on its jaw (disc distance > 2r): both centres are fixed in the jaw frame
    A_centre = np.array([traj.a_x["right"], traj.d_A])
    A_prime_centre = np.array([traj.a_x["left"], traj.d_A_prime])
    # fixturing tips sit on an edge (a vertex contact has no definite normal), clear of the first tip's disc
    apart = 2 * r + constants.tol.part_snap_rel * L      # the two discs' centres at least this far apart (mm)
    usable_B = _usable(candidates_B, A_centre, apart)
    usable_B_prime = _usable(candidates_B_prime, A_prime_centre, apart)
    if not usable_B.any() or not usable_B_prime.any():
        return None
    access_all_B = access_margin(candidates_B.heights, usable_B, z0, top + r)
    access_all_B_prime = access_margin(candidates_B_prime.heights, usable_B_prime, z0, top + r)
    paired_B, paired_B_prime = usable_B, usable_B_prime
    if min_score is not None:
        paired_B = usable_B & (access_all_B / L >= min_score)
        paired_B_prime = usable_B_prime & (access_all_B_prime / L >= min_score)
    index_B, index_B_prime = np.flatnonzero(paired_B), np.flatnonzero(paired_B_prime)
    points = np.zeros((len(index_B), len(index_B_prime), 4, 2))
    normals = np.zeros_like(points)
    points[:, :, 0], normals[:, :, 0] = contact_A.point[0], contact_A.normal[0]
    points[:, :, 1], normals[:, :, 1] = contact_A_prime.point[0], contact_A_prime.normal[0]
    points[:, :, 2] = candidates_B.contact_rel[index_B][:, None]
    normals[:, :, 2] = candidates_B.normal[index_B][:, None]
    points[:, :, 3] = candidates_B_prime.contact_rel[index_B_prime][None, :]
    normals[:, :, 3] = candidates_B_prime.normal[index_B_prime][None, :]
    closure = closure_margin(contact_wrenches(points, normals, L))
    access_B = access_all_B[index_B][:, None]
    access_B_prime = access_all_B_prime[index_B_prime][None, :]
    return _Fixturing(contact_A, contact_A_prime, candidates_B, candidates_B_prime, index_B, index_B_prime,
                      closure, access_B, access_B_prime, L)


def _designs(fx: _Fixturing, traj, state, topple_margin, verdict, L, min_contact_z=None) -> list:
    """The up to 5 best-scored designs of one (dA, dA') (score: the module docstring).  min_contact_z (mm):
    for point tips, designs with a contact lower than this are skipped (table_gap + 2 nose radii: the nose
    tangent at the contact then stays above the table gap whatever the contact normal)."""
    r = traj.tip_radius
    contact_A, contact_A_prime, closure = fx.contact_A, fx.contact_A_prime, fx.closure
    candidates_B, candidates_B_prime = fx.candidates_B, fx.candidates_B_prime
    index_B, index_B_prime = fx.index_B, fx.index_B_prime
    A_centre = np.array([traj.a_x["right"], traj.d_A])
    A_prime_centre = np.array([traj.a_x["left"], traj.d_A_prime])
    clearance_B = candidates_B.clearance[index_B][:, None]
    clearance_B_prime = candidates_B_prime.clearance[index_B_prime][None, :]
    score = np.minimum(topple_margin / L, fx.other_scores)
    score = np.where(score > 0, score, -np.inf)
    order = np.lexsort((-closure.ravel(), -np.round(score, 9).ravel()))[:5]
    out = []
    verdict_margins = verdict.margins     # the toppling verdict's rolling, jamming and closing margins
    for flat in order:
        i, j = np.unravel_index(flat, score.shape)
        if not np.isfinite(score[i, j]):
            break
        b, b_prime = index_B[i], index_B_prime[j]
        centres = {"A": A_centre, "B": candidates_B.centre[b], "A_prime": A_prime_centre,
                   "B_prime": candidates_B_prime.centre[b_prime]}
        contacts = {
            "A": {
                "point": contact_A.point[0],
                "normal": contact_A.normal[0],
                "edge": int(contact_A.edge[0]),
                "vertex": int(contact_A.vertex[0]),
            },
            "A_prime": {
                "point": contact_A_prime.point[0],
                "normal": contact_A_prime.normal[0],
                "edge": int(contact_A_prime.edge[0]),
                "vertex": int(contact_A_prime.vertex[0]),
            },
            "B": {
                "point": candidates_B.contact_rel[b],
                "normal": candidates_B.normal[b],
                "edge": int(candidates_B.edge[b]),
                "vertex": int(candidates_B.vertex[b]),
            },
            "B_prime": {
                "point": candidates_B_prime.contact_rel[b_prime],
                "normal": candidates_B_prime.normal[b_prime],
                "edge": int(candidates_B_prime.edge[b_prime]),
                "vertex": int(candidates_B_prime.vertex[b_prime]),
            },
        }
        if min_contact_z is not None and min(float(c["point"][1]) for c in contacts.values()) < min_contact_z:
            continue
        margins = {"toppling": topple_margin, "rolling": verdict_margins.get("rolling"),
                   "jamming": verdict_margins.get("jamming"), "closing": verdict_margins.get("closing"),
                   "accessibility": float(min(fx.access_B[i, 0], fx.access_B_prime[0, j])),
                   "early_touch_clearance": float(min(clearance_B[i, 0], clearance_B_prime[0, j])),
                   "form_closure": float(closure[i, j])}
        out.append(
            TipDesign(
                d_A=traj.d_A,
                d_A_prime=traj.d_A_prime,
                d_B=float(candidates_B.heights[b]),
                d_B_prime=float(candidates_B_prime.heights[b_prime]),
                x_AB=float(candidates_B.centre[b, 0] - A_centre[0]),
                x_ApBp=float(candidates_B_prime.centre[b_prime, 0] - A_prime_centre[0]),
                tip_radius=r,
                centres=centres,
                contacts=contacts,
                edges_A=_edge_sequence(state.edge_A),
                edges_A_prime=_edge_sequence(state.edge_A_prime),
                margins=margins,
                score=float(score[i, j]),
                traj=traj,
            )
        )
    return out


#: candidates whose dA' differ by less than this fraction of the part's size, failing alike, are reported once
DUPLICATE_HEIGHT = 0.005


def _furthest_height(part, analysis, cand, n: int = 13):
    """(h, verdict, higher): of n toppling-tip heights (mm) between 3 % and 97 % of the resting
    part's top, the one whose verdict (point tips, constrained toppling of Section 4.3) fails at the
    largest angle (or the first that holds), and (h, verdict) of the next height tried above it
    (None when there is none or h holds)."""
    scale, u, g = part.scale, part.units, part.geometry
    top0 = float(np.nanmax(cand.graph.V[0]))
    hs = np.linspace(0.03, 0.97, n) * top0
    thetas = toppling.theta_grid(g, analysis.theta_d)
    frame = toppling.pose_frame(g, thetas)
    # how many samples each height survives (the state alone: cheaper than a verdict with its advice)
    reach = [int(np.argmin(ok)) if not ok.all() else len(thetas) for ok in
             (toppling.evaluate(g, thetas, float(h), cand.d_A_prime * scale, frame=frame).ok for h in hs)]
    k = int(np.argmax(reach))

    def verdict_at(h):
        return float(h), toppling.verdict(g, float(h), cand.d_A_prime * scale, analysis.theta_d,
                                          thetas=thetas, frame=frame, fmt=lambda x: f"{x / scale:.4g} {u}")
    best = verdict_at(hs[k])
    if best[1].ok:
        return best + (None,)
    return best + (verdict_at(hs[k + 1]) if k + 1 < len(hs) else None,)


def _explain(part, analysis, any_topple, access_fail, closure_fail) -> list:
    """Reasons a user can act on, for a part with no design."""
    scale, u = part.scale, part.units
    g = part.geometry
    out = []
    if not any(c.feasible_d_A for c in analysis.candidates) or not any_topple:
        r = part.gripper.tip_radius
        said = []                                       # (dA', criterion) of the lines so far
        some_topple, reach, advice = False, 0.0, ""
        for cand in analysis.candidates:
            h, v, higher = _furthest_height(part, analysis, cand)
            if any(
                c == v.criterion and abs(d - cand.d_A_prime) <= DUPLICATE_HEIGHT * g.size / scale
                for d, c in said
            ):
                continue                                # a near-duplicate candidate: the line above says it
            said.append((cand.d_A_prime, v.criterion))
            if v.ok:                                    # point tips at h topple the part
                some_topple = True
                if r > 0:
                    out.append(
                        f"with dA' = {cand.d_A_prime:.4g} {u}: point tips would topple the part, but not "
                        f"tips of radius {r / scale:.4g} {u}; try a smaller tip_radius"
                    )
            else:
                how = (
                    f"every one of the heights tried fails at the start, e.g. dA = {h / scale:.4g} {u}"
                    if v.angle_deg < 0.05
                    else f"of the heights tried, dA = {h / scale:.4g} {u} gets furthest (to "
                    f"{v.angle_deg:.1f}°) and fails"
                )
                up = (
                    ""
                    if higher is None or "raise A" not in v.message
                    else f" (the next height tried, dA = {higher[0] / scale:.4g} {u}, fails by "
                    f"{higher[1].criterion} at {higher[1].angle_deg:.1f}°)"
                )
                reach = max(reach, v.angle_deg)
                advice += v.message
                out.append(
                    f"{v.criterion}: with dA' = {cand.d_A_prime:.4g} {u} (on e{cand.edge}) no toppling "
                    f"height works; {how}: {v.message}{up}"
                )
        if not some_topple:
            # only the changes the failures above were tested to help (toppling.helpful_changes)
            hints = ([f"a target angle below {reach:.1f}°"] if reach > 0.05 else []) + \
                    (["a lower A' (epsilon)"] if g.epsilon > 0 and "lower A'" in advice else []) + \
                    (["lower tip friction (mu_tip)"] if "reduce mu_tip" in advice else [])
            head = "no toppling-tip height rolls the part to the target for any constraining-tip height"
            out.append(
                f"{head}: try " + (", ".join(hints[:-1]) + " or " + hints[-1] if len(hints) > 1 else hints[0])
                if hints
                else f"{head}, nor off its resting edge (see `jawgen plot-graph PART -o graph.png`)"
            )
        return out
    if access_fail:
        dA, dAp = access_fail[0]
        out.append(
            f"accessibility: for every feasible toppling design (e.g. dA = {dA / scale:.4g} {u}, dA' = "
            f"{dAp / scale:.4g} {u}) no fixturing height on one side of the final pose stays clear of the "
            f"part's earlier poses (B or B' would touch before the target); try a target closer to a "
            f"landing, or a smaller tip_radius / angle tolerance"
        )
    if closure_fail:
        out.append(
            f"form closure: {closure_fail} feasible toppling design(s) had accessible B and B' but no pair "
            f"closes the grasp with A and A' without friction; try another target angle"
        )
    return out


def check_design(part: Part, d_A: float, d_A_prime: float, d_B: float, d_B_prime: float) -> dict:
    """Check a given four-tip design (tip-centre heights in part units) phase by phase:
    toppling verdict, whether B and B' are accessible (touch the final pose and no earlier
    one), and the closure margin.  Returns a dict with `ok`, and `toppling`, `B`, `B_prime`,
    `closure` entries each with `ok` and a `message`."""
    g, scale, u = part.geometry, part.scale, part.units
    grip = part.gripper
    r = grip.tip_radius
    theta_d = analyze(part).theta_d
    v = toppling.verdict(
        g, d_A * scale, d_A_prime * scale, theta_d, tip_radius=r, fmt=lambda x: f"{x / scale:.4g} {u}"
    )
    out = {"toppling": {"ok": v.ok, "criterion": v.criterion, "angle_deg": v.angle_deg, "message": v.message}}
    traj = trajectory(g, theta_d, d_A * scale, d_A_prime * scale, r)
    opening = jaw_opening(part)
    contacts = {}
    for name, side, h in (("B", "right", d_B), ("B_prime", "left", d_B_prime)):
        c = fixturing_candidates(traj, side, [h * scale], grip.angle_tol, opening)
        ok = bool(c.accessible[0])
        if not c.found[0]:
            msg = f"{name} at {h:.4g} {u} does not touch the part at the target angle"
        elif ok:
            msg = f"{name} at {h:.4g} {u} touches e{int(c.edge[0]) + 1} at the target and no earlier pose"
        else:
            msg = (
                f"{name} at {h:.4g} {u} is not accessible: it would touch the part "
                f"{-c.clearance[0] / scale:.3g} {u} deep before θd − {np.degrees(grip.angle_tol):.2g}°"
            )
        out[name] = {"ok": ok, "clearance": float(c.clearance[0] / scale), "message": msg}
        contacts[name] = (c.contact_rel[0], c.normal[0], c.found[0])
    pose_d = pose(g, [just_before(theta_d)])
    cA = disc_contact(pose_d, d_A * scale, r, "right")
    cAp = disc_contact(pose_d, d_A_prime * scale, r, "left")
    if cA.found[0] and cAp.found[0] and contacts["B"][2] and contacts["B_prime"][2]:
        P = np.stack([cA.point[0], cAp.point[0], contacts["B"][0], contacts["B_prime"][0]])
        N = np.stack([cA.normal[0], cAp.normal[0], contacts["B"][1], contacts["B_prime"][1]])
        q = float(closure_margin(contact_wrenches(P, N, g.size)))
        out["closure"] = {"ok": q > 0, "margin": q, "message": f"closure margin {q:.4g}"}
    else:
        out["closure"] = {"ok": False, "margin": None, "message": "a tip does not touch the part at θd"}
    out["ok"] = all(out[k]["ok"] for k in ("toppling", "B", "B_prime", "closure"))
    return out


def design_from_tips(part: Part, tips: dict) -> Design:
    """A Design holding exactly the given tips (design.json "tips", part units), for
    re-checking written output."""
    g, scale = part.geometry, part.scale
    r = part.gripper.tip_radius
    analysis = analyze(part)
    theta_d = analysis.theta_d
    sign = -1.0 if g.mirrored else 1.0
    traj = trajectory(g, theta_d, tips["d_A"] * scale, tips["d_A_prime"] * scale, r)
    pose_d = pose(g, [just_before(theta_d)])
    centres, contacts = {}, {}
    for name, side, h, base, off in (
        ("A", "right", tips["d_A"], None, 0.0),
        ("A_prime", "left", tips["d_A_prime"], None, 0.0),
        ("B", "right", tips["d_B"], "A", tips["x_AB"]),
        ("B_prime", "left", tips["d_B_prime"], "A_prime", tips["x_A_prime_B_prime"]),
    ):
        c = disc_contact(pose_d, h * scale, r, side)
        if not c.found[0]:
            raise InfeasibleGeometry(f"tip {name} at {h} {part.units} does not touch the part at the target "
                                     "angle")
        x = traj.a_x[side] if base is None else centres[base][0] + sign * off * scale
        centres[name] = np.array([x, h * scale])
        contacts[name] = {"point": c.point[0], "normal": c.normal[0], "edge": int(c.edge[0]),
                          "vertex": int(c.vertex[0])}
    state = toppling.evaluate(g, toppling.theta_grid(g, theta_d), traj.d_A, traj.d_A_prime, tip_radius=r)
    t = TipDesign(
        traj.d_A,
        traj.d_A_prime,
        tips["d_B"] * scale,
        tips["d_B_prime"] * scale,
        sign * tips["x_AB"] * scale,
        sign * tips["x_A_prime_B_prime"] * scale,
        r,
        centres,
        contacts,
        _edge_sequence(state.edge_A),
        _edge_sequence(state.edge_A_prime),
        {},
        0.0,
        traj,
    )
    return Design(part, analysis, t, (), ())
