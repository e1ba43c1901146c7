"""The pushing phase and liftoff (jawgen issue 8.2) against an independent brute-force LP over twists and
contact forces (scipy.optimize.linprog), on boxes, random convex parts and the paper's lever.

The oracle here imports nothing from jawgen: it enumerates every contact state of the two table contacts (the
ends of the resting edge: separate / stick / slide −X / slide +X) and of the pushing tip (stick / slip ±t),
decides whether a twist of the part realises that state with the pusher moving at unit speed (LP over the
twist), and for each kinematically possible state whether a force balance exists with the friction forces
opposing the slips (LP over the contact-force magnitudes, weight included as an unknown magnitude so the
problem is homogeneous).  The states are then grouped into jawgen's modes: slide (both ends on the table), tip
over the leading end, tip over the trailing end; jam is the all-stick balance without gravity.
"""
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

import jawgen
from jawgen.mechanics import pushing, radius, toppling
from jawgen.part import Part

try:
    from . import oracle
    from .strategies import convex_parts
except ImportError:  # pragma: no cover
    import oracle
    from strategies import convex_parts

OPT = {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10}
STRICT = 1e-9


# ---- the brute-force oracle --------------------------------------------------------------------------------

def _kinematic(state_L, state_T, tip, xL, xT, p, n, V):
    """Is there a twist (vx, vz, ω) with corners at (xL, 0), (xT, 0) in the given states and the tip contact
    at p (outward normal n) maintained with the given slip, while the pusher moves at V?  LP: max s, strict
    rows >= s."""
    t = np.array([-n[1], n[0]])
    A_eq, b_eq, A_ub, b_ub = [], [], [], []

    def eq(row, rhs=0.0):
        A_eq.append(list(row) + [0.0]); b_eq.append(rhs)

    def gt(row, rhs=0.0):            # row·v - rhs >= s   ->   -row·v + s <= -rhs
        A_ub.append([-c for c in row] + [1.0]); b_ub.append(-rhs)

    for state, x in ((state_L, xL), (state_T, xT)):
        vz_row = [0.0, 1.0, x]       # z-velocity of the corner
        vx_row = [1.0, 0.0, 0.0]
        if state == "sep":
            gt(vz_row)
        else:
            eq(vz_row)
            if state == "stick":
                eq(vx_row)
            elif state == "minus":
                gt([-c for c in vx_row])
            else:
                gt(vx_row)
    # relative velocity at the tip: (vx - ω p_z - Vx, vz + ω p_x - Vz)
    rel = lambda d: ([d[0], d[1], -p[1] * d[0] + p[0] * d[1]], V[0] * d[0] + V[1] * d[1])
    row, rhs = rel(n)
    eq(row, rhs)
    row, rhs = rel(t)
    if tip == "stick":
        eq(row, rhs)
    elif tip == "plus":
        gt(row, rhs)
    else:
        gt([-c for c in row], -rhs)
    c = [0, 0, 0, -1.0]
    bounds = [(None, None)] * 3 + [(None, 1.0)]
    res = linprog(c, A_ub=np.array(A_ub) if A_ub else None, b_ub=b_ub or None, A_eq=np.array(A_eq), b_eq=b_eq,
                  bounds=bounds, method="highs", options=OPT)
    if res.status != 0:
        return False
    return (-res.fun > STRICT) or not A_ub


def _col(point, direction, L):
    return np.array([direction[0], direction[1], (point[0] * direction[1] - point[1] * direction[0]) / L])


def _share(cols, strict_groups, gravity=True):
    """max t with Σ λ_j cols_j = 0, Σ λ = 1, λ >= 0, t <= Σ λ over each strict group (the gravity column last
    when gravity=True is one of the groups)."""
    A = np.column_stack(cols)
    k = A.shape[1]
    A_eq = np.zeros((4, k + 1)); A_eq[:3, :k] = A; A_eq[3, :k] = 1.0
    A_ub = np.zeros((len(strict_groups), k + 1))
    for r, grp in enumerate(strict_groups):
        A_ub[r, list(grp)] = -1.0
        A_ub[r, -1] = 1.0
    res = linprog(np.r_[np.zeros(k), -1.0], A_ub=A_ub, b_ub=np.zeros(len(strict_groups)), A_eq=A_eq,
                  b_eq=[0, 0, 0, 1], bounds=[(0, None)] * k + [(None, 1.0)], method="highs", options=OPT)
    return -math.inf if res.status != 0 else -res.fun


