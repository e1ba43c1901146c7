"""Designs under uncertainty (jawgen issue 8.1): the robust toppling verdict, robust form closure and the
design.json report, checked against an independent brute-force LP over contact-force magnitudes
(scipy.optimize.linprog through tests/oracle.py's `max_min_share`, with a friction coefficient per contact) —
never against jawgen itself.

What is checked:
* the lemma behind the corner theorem: at a fixed θ the LP-feasible set of each of µ_table, µ_A, µ_A' and the
  COM offset g is ONE interval (no holes), on random parts; and it is not monotone: either end of a range can
  fail;
* end to end: where robust_verdict says "robust, certified", the LP rolls the part at random INTERIOR friction
  values, random COMs in the disc and random θ; where it names a failing corner, the LP fails there too;
* the lever near the edge of its feasible band: robust at the nominal µ, reported not robust once the µ_tip
  range is widened, at the range's end the LP confirms; the same for the COM disc;
* the lever with ±20 % friction ranges and the paper's ε = 0.1 cm: the search's design and a robust one;
* perturbed outlines are congruent to the moved vertices; robust_closure agrees with an independent closure
  LP;
* settling targets use the sampled grid (not certified) and agree with the LP oracle at its samples.
"""
import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

import jawgen
from jawgen.mechanics import radius, robust, toppling
from jawgen.mechanics.rolling import contact_statics
from jawgen.part import Part, part_from_dict

try:
    from . import oracle
    from .conftest import PARTS
    from .strategies import convex_parts, sample_poses
except ImportError:  # pragma: no cover
    import oracle
    from conftest import PARTS
    from strategies import convex_parts, sample_poses


# ---- the LP: the driven mode with a friction coefficient per contact ---------------------------------------

def lp_rolls(vertices, com, mu_b, mu_A, mu_P, theta, dA, dAp):
    """Driven-mode force consistency by LP (point tips at heights dA, dA'), friction per contact; None if a
    tip misses the part or a contact is too close to a vertex / to C's vertical for the slip rule to be
    decided."""
    p = oracle.pose(vertices, com, theta)
    L = p.size
    cA, cP = oracle.boundary_contact(p, dA, "right"), oracle.boundary_contact(p, dAp, "left")
    if cA is None or cP is None or min(cA.vertex_gap, cP.vertex_gap) < 1e-6 * L:
        return None
    if abs(cA.point[0]) < 1e-6 * L or abs(cP.point[0]) < 1e-6 * L:
        return None
    aA, aP, ab = math.atan(mu_A), math.atan(mu_P), math.atan(mu_b)
    # A's friction: ccw edge right of C, cw left of C (slip rule)
    sa = 1.0 if cA.point[0] > 0 else -1.0
    sp = 1.0 if cP.point[0] < 0 else -1.0          # A': ccw edge left of C, cw right of C
    ang = lambda a: np.array([math.cos(a), math.sin(a)])
    cols = [oracle._column(ang(cA.phi + math.pi / 2 + sa * aA), cA.point, L),
            oracle._column(ang(cP.phi + math.pi / 2 + sp * aP), cP.point, L),
            oracle._column(np.array([-math.sin(ab), math.cos(ab)]), np.zeros(2), L),
            oracle._column(np.array([0.0, -1.0]), p.com, L)]
    share, _ = oracle.max_min_share(np.column_stack(cols), [0, 3])
    return share > oracle.STRICT_TOL


def g_shift(theta, s):
    """Body-frame COM offset that moves g = x_COM − x_C by s at angle θ (the current pose is the body turned
    by θ)."""
    return s * np.array([math.cos(theta), -math.sin(theta)])


def _runs(flags):
    """Number of maximal runs of True in a sequence."""
    f = np.asarray(flags, bool)
    return int(np.sum(f[1:] & ~f[:-1]) + f[0]) if f.size else 0


# ---- the corner theorem's lemma, by LP ---------------------------------------------------------------------