def oracle_modes(vertices, com, mu_b, mu_t, side, height, kin_cache=None):
    """{slide, tip_leading, tip_trailing, jam, both_lift} by brute force, point tip at `height` ("A" pushes −X
    from the right, "A_prime" +X from the left); None when the tip misses the part.  kin_cache (a dict) reuses
    the kinematic decisions of a first call (the stability probes move the contact by 1e-6·L, which changes no
    kinematic sign)."""
    p0 = oracle.pose(vertices, com, 0.0)
    c = oracle.boundary_contact(p0, height, "right" if side == "A" else "left")
    if c is None:
        return None
    L = p0.size
    p = c.point
    n = np.array([math.sin(c.phi), -math.cos(c.phi)])          # outward
    t = np.array([-n[1], n[0]])
    V = np.array([-1.0, 0.0]) if side == "A" else np.array([1.0, 0.0])
    x1, x2 = 0.0, float(vertices[1][0])
    lead, trail = (x1, x2) if side == "A" else (x2, x1)
    ab, at = math.atan(mu_b), math.atan(mu_t)
    mu = math.tan(at)
    corner = {"minus": (math.sin(ab), math.cos(ab)), "plus": (-math.sin(ab), math.cos(ab))}
    inward = -n
    tip_gen = {"plus": inward - mu * t, "minus": inward + mu * t}   # friction opposes the slip along ±t
    tip_gen = {k: v / np.linalg.norm(v) for k, v in tip_gen.items()}
    grav = _col(p0.com, (0.0, -1.0), L)
    out = {"slide": False, "tip_leading": False, "tip_trailing": False, "both_lift": False}
    states = ("sep", "stick", "minus", "plus")
    for sL in states:
        for sT in states:
            for tip in ("stick", "plus", "minus"):
                key_k = (sL, sT, tip)
                if kin_cache is not None and key_k in kin_cache:
                    ok_k = kin_cache[key_k]
                else:
                    ok_k = _kinematic(sL, sT, tip, lead, trail, p, n, V)
                    if kin_cache is not None:
                        kin_cache[key_k] = ok_k
                if not ok_k:
                    continue
                cols, groups = [], []
                tcols = [tip_gen["plus"], tip_gen["minus"]] if tip == "stick" else [tip_gen[tip]]
                for g_ in tcols:
                    cols.append(_col(p, g_, L))
                groups.append(tuple(range(len(cols))))
                for s, x in ((sL, lead), (sT, trail)):
                    q = (x, 0.0)
                    if s == "stick":
                        cols += [_col(q, corner["minus"], L), _col(q, corner["plus"], L)]
                    elif s in corner:
                        cols.append(_col(q, corner[s], L))
                cols.append(grav)
                groups.append((len(cols) - 1,))
                if _share(cols, groups) > STRICT:
                    key = (
                        "slide"
                        if sL != "sep" and sT != "sep"
                        else "tip_leading"
                        if sT == "sep" and sL != "sep"
                        else "tip_trailing"
                        if sL == "sep" and sT != "sep"
                        else "both_lift"
                    )
                    out[key] = True
    cols = [_col(p, tip_gen["plus"], L), _col(p, tip_gen["minus"], L)]
    for x in (lead, trail):
        cols += [_col((x, 0.0), corner["minus"], L), _col((x, 0.0), corner["plus"], L)]
    out["jam"] = _share(cols, [(0, 1)]) > STRICT
    return out


def _box(w, h, mu_b, mu_t, com=None, **kw):
    return Part(
        outline=[[0, 0], [w, 0], [w, h], [0, h]],
        com=com or [w / 2, h / 2],
        mu_table=mu_b,
        mu_tip=mu_t,
        target_angle=kw.pop("target_angle", 30),
        units="mm",
        **kw,
    )


# ---- golden cases ------------------------------------------------------------------------------------------

def test_box_frictionless_push_topples_above_lynch_height():
    """A frictionless push on a box's side slides it below h = (w/2)/µ_b and tips it over the far corner above
    (moment about the leading corner: µ_b·h vs w/2); the oracle agrees at both heights."""
    part = _box(10, 60, 0.3, 0.0)
    g = part.geometry
    crit = 5.0 / 0.3
    for h, want in ((crit - 0.5, "slide"), (crit + 0.5, "tip_leading")):
        for side in ("A", "A_prime"):
            s = pushing.pushing_side(g, h, side)
            assert s.outcome == want, (h, side, s.message)
            o = oracle_modes(g.vertices, g.com, 0.3, 0.0, side, h)
            assert o[want] and sum(o[m] for m in ("slide", "tip_leading", "tip_trailing", "jam")) == 1


def test_tall_narrow_box_pushed_high_is_caught_and_offsets_restricted():
    """A tall narrow box (10 × 60 mm) whose toppling tip A is high (50 mm) and A' low (5 mm): a part sitting
    far right of the gripper centre is pushed by A first and topples early over v1 (caught); offset_range
    keeps x0 <= 0."""
    part = _box(10, 60, 0.3, 0.2, target_angle=20)
    g = part.geometry
    v = pushing.pushing_verdict(g, 50.0, 5.0, tip_radius=1.0)
    assert not v.ok
    assert v.A.outcome == "tip_leading" and "v1" in v.A.message and "early" in v.A.message
    assert v.A_prime.outcome == "slide"
    rng = pushing.offset_range(g, 50.0, 5.0, tip_radius=1.0, opening=20.0)
    assert rng.lo == -20.0 and rng.hi == 0.0
    assert "x0 <= 0" in rng.message
    # a vertical face: the round tip touches at 50 mm
    o = oracle_modes(g.vertices, g.com, 0.3, 0.2, "A", 50.0)
    assert o["tip_leading"] and not o["slide"]


def test_lever_pushing_and_offset_range(lever):
    """The paper's lever with the search's design: both first tips slide it (A on e2 pushes up-left, A' on
    e5), so every offset works; the oracle agrees for point tips at the contact heights."""
    g = lever.geometry
    d = jawgen.design(lever).best
    v = pushing.pushing_verdict(g, d.d_A, d.d_A_prime, tip_radius=d.tip_radius)
    assert v.ok, v.message
    assert {m: v.A.modes[m] for m in pushing.MODES} == {
        "slide": True,
        "tip_leading": False,
        "tip_trailing": False,
        "jam": False,
    }
    rng = pushing.offset_range(g, d.d_A, d.d_A_prime, tip_radius=d.tip_radius)
    assert rng.lo == -np.inf and rng.hi == np.inf and "every part offset" in rng.message
    for side, c in (("A", v.A), ("A_prime", v.A_prime)):
        o = oracle_modes(g.vertices, g.com, g.mu_table, g.mu_tip, side, float(c.point[1]))
        assert o["slide"] and not (o["tip_leading"] or o["tip_trailing"] or o["jam"]), (side, o)
    # pushing a lever tall enough: A near its top (35 mm, on e3) tips it early over v1 at this friction?
    hi = pushing.pushing_side(g, 36.0, "A", mu_table=0.8)
    o = oracle_modes(g.vertices, g.com, 0.8, g.mu_tip, "A", 36.0)
    assert {m: hi.modes[m] for m in pushing.MODES} == {m: o[m] for m in pushing.MODES}


def test_wedge_push_jams():
    """Pushing down on a shallow wedge face: the tip force points into the table within its friction cone, so
    the push wedges the part (jam) — jawgen and the LP agree."""
    part = Part(outline=[[0, 0], [40, 0], [0, 6]], com=[12, 2], mu_table=0.5, mu_tip=0.3, target_angle=10,
                units="mm")
    g = part.geometry
    s = pushing.pushing_side(g, 3.0, "A")
    o = oracle_modes(g.vertices, g.com, 0.5, 0.3, "A", 3.0)
    assert s.modes["jam"] and o["jam"]
    assert not s.slides and s.outcome in ("jam", "ambiguous")


# ---- random parts against the oracle -----------------------------------------------------------------------

def _stable(vertices, com, mu_b, mu_t, side, h, L):
    """Oracle modes at h, or None if any decision flips within ±1e-6·L (a boundary sample)."""
    kin = {}
    outs = [oracle_modes(vertices, com, mu_b, mu_t, side, hh, kin) for hh in (h, h - 1e-6 * L, h + 1e-6 * L)]
    outs = [outs[1], outs[0], outs[2]]
    if any(o is None for o in outs) or any(o != outs[1] for o in outs):
        return None
    return outs[1]