@pytest.mark.slow
def test_feasible_friction_and_com_sets_are_intervals():
    """On random parts in the rolling phase, sweep each of µ_table, µ_A, µ_A' (0 … 1.2) and the COM offset g
    (±0.3 L) with the others fixed: the LP-feasible values form ONE interval every time (the ratio argument of
    docs/robustness.md, the lemma of the corner theorem).  The sweeps must cut some intervals (non-trivial
    samples)."""
    stats = {"samples": 0, "nontrivial": 0, "cut_low": {}, "cut_high": {}}
    axes = ("mu_b", "mu_A", "mu_P", "g")

    # 30 examples: derandomized Hypothesis still draws on constants from the modules loaded so far, so the
    # examples depend on which tests ran before; 15 gave 10-24 non-trivial samples, 30 keeps the threshold met
    # in any order
    @settings(max_examples=30, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
    @given(part=convex_parts(max_vertices=9), seed=st.integers(0, 2**31 - 1))
    def check(part, seed):
        rng = np.random.default_rng(seed)
        for _phase, th, dA, dAp in sample_poses(part, rng, 2, 0):
            base = dict(mu_b=part.mu_table, mu_A=part.mu_tip, mu_P=part.mu_tip)
            if (
                lp_rolls(part.vertices, part.com, part.mu_table, part.mu_tip, part.mu_tip, th, dA, dAp)
                is None
            ):
                continue
            stats["samples"] += 1
            for ax in axes:
                vals = np.linspace(0.0, 1.2, 25) if ax != "g" else np.linspace(-0.3, 0.3, 25) * part.size
                flags = []
                for v in vals:
                    kw = dict(base)
                    com = part.com
                    if ax == "g":
                        com = part.com + g_shift(th, v)
                    else:
                        kw[ax] = v
                    r = lp_rolls(part.vertices, com, kw["mu_b"], kw["mu_A"], kw["mu_P"], th, dA, dAp)
                    flags.append(bool(r))
                assert _runs(flags) <= 1, (ax, part.as_dict(), th, dA, dAp, flags)
                if 0 < sum(flags) < len(flags):
                    stats["nontrivial"] += 1
                    for end, key in ((0, "cut_low"), (-1, "cut_high")):
                        if not flags[end]:
                            stats[key][ax] = stats[key].get(ax, 0) + 1

    check()
    print(stats)
    assert stats["samples"] >= 20 and stats["nontrivial"] >= 15
    assert len(stats["cut_high"]) >= 3


#: LP witnesses found by seeded searches (docs/robustness.md): rolling feasible only at the HIGH end of the
#: friction range, so the low end is the one that fails — the opposite of the usual case.
WITNESSES = {
    # an obtuse triangle leaning left; A low on e2, A' on the long left edge: needs µ_table >= ~1.2
    "mu_table": dict(
        vertices=[[0.0, 0.0], [58.0232, 0.0], [-29.9591, 17.7634]],
        mu=0.0846,
        theta=0.8216049432072693,
        dA=5.129913826851114,
        dAp=6.905848816977371,
        low=0.3,
        high=1.5,
    ),
    # a long obtuse triangle: with one µ for both tips, rolling needs µ_tip >= ~0.2
    "mu_tip": dict(
        vertices=[[0.0, 0.0], [153.888144, 0.0], [-16.240075, 50.8922]],
        com=[54.821885, 14.722452],
        mu=0.5281184469242043,
        theta=0.6717916371110625,
        dA=69.08177605890816,
        dAp=36.60670985986313,
        low=0.1,
        high=0.6,
    ),
}


@pytest.mark.parametrize("axis", sorted(WITNESSES))
def test_rolling_is_not_monotone_in_friction(axis):
    """Usually more friction makes rolling harder (the LP sweeps cut the feasible interval at its high end),
    but not
    always: at these samples the LOW end of the range fails and the high end passes.  So neither end may be
    skipped; jawgen's driven-mode test (toppling.evaluate) agrees with the LP at both ends."""
    w = WITNESSES[axis]
    V = np.array(w["vertices"])
    com = np.array(w.get("com", V.sum(0) / 3))
    for mu, want in ((w["low"], False), (w["high"], True)):
        mb, mt = (mu, w["mu"]) if axis == "mu_table" else (w["mu"], mu)
        assert lp_rolls(V, com, mb, mt, mt, w["theta"], w["dA"], w["dAp"]) is want
        geom = Part(outline=V.tolist(), com=com.tolist(), mu_table=mb, mu_tip=mt, target_angle=1.0,
                    units="mm").geometry
        st_ = toppling.evaluate(geom, [w["theta"]], w["dA"], w["dAp"])
        assert bool(st_.rolls[0]) is want


# ---- statics: the generalisation reduces to the toppling verdict's -----------------------------------------

def test_statics_reduce_to_contact_statics(lever):
    g = lever.geometry
    td = radius.resolve_target(g)
    th = toppling.theta_grid(g, td)
    for dA, dAp in ((20.0, 8.7), (6.0, 8.7), (30.0, 20.0)):
        st_ = toppling.evaluate(g, th, dA, dAp)
        ok = st_.found_A & st_.found_A_prime
        args = (st_.point_A[ok], st_.normal_A[ok], st_.point_A_prime[ok], st_.normal_A_prime[ok])
        a_t, a_b = math.atan(g.mu_tip), math.atan(g.mu_table)
        rolls, holds, jam = contact_statics(
            *args, np.stack([st_.g[ok], 0 * st_.g[ok]], -1), a_t, a_b, 1e-9 * g.size
        )
        s = robust.statics(*args, st_.g[ok], a_b, a_t, a_t, 1e-9 * g.size)
        assert np.array_equal(s["rolls"], rolls) and np.array_equal(s["holds"], holds)
        assert np.array_equal(s["jam_possible"], jam)
        assert np.array_equal(s["rolls"], st_.rolls[ok])


# ---- end to end: corners decide the whole box (LP at interior points) --------------------------------------

def _check_box_by_lp(geom, dA, dAp, td, rv, rng, n=40):
    """robust (certified) ⟹ the LP rolls at random interior points of the box × COM disc × θ; a failing corner
    ⟹ the LP fails at that corner, θ and COM.  Returns the number of LP points that were decided."""
    (b0, b1), (t0, t1), rc = geom.mu_table_range, geom.mu_tip_range, geom.com_uncertainty
    thetas = toppling.theta_grid(geom, td)
    decided = 0
    if rv.robust:
        # where some COM of the disc is not in the rolling phase the verdict samples (not certified): skip
        # those θ
        exact = thetas[radius.com_offset(geom, thetas) - rc > 0]
        assert rv.certified or len(exact) < len(thetas)
        for _ in range(n if len(exact) else 0):
            th = float(rng.choice(exact))
            rho, beta = rc * math.sqrt(rng.uniform()), rng.uniform(0, 2 * math.pi)
            com = geom.com + rho * np.array([math.cos(beta), math.sin(beta)])
            r = lp_rolls(
                geom.vertices, com, rng.uniform(b0, b1), rng.uniform(t0, t1), rng.uniform(t0, t1), th, dA, dAp
            )
            if r is not None:
                decided += 1
                assert r, (th, com)
    else:
        for f in rv.failures:
            if f.criterion != "rolling":
                continue
            th = math.radians(f.angle_deg)
            s = f.sample
            com = geom.com + g_shift(th, s.com_shift)
            r = lp_rolls(geom.vertices, com, s.mu_table, s.mu_A, s.mu_A_prime, th, dA, dAp)
            if r is not None:
                decided += 1
                assert not r, f.message
    return decided


def test_robust_verdict_corners_cover_the_box_on_the_lever(lever):
    """Independent tip friction (the 8-corner box), µ ranges ±30 %, COM disc 1.5 mm, point tips, dA across the
    band for dA' = 8.7 mm: both robust and non-robust heights occur, and every verdict is confirmed by the
    LP."""
    base = lever.geometry
    td = radius.resolve_target(base)
    g = dataclasses.replace(
        base,
        mu_table_range=(0.176 * 0.7, 0.176 * 1.3),
        mu_tip_range=(0.087 * 0.7, 0.087 * 1.3),
        com_uncertainty=1.5,
        epsilon=0.0,
    )
    rng = np.random.default_rng(1)
    seen = {True: 0, False: 0}
    decided = 0
    for dA in (5.8, 6.5, 8.0, 14.0, 21.5):
        if not toppling.verdict(base, dA, 8.7, td).ok:
            continue
        rv = robust.robust_verdict(g, dA, 8.7, td, 0.0, tip_friction="independent")
        seen[rv.robust] += 1
        assert rv.checked["mu_corners"] == 8 and rv.checked["com_samples"] == 2
        decided += _check_box_by_lp(g, dA, 8.7, td, rv, rng)
    print(seen, decided)
    assert seen[True] > 0 and seen[False] > 0 and decided >= 60


@pytest.mark.slow
def test_robust_verdict_corners_cover_the_box_on_random_parts():
    """The same on random parts with a target inside the rolling phase (0.6 θt) and a feasible (dA, dA') from
    the toppling graph."""
    counts = {"designs": 0, "decided": 0}

    # 80 examples: how many random parts have a usable band varies with the Hypothesis version (25 examples
    # gave 13 designs on 6.155, 4 on 6.173)
    @settings(max_examples=80, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
    @given(part=convex_parts(max_vertices=8), spread=st.floats(0.05, 0.4), seed=st.integers(0, 2**31 - 1))
    def check(part, spread, seed):
        geom = Part(outline=part.vertices.tolist(), com=part.com.tolist(),
                    mu_table=[part.mu_table * (1 - spread), part.mu_table * (1 + spread)],
                    mu_tip=[part.mu_tip * (1 - spread), part.mu_tip * (1 + spread)], target_angle=1.0,
                    com_uncertainty=0.01 * part.size, units="mm").geometry
        td = 0.6 * radius.toppling_range(geom).theta_t
        for dAp, _ in toppling.candidate_heights(geom)[:2]:
            G = toppling.toppling_graph(geom, dAp, td)
            for lo, hi in G.feasible:
                if not np.isfinite(hi) or hi - lo < 1e-3 * geom.size:
                    continue
                dA = lo + 0.2 * (hi - lo)
                rv = robust.robust_verdict(geom, dA, dAp, td, 0.0, tip_friction="independent")
                counts["designs"] += 1
                counts["robust"] = counts.get("robust", 0) + rv.robust
                counts["decided"] += _check_box_by_lp(
                    geom, dA, dAp, td, rv, np.random.default_rng(seed), n=15
                )
                return

    check()
    print(counts)
    assert counts["designs"] >= 5 and counts["decided"] >= 40
    assert 0 < counts["robust"] < counts["designs"]


# ---- the lever at the edge of its band ---------------------------------------------------------------------

def test_lever_near_band_edge_fails_at_the_end_of_a_widened_range(lever):
    """dA 0.3 mm above the lower end of the lever's feasible band (dA' = 8.7 mm, point tips) holds at the
    nominal µ; with µ_tip in [0.5, 1.5] × nominal it is reported not robust, failing at the HIGH end (rolling,
    late on e1), and the LP confirms: at that corner and θ the driven mode is infeasible, at the nominal µ
    feasible."""
    g0 = lever.geometry
    td = radius.resolve_target(g0)
    lo, hi = toppling.toppling_graph(g0, 8.7, td).feasible[0]
    dA = lo + 0.3
    assert toppling.verdict(g0, dA, 8.7, td).ok
    g = dataclasses.replace(g0, mu_tip_range=(0.087 * 0.5, 0.087 * 1.5), epsilon=0.0)
    rv = robust.robust_verdict(g, dA, 8.7, td, 0.0)
    assert rv.nominal.ok and not rv.robust and rv.certified
    f = rv.first_failure
    assert f.criterion == "rolling" and f.sample.mu_A == pytest.approx(0.087 * 1.5) == f.sample.mu_A_prime
    assert "high" in f.message and rv.worst_margins["rolling"] < 0
    th = math.radians(f.angle_deg)
    assert lp_rolls(g.vertices, g.com, f.sample.mu_table, f.sample.mu_A, f.sample.mu_A, th, dA, 8.7) is False
    assert lp_rolls(g.vertices, g.com, g.mu_table, g.mu_tip, g.mu_tip, th, dA, 8.7) is True
    # the narrow (nominal) range is robust, and so is a height well inside the band with the wide range
    assert robust.robust_verdict(dataclasses.replace(g, mu_tip_range=(0.087, 0.087)), dA, 8.7, td, 0.0).robust
    assert robust.robust_verdict(g, 0.5 * (lo + hi), 8.7, td, 0.0).robust


def test_lever_com_disc_is_checked_exactly_per_theta(lever):
    """The same height with a 2 mm COM disc: the failure is a COM shifted along +X at the failing θ; moving
    the body COM by 2 mm in the direction that shifts g by +2 mm at that θ makes the LP fail there."""
    g0 = lever.geometry
    td = radius.resolve_target(g0)
    lo, _ = toppling.toppling_graph(g0, 8.7, td).feasible[0]
    dA = lo + 0.3
    g = dataclasses.replace(g0, com_uncertainty=2.0, epsilon=0.0)
    rv = robust.robust_verdict(g, dA, 8.7, td, 0.0)
    assert not rv.robust and rv.checked["com_samples"] == 2
    f = rv.first_failure
    assert f.criterion == "rolling" and f.sample.com_shift == pytest.approx(2.0)
    th = math.radians(f.angle_deg)
    assert (
        lp_rolls(g.vertices, g.com + g_shift(th, 2.0), g.mu_table, g.mu_tip, g.mu_tip, th, dA, 8.7) is False
    )
    assert lp_rolls(g.vertices, g.com, g.mu_table, g.mu_tip, g.mu_tip, th, dA, 8.7) is True
    assert robust.robust_verdict(dataclasses.replace(g, com_uncertainty=0.2), dA, 8.7, td, 0.0).robust


# ---- the lever with ±20 % friction and the paper's ε -------------------------------------------------------

def _lever20():
    import tomllib

    data = tomllib.loads((PARTS / "videotape-lever.toml").read_text())
    data["mu_table"] = [0.176 * 0.8, 0.176 * 1.2]
    data["mu_tip"] = [0.087 * 0.8, 0.087 * 1.2]
    return part_from_dict(data, name="videotape-lever-20")


@pytest.mark.slow
def test_lever_with_20_percent_friction_ranges():
    """µ ±20 % and ε = 0.1 cm.  A' ε above v6 (tip centre dA' = 0.93 cm, the paper's placement; the search's
    best ties with it on score and may pick either): robust to the friction ranges alone, but a vertex moved
    by ε (v6 up / e5 tilted) makes the pivot slip or rolling fail at 0° — the report says so.  Pinning dA' =
    1.1 cm (2ε above v6) gives a design that is robust to all of it."""
    import json

    part = _lever20()
    des = jawgen.design(part, d_A_prime=0.93)
    best = des.best
    sc = part.scale
    friction_only = robust.robust_verdict(
        part, best.d_A / sc, best.d_A_prime / sc, tip_radius=best.tip_radius / sc, epsilon=0.0
    )
    assert friction_only.robust and friction_only.certified
    rep = robust.robustness_report(part, des)
    json.dumps(rep, allow_nan=False)
    assert rep["checked"]["mu_corners"] == 8 and rep["checked"]["vertex_samples"] == 4 * 6 + 2 + 24
    assert not rep["robust"] and rep["failures"]
    crits = {f["criterion"] for f in rep["failures"]}
    assert crits <= {"pivot_slip", "rolling"} and all(
        f["sample"]["vertices"] != "nominal" for f in rep["failures"]
    )
    assert "not robust" in rep["message"] and "vertices" in rep["failures"][0]["message"]
    assert rep["pushing"]["all_offsets"] and rep["liftoff"]["ok"] and rep["closure"]["robust"]

    des2 = jawgen.design(part, d_A_prime=1.1)
    rep2 = robust.robustness_report(part, des2)
    assert rep2["robust"] and rep2["certified"], rep2["message"]
    assert rep2["worst_margins"]["rolling"] > 0 and rep2["worst_margins"]["form_closure"] > 0
    assert rep2["worst_samples"]["rolling"]["mu_table"] == pytest.approx(0.176 * 0.8)   # low µ_table …
    assert rep2["worst_samples"]["rolling"]["mu_A"] == pytest.approx(0.087 * 1.2)  # … and high µ_tip
    print(
        des2.best.d_A / sc, des2.best.d_A_prime / sc, rep2["worst_margins"], rep2["pushing"]["offset_range"]
    )


# ---- perturbed outlines and robust closure -----------------------------------------------------------------

def test_perturbed_geometry_is_the_moved_outline_resting_on_e1(lever):
    g = lever.geometry
    moves = robust.vertex_perturbations(g, g.epsilon, n_random=5, seed=3)
    assert len(moves) == 4 * g.n + 2 + 5
    assert all(np.all(np.linalg.norm(d, axis=1) <= g.epsilon * (1 + 1e-12)) for _, d in moves)
    assert [lab for lab, _ in moves] == [lab for lab, _ in robust.vertex_perturbations(g, g.epsilon, 5, 3)]
    for _, d in moves:
        G = robust.perturbed_geometry(g, d)
        moved = g.vertices + d
        dist = lambda P: np.linalg.norm(P[:, None] - P[None], axis=-1)
        assert np.allclose(dist(G.vertices), dist(moved), atol=1e-9)
        assert np.allclose(np.linalg.norm(G.vertices - G.com, axis=1), np.linalg.norm(moved - g.com, axis=1))
        assert (
            G.vertices[0].tolist() == [0.0, 0.0] and G.vertices[1, 1] == 0.0 and G.vertices[:, 1].min() >= 0
        )
    bad = np.zeros_like(g.vertices)
    bad[1] = [-30.0, 0.0]                      # v2 pulled left of the COM: not stable on e1
    with pytest.raises(ValueError):
        robust.perturbed_geometry(g, bad)


def _closure_lp(points, normals):
    """Independent frictionless form closure: λ_i >= 1 with Σ λ_i w_i = 0 and the wrenches spanning R³."""
    f = -np.asarray(normals)
    m = points[:, 0] * f[:, 1] - points[:, 1] * f[:, 0]
    W = np.column_stack([f, m]).T
    if np.linalg.matrix_rank(W, tol=1e-9) < 3:
        return False
    res = linprog(np.zeros(4), A_eq=W, b_eq=np.zeros(3), bounds=[(1, None)] * 4, method="highs")
    return res.status == 0


def test_robust_closure_agrees_with_an_independent_lp(lever):
    """Point tips on the lever at θd = 37° (A 14, A' 11, B 26, B' 46 mm: in closure, margin 0.045): on every
    perturbed outline (ε = 0.5 mm, then 2 mm) the closure decision equals the LP's on contacts found by the
    oracle's geometry; the larger ε breaks closure on some outlines (B' near the top vertex moves to the next
    edge) and the verdict says which."""
    g0 = lever.geometry
    td = radius.resolve_target(g0)
    heights = (14.0, 11.0, 26.0, 46.0)
    for eps, expect_robust in ((0.5, True), (2.0, False)):
        rc = robust.robust_closure(g0, *heights, td, 0.0, epsilon=eps, n_random=12, seed=2)
        assert rc.checked == 4 * g0.n + 2 + 12
        failing = {lab for lab, _ in rc.failures}
        for lab, d in robust.vertex_perturbations(g0, eps, 12, 2):
            G = robust.perturbed_geometry(g0, d)
            p = oracle.pose(G.vertices, G.com, td * (1 - 1e-12))
            cs = [
                oracle.boundary_contact(p, h, s)
                for h, s in zip(heights, ("right", "left", "right", "left"), strict=True)
            ]
            if any(c is None or c.vertex_gap < 1e-6 for c in cs):
                continue
            pts = np.array([c.point for c in cs])
            nrm = np.array([[math.sin(c.phi), -math.cos(c.phi)] for c in cs])
            assert _closure_lp(pts, nrm) == (lab not in failing), (eps, lab)
        assert rc.robust == expect_robust, rc.message
        assert rc.nominal_margin > 0


# ---- settling: sampled, not certified ----------------------------------------------------------------------

def _oracle_ok(g, com, mb, mt, th, dA, dAp):
    """The toppling verdict's force criteria at one sample by the LP oracle (shared µ_tip): driven (g > 0 or C
    and A' hold) → rolls; otherwise no jam.  None when a tip misses the part."""
    res = oracle.evaluate_sample(g.vertices, com, mb, mt, th, dA, dAp, a_cone="slip")
    if res.rolls is None:
        return None
    if res.g > 0 or res.holds.value:
        return res.rolls.value
    return not res.jam_possible.value


@pytest.mark.slow
def test_settling_target_is_sampled_and_agrees_with_the_oracle():
    """A 20 mm square turned to 60° (θt = 45°), µ ranges and a 0.3 mm COM disc: near and past θt the verdict
    is not convex in µ and g, so robust_verdict samples a grid there (certified = False).  Every
    rolling/jamming failure it reports is a failure for the LP oracle at that sample and θ; at grid samples it
    reports as passing, the oracle passes at every tenth θ of the sampled range."""
    part = Part(outline=[[0, 0], [20, 0], [20, 20], [0, 20]], com=[10, 10], mu_table=[0.25, 0.35],
                mu_tip=[0.04, 0.06], target_angle=60, units="mm", com_uncertainty=0.3)
    g = part.geometry
    td = radius.resolve_target(g)
    dAp = toppling.candidate_heights(g)[0][0]
    lo, hi = toppling.toppling_graph(g, dAp, td).feasible[0]
    dA = 0.5 * (lo + hi)
    assert toppling.verdict(g, dA, dAp, td).ok
    rv = robust.robust_verdict(g, dA, dAp, td, 0.0, n_grid=3, n_com=3, max_failures=10_000)
    assert not rv.certified and rv.checked["mu_corners"] > 8 and rv.checked["com_samples"] == 3
    # a COM 0.3 mm left: settling starts before 45°, the part may jam
    assert not rv.robust
    checked = 0
    for f in rv.failures:
        if f.criterion in ("rolling", "jamming"):
            th = math.radians(f.angle_deg)
            s = f.sample
            ok = _oracle_ok(g, g.com + g_shift(th, s.com_shift), s.mu_table, s.mu_A, th, dA, dAp)
            if ok is not None:
                checked += 1
                assert not ok, f.message
    failing = {(f.sample.mu_table, f.sample.mu_A, f.sample.com_shift) for f in rv.failures}
    thetas = toppling.theta_grid(g, td)
    unsure = thetas[radius.com_offset(g, thetas) - g.com_uncertainty <= 0][::10]
    passing = 0
    for mb in (0.25, 0.30, 0.35):
        for mt in (0.04, 0.05, 0.06):
            for s in (-0.3, 0.0, 0.3):
                if (mb, mt, s) in failing:
                    continue
                passing += 1
                for th in unsure:
                    ok = _oracle_ok(g, g.com + g_shift(th, s), mb, mt, th, dA, dAp)
                    assert ok in (None, True), (mb, mt, s, th)
                    checked += ok is not None
    assert passing > 0 and checked > 30


# ---- the batched evaluation and the first_failure mode -----------------------------------------------------

def _lever7():
    """The lever with a seventh vertex just outside the middle of e4, so that moving it inward by ε drops it
    from the
    hull: the perturbed outlines have 6 and 7 vertices (the batched passes group them by vertex count)."""
    return Part(
        outline=[[0, 0], [4.1, 0], [5.61, 2.24], [3.6, 3.75], [2.31, 3.63], [1.02, 3.49], [-1.02, 0.77]],
        com=[1.53, 1.58],
        mu_table=[0.15, 0.2],
        mu_tip=[0.07, 0.1],
        target_angle=37,
        units="cm",
        epsilon=0.1,
        gripper={"tip_radius": 0.1},
    )


# ~3 s of CPU each
@pytest.mark.parametrize("which", ["lever", pytest.param("lever7", marks=pytest.mark.slow)])
def test_batched_outlines_match_one_outline_at_a_time(lever, which):
    """robust_verdict and robust_closure evaluate all perturbed outlines in one stacked pass; each outline's
    rows, margins, first failures and closure margins must be exactly what the one-outline functions give
    (_base from toppling.evaluate, _criteria, _first, _closure_at)."""
    import dataclasses as dc

    part = lever if which == "lever" else _lever7()
    g = part.geometry
    des = jawgen.design(part)
    best = des.best
    td, r = best.traj.theta_d, best.tip_radius
    outl = [g] + [G for _, G, _ in robust.perturbed_outlines(g, 2 * g.epsilon, 24, 0) if G is not None]
    assert len({G.n for G in outl}) == (1 if which == "lever" else 2)
    big, starts, closing, contact = robust._bases(outl, td, best.d_A, best.d_A_prime, r)
    mus = np.array([(0.15, 0.07, 0.1), (0.2, 0.1, 0.1), (0.176, 0.087, 0.087)])
    dg = [0.0, -0.05, 0.05]
    fails, terms = robust._criteria_rows(big, *mus.T, dg)
    margins, first, at = robust._per_outline(fails, terms, starts)
    ends = list(starts[1:]) + [len(big.thetas)]
    for k, G in enumerate(outl):
        one = robust._base(G, toppling.theta_grid(G, td), best.d_A, best.d_A_prime, r)
        rows = slice(starts[k], ends[k])
        for f in dc.fields(one):
            want, got = getattr(one, f.name), getattr(big, f.name)
            if f.name == "fixed_fails":
                assert all(np.array_equal(want[c], got[c][rows]) for c in want)
            elif f.name in ("closing", "contact"):
                assert want == (closing if f.name == "closing" else contact)[k]
            elif f.name == "size":
                assert np.all(got[rows] == want)
            else:
                assert np.array_equal(want, got[rows], equal_nan=want.dtype.kind == "f"), f.name
        f1, m1 = robust._criteria(one, *mus.T, dg)
        for c in m1:
            assert np.array_equal(m1[c], margins[c][:, k], equal_nan=True), c
        for i, x in enumerate(robust._first(f1, one.thetas)):
            assert (x is None and first[i, k] < 0) or x == (robust._FIRST_ORDER[first[i, k]], at[i, k])
    heights = (best.d_A, best.d_A_prime, best.d_B, best.d_B_prime)
    th = td * (1 - 1e-12)
    assert robust._closures(outl, th, heights, r) == [robust._closure_at(G, th, heights, r) for G in outl]


@pytest.mark.slow
def test_first_failure_agrees_with_the_full_report(lever):
    """robustness_report(first_failure=True) ranks candidates: on a robust design (the lever with A' 2ε above
    v6) it is the full report exactly; on a non-robust one (A' ε above v6, docs/robustness.md §8) it says not
    robust, in the same format, with the failures it found among the full report's."""
    import json

    robust_des = jawgen.design(lever, d_A_prime=1.1)
    fragile_des = jawgen.design(lever, d_A_prime=0.9)
    full_r = robust.robustness_report(lever, robust_des)
    fast_r = robust.robustness_report(lever, robust_des, first_failure=True)
    assert full_r["robust"] and fast_r == full_r
    full_f = robust.robustness_report(lever, fragile_des)
    fast_f = robust.robustness_report(lever, fragile_des, first_failure=True)
    json.dumps(fast_f, allow_nan=False)
    assert not full_f["robust"] and not fast_f["robust"]
    assert fast_f.keys() == full_f.keys() and fast_f["failures"]
    assert all(f.keys() == full_f["failures"][0].keys() for f in fast_f["failures"])
    assert {f["message"] for f in fast_f["failures"]} <= {f["message"] for f in full_f["failures"]}
    # on every shipped design and its first alternatives, the two modes agree on "robust"
    for name in ("hexagon", "triangle", "trapezoid"):
        part = jawgen.load_part(PARTS / f"{name}.toml")
        des = jawgen.design(part)
        for cand in (des.best,) + tuple(des.alternatives)[:1]:
            trial = dataclasses.replace(des, best=cand)
            full = robust.robustness_report(part, trial)
            fast = robust.robustness_report(part, trial, first_failure=True)
            assert fast["robust"] == full["robust"] and (fast == full if full["robust"] else fast["failures"])


@pytest.mark.slow
@pytest.mark.parametrize("name", ["hexagon", "wedge", "trapezoid"])
def test_memo_gives_the_same_reports(name):
    """A memo shared by the reports of ranked candidates (pipeline.prefer_robust) reuses the outlines, liftoff
    and verdict of each (dA, dA'): every report, screened or full, is the one computed without it, and the
    memo is really shared (the hexagon's and the wedge's first candidates differ in B, B' only)."""
    from jawgen.pipeline import prefer_robust

    part = jawgen.load_part(PARTS / f"{name}.toml")
    des = jawgen.design(part)
    cands = ((des.best,) + tuple(des.alternatives))[:3]
    memo = {}
    for cand in cands:
        trial = dataclasses.replace(des, best=cand)
        for ff in (True, False):
            assert robust.robustness_report(part, trial, first_failure=ff, memo=memo) == \
                robust.robustness_report(part, trial, first_failure=ff)
    verdicts = [k for k in memo if len(k) > 1 and k[1] == "verdict"]
    if len({(c.d_A, c.d_A_prime) for c in cands}) == 1:
        assert len(verdicts) == 2                       # one screened and one full verdict for all three
    # prefer_robust (memoised) picks and reports as the plain loop would
    chosen, rep = prefer_robust(part, des)
    for cand in cands:
        plain = robust.robustness_report(part, dataclasses.replace(des, best=cand), first_failure=True)
        if plain["robust"]:
            assert rep["_for"] is cand and {k: v for k, v in rep.items() if k != "_for"} == plain
            break
    else:
        assert rep["_for"] is des.best
        assert {k: v for k, v in rep.items() if k != "_for"} == robust.robustness_report(part, des)