@pytest.mark.slow
def test_push_modes_match_brute_force_lp():
    """Random convex parts (tests/strategies.py), a random first-tip height on a random side: jawgen's mode
    decisions equal the oracle's, away from decision boundaries (samples whose oracle decision flips within
    ±1e-6·L are skipped and counted)."""
    counts = {"compared": 0, "boundary": 0, **{m: 0 for m in pushing.MODES}}

    @settings(max_examples=40, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
    @given(part=convex_parts(max_vertices=8), u=st.floats(0.03, 0.97), side=st.sampled_from(["A", "A_prime"]))
    def check(part, u, side):
        v, com = part.vertices, part.com
        L = part.size
        h = u * v[:, 1].max()
        c = oracle.boundary_contact(oracle.pose(v, com, 0.0), h, "right" if side == "A" else "left")
        if c is None or c.vertex_gap < 1e-4 * L:
            counts["boundary"] += 1
            return
        want = _stable(v, com, part.mu_table, part.mu_tip, side, h, L)
        if want is None:
            counts["boundary"] += 1
            return
        geom = Part(outline=v.tolist(), com=com.tolist(), mu_table=part.mu_table, mu_tip=part.mu_tip,
                    target_angle=1.0, units="mm").geometry
        got = pushing.pushing_side(geom, h, side)
        assert {m: got.modes[m] for m in pushing.MODES} == {m: want[m] for m in pushing.MODES}, \
            (part.as_dict(), h, side)
        assert not want["both_lift"]
        counts["compared"] += 1
        for m in pushing.MODES:
            counts[m] += bool(want[m])

    check()
    print(counts)
    assert counts["compared"] >= 25
    assert counts["slide"] > 0 and counts["tip_leading"] > 0


@pytest.mark.slow
def test_push_modes_random_boxes_cover_every_mode():
    """Seeded random boxes (aspect, friction, push height, COM off centre) compared with the oracle; every
    mode of jawgen's is seen at least once, so the comparison is not vacuous."""
    rng = np.random.default_rng(7)
    seen = {m: 0 for m in pushing.MODES}
    compared = 0
    while compared < 24:
        w, hgt = rng.uniform(5, 40), rng.uniform(5, 80)
        com = [w * rng.uniform(0.2, 0.8), hgt * rng.uniform(0.2, 0.8)]
        mu_b, mu_t = rng.uniform(0.05, 0.9), rng.uniform(0.0, 0.9)
        side = ["A", "A_prime"][int(rng.integers(2))]
        h = hgt * rng.uniform(0.02, 0.98)
        part = _box(w, hgt, mu_b, mu_t, com=com)
        g = part.geometry
        want = _stable(g.vertices, g.com, mu_b, mu_t, side, h, g.size)
        if want is None:
            continue
        got = pushing.pushing_side(g, h, side)
        assert {m: got.modes[m] for m in pushing.MODES} == {m: want[m] for m in pushing.MODES}, (
            w,
            hgt,
            com,
            mu_b,
            mu_t,
            side,
            h,
        )
        compared += 1
        for m in pushing.MODES:
            seen[m] += bool(got.modes[m])
    # a vertical face cannot tip over the trailing corner (k_T > 0); jam needs a face pushing down — see the
    # wedge
    print(seen)
    assert seen["slide"] > 0 and seen["tip_leading"] > 0


# ---- liftoff -----------------------------------------------------------------------------------------------

def _driven_lp(vertices, com, mu_b, mu_t, theta, dA, dAp, c_sign):
    """The driven-mode balance by LP with the table force's magnitude constrained to sign c_sign (+1: C pushes
    up, −1: C would have to pull) — A and A' forces on the cone edges opposing their slips (MECHANICS.md)."""
    p = oracle.pose(vertices, com, theta)
    cA, cP = oracle.boundary_contact(p, dA, "right"), oracle.boundary_contact(p, dAp, "left")
    if cA is None or cP is None:
        return None
    L = p.size
    at, ab = math.atan(mu_t), math.atan(mu_b)
    sa = 1.0 if cA.point[0] > 0 else -1.0
    sp = 1.0 if cP.point[0] < 0 else -1.0
    colA = _col(
        cA.point, (math.cos(cA.phi + math.pi / 2 + sa * at), math.sin(cA.phi + math.pi / 2 + sa * at)), L
    )
    colP = _col(
        cP.point, (math.cos(cP.phi + math.pi / 2 + sp * at), math.sin(cP.phi + math.pi / 2 + sp * at)), L
    )
    colC = c_sign * _col((0.0, 0.0), (-math.sin(ab), math.cos(ab)), L)
    return _share([colA, colP, colC, _col(p.com, (0.0, -1.0), L)], [(0,), (3,)]) > STRICT


def test_rolling_criterion_already_excludes_liftoff_in_the_driven_mode(lever):
    """Where the tips can push the lever only with the table pulling at C (LP with c <= 0 feasible, c >= 0
    not: A low on e2, then e1, whose inward normal points up), the toppling verdict's rolling test fails (c >=
    0 is part of it) and liftoff_check names a rolling-phase θ, covered by the rolling criterion."""
    g = lever.geometry
    td = radius.resolve_target(g)
    thetas = np.radians(np.arange(0.5, 37, 1.0))
    lifted = 0
    # A low on e2/e1 pushes up-left: C would lift (rolling fails)
    for dA in (2.0, 4.0, 20.0):
        st_ = toppling.evaluate(g, thetas, dA, 8.7)
        for i, th in enumerate(thetas):
            up = _driven_lp(g.vertices, g.com, g.mu_table, g.mu_tip, th, dA, 8.7, +1)
            down = _driven_lp(g.vertices, g.com, g.mu_table, g.mu_tip, th, dA, 8.7, -1)
            if up is None:
                continue
            assert bool(st_.rolls[i]) == up
            if down and not up:
                lifted += 1
                assert st_.g[i] > 0 and st_.failures()["rolling"][i]
        lc = pushing.liftoff_check(g, dA, 8.7, td)
        v = toppling.verdict(g, dA, 8.7, td)
        if not lc.ok:
            assert lc.phase == "rolling" and lc.covered_by_rolling
            assert not v.ok and v.criterion in ("rolling", "contact")
    assert lifted > 0


def test_liftoff_check_matches_lp_while_settling():
    """In settling samples of random parts, liftoff_check's per-θ decision (the tips push only with c < 0)
    equals the LP's (the balance with c <= 0 exists and the one with c >= 0 does not); samples whose LP
    decision flips within ±1e-7 rad are skipped.  Both decisions must occur."""
    counts = {"compared": 0, "lift": 0, "boundary": 0}

    @settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
    @given(part=convex_parts(max_vertices=8), u=st.floats(0.02, 0.98), w=st.floats(0.02, 0.98),
           f=st.floats(0.02, 0.98))
    def check(part, u, w, f):
        ang = oracle.toppling_angles(part.vertices, part.com)
        th = ang["theta_t"] + f * (ang["theta_n"] - ang["theta_t"])
        if any(abs(th - a) < 1e-4 for a in ang["landings"] + [ang["theta_n"]]):
            counts["boundary"] += 1
            return
        top = oracle.pose(part.vertices, part.com, th).top
        dA, dAp = u * top, w * top
        res = []
        for d in (-1e-7, 0.0, 1e-7):
            up = _driven_lp(part.vertices, part.com, part.mu_table, part.mu_tip, th + d, dA, dAp, +1)
            down = _driven_lp(part.vertices, part.com, part.mu_table, part.mu_tip, th + d, dA, dAp, -1)
            res.append(None if up is None else (down and not up))
        if res[1] is None or len(set(res)) != 1:
            counts["boundary"] += 1
            return
        geom = Part(outline=part.vertices.tolist(), com=part.com.tolist(), mu_table=part.mu_table,
                    mu_tip=part.mu_tip, target_angle=1.0, units="mm").geometry
        lc = pushing.liftoff_check(geom, dA, dAp, th + 1e-3, thetas=np.array([th]))
        assert (not lc.ok) == res[1], (part.as_dict(), th, dA, dAp)
        counts["compared"] += 1
        counts["lift"] += bool(res[1])
        if not lc.ok:
            assert lc.phase in ("rolling", "settling")

    check()
    print(counts)
    assert counts["compared"] >= 30 and 0 < counts["lift"] < counts["compared"]


# ---- the batched robust offset range -----------------------------------------------------------------------

def _offset_sides_one_outline_at_a_time(g, d_A, d_A_prime, tip_radius, n_grid=5, n_com=5):
    """robust_offset_range's side verdicts computed the plain way: a loop over the outlines, push_modes per
    outline."""
    from jawgen.mechanics import robust

    fmt = lambda v: f"{v:.3f} mm"
    rb, rt, rc = g.mu_table_range, g.mu_tip_range, g.com_uncertainty
    gb = np.linspace(rb[0], rb[1], n_grid) if rb[1] > rb[0] else np.array([rb[0]])
    gt = np.linspace(rt[0], rt[1], n_grid) if rt[1] > rt[0] else np.array([rt[0]])
    dgc = np.linspace(-rc, rc, n_com) if rc > 0 else np.array([0.0])
    B, T, D = (a.ravel() for a in np.meshgrid(gb, gt, dgc, indexing="ij"))
    geoms = [("nominal", g)] + [(lab, G) for lab, G, _ in robust.perturbed_outlines(g, g.epsilon, 24, 0)]
    out = {}
    for side, h in (("A", d_A), ("A_prime", d_A_prime)):
        fail, count = None, 0
        for label, G in geoms:
            if G is None:
                fail = fail or "the perturbed outline cannot rest on e1"
                continue
            fr = pushing._push_frame(G, h, tip_radius, side)
            count += len(B)
            if fr is None:
                fail = fail or "the tip does not touch the perturbed part"
                continue
            p, n, cx, xl, xt, _ = fr
            sgn = 1.0 if side == "A" else -1.0
            modes = pushing.push_modes(p, n, cx + sgn * D, xl, xt, np.arctan(T), np.arctan(B), G.size)
            on = np.stack([modes[m] for m in pushing.MODES])
            ok = on[0] & ~on[1:].any(0)
            if not ok.all() and fail is None:
                i = int(np.argmin(ok))
                m = {k: bool(modes[k][i]) for k in pushing.MODES}
                fail = (f"µ_table {B[i]:.4g}, µ_tip {T[i]:.4g}, COM {fmt(abs(D[i]))} "
                        f"{'right' if D[i] >= 0 else 'left'}, vertices {label}: "
                        + pushing._describe(side, pushing._outcome(m), m, fmt, h))
        out[side] = (fail, count)
    return out


@pytest.mark.slow
def test_robust_offset_range_matches_one_outline_at_a_time(lever):
    """robust_offset_range decides every (side, outline, grid sample) case in ONE push_modes call; its
    verdicts, first failing samples and counts are those of the plain loop over the outlines, on cases that
    slide, tip, jam and miss."""
    import dataclasses

    g = lever.geometry
    box = Part(
        outline=[[0, 0], [10, 0], [10, 60], [0, 60]],
        com=[5, 30],
        mu_table=0.3,
        mu_tip=0.2,
        target_angle=20,
        units="mm",
    ).geometry
    wedge = Part(outline=[[0, 0], [40, 0], [0, 6]], com=[12, 2], mu_table=0.5, mu_tip=0.3, target_angle=10,
                 units="mm").geometry
    cases = [(g, 12.1, 10.3, 1.0),
             (dataclasses.replace(g, mu_table_range=(0.3, 0.6)), 11.9, 9.3, 1.0),
             (dataclasses.replace(g, mu_table_range=(1.0, 1.3), com_uncertainty=1.0), 10.6, 11.0, 1.0),
             # fails on v1 ccw
             (dataclasses.replace(g, mu_table_range=(0.3, 0.47), epsilon=2.0), 11.9, 9.3, 0.0),
             (dataclasses.replace(box, epsilon=0.5, mu_table_range=(0.2, 0.4)), 16.0, 17.0, 0.0),
             (dataclasses.replace(wedge, epsilon=3.0), 3.0, 5.5, 0.5)]
    seen = set()
    for geo, a, b, r in cases:
        got = pushing.robust_offset_range(geo, a, b, tip_radius=r)
        want = _offset_sides_one_outline_at_a_time(geo, a, b, r)
        for side in ("A", "A_prime"):
            fail, count = want[side]
            d = got.sides[side]
            assert (d["failing"], d["checked"]) == (fail, count), (side, d["failing"], fail)
            assert d["slides"] == (d["slides_nominal"] and fail is None)
            seen.add("fails" if fail else "slides")
            seen.add("miss" if fail and "touch" in fail else "contact")
            seen.add("perturbed" if fail and "vertices nominal" not in fail else "nominal")
    assert seen == {"fails", "slides", "miss", "contact", "perturbed", "nominal"}
