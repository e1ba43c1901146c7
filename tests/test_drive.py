"""`[gripper] drive`: the table force's cone edge from the jaw kinematics (docs/mechanics.md §4, "The jaw
drive").

The per-sample statics of every drive are compared with the independent LP oracle in
tests/test_mechanics_lp.py;
here: the kinematics against finite differences of the oracle's own contacts, the graph's height threshold
against the verdicts, the implication "any" ok ⇒ every drive ok, the part-file field and its mirror, and the
CLI.
"""
import json

import numpy as np
import pytest
from conftest import PARTS, run_cli
from hypothesis import given, settings
from hypothesis import strategies as st

import jawgen
from jawgen.mechanics import radius, rolling, toppling
from jawgen.part import PartError, canonical_drive

try:  # tests/ may or may not be a package
    from . import oracle
    from .strategies import convex_parts
except ImportError:  # pragma: no cover
    import oracle
    from strategies import convex_parts

FIXED = ("symmetric", "left-fixed", "right-fixed")


def _part(spec, drive, target=None):
    return jawgen.Part(outline=spec.vertices.tolist(), com=spec.com.tolist(), mu_table=spec.mu_table,
                       mu_tip=spec.mu_tip, units="mm", thickness=10.0, target_angle=target or 1.0,
                       gripper={"drive": drive, "tip_radius": 0.0})


@settings(max_examples=10, deadline=None, derandomize=True, database=None)
@given(spec=convex_parts(), u=st.floats(0.05, 0.9), fa=st.floats(0.1, 0.9), fp=st.floats(0.1, 0.9))
def test_pivot_drift_is_the_oracles_kinematics(spec, u, fa, fp):
    """ċ·(−ds/dθ) from the contact rates (rolling.pivot_drift) has the sign of the oracle's ċ, solved from the
    two jaw equations with finite-difference rates, wherever the jaws turn the part forward."""
    try:
        g = _part(spec, "any").geometry
    except PartError:
        return
    rng = radius.toppling_range(g)
    th = u * rng.theta_n
    top = float(np.max(toppling.pose(g, np.array([th])).heights))
    dA, dAp = fa * top, fp * top
    st_ = toppling.evaluate(g, np.array([th]), dA, dAp)
    if not (st_.found_A[0] and st_.found_A_prime[0]) or st_.vertex_A[0] >= 0 or st_.vertex_A_prime[0] >= 0:
        return
    rate_A = rolling.tip_advance_rate(st_.point_A, st_.normal_A)
    rate_P = rolling.tip_advance_rate(st_.point_A_prime, st_.normal_A_prime)
    for drive in FIXED:
        c_dot, theta_dot = oracle.pivot_velocity(g.vertices, g.com, th, dA, dAp, drive)
        if not np.isfinite(c_dot) or theta_dot <= 1e-9 or abs(c_dot) < 1e-6 * g.size:
            continue
        drift = float(rolling.pivot_drift(drive, rate_A, rate_P)[0])
        assert np.sign(drift) == np.sign(c_dot), (drive, drift, c_dot)
        # and the magnitude: ċ = drift / (−ds/dθ), θ̇ = (v_L + v_R)/(−ds/dθ)
        closing = float(-(rate_A - rate_P)[0])
        assert drift / closing == pytest.approx(c_dot, rel=1e-4, abs=1e-6 * g.size)


@settings(max_examples=6, deadline=None, derandomize=True, database=None)
@given(spec=convex_parts(), u=st.floats(0.1, 0.95))
def test_any_ok_implies_every_drive_ok_and_graph_matches_verdicts(spec, u):
    """Under "any" C slides right for every split of the speeds, so a height "any" accepts is accepted by
    every drive, with the same forces.  The graph's feasible intervals (the height threshold h_t of each table
    edge) agree with the verdicts away from their ends, for every drive."""
    try:
        parts = {d: _part(spec, d) for d in ("any",) + FIXED}
    except PartError:
        return
    g0 = parts["any"].geometry
    rng = radius.toppling_range(g0)
    td = u * rng.theta_n
    th = toppling.theta_grid(g0, td)[::4]
    top = float(np.ptp(g0.vertices[:, 1]))
    hs = np.linspace(0.02, 1.0, 40) * top
    for dAp, _ in toppling.candidate_heights(g0)[:3]:
        ok_any = toppling.verdict_ok_many(g0, hs, dAp, td, thetas=th)
        for d in FIXED:
            g = parts[d].geometry
            ok = toppling.verdict_ok_many(g, hs, dAp, td, thetas=th)
            assert np.all(ok[ok_any]), (d, dAp)
            G = toppling.toppling_graph(g, dAp, td, thetas=th)
            for h, v in zip(hs, ok, strict=True):
                inside = any(lo + 1e-6 * top < h < hi - 1e-6 * top for lo, hi in G.feasible)
                near = any(min(abs(h - lo), abs(h - hi)) <= 1e-6 * top for lo, hi in G.feasible)
                if not near:
                    assert v == inside, (d, dAp, h, G.feasible)


#: a random quadrilateral of bench/bench_drive.py (seed 17, part 109): K' < 0 from θ = 0 on at A' = 2.542 mm
QUAD = dict(outline=[[0.0, 0.0], [7.8127, 0.0], [-3.2285, 23.008], [-12.43, 2.5163]], com=[0.8099, 9.7145],
            mu_table=0.3753, mu_tip=0.5714, target_angle=4.4948, units="mm", thickness=10.0)


def test_symmetric_recovers_a_pivot_slip_rejection():
    """Drive "any" rejects the quadrilateral by pivot_slip (K' < 0: for some split of the speeds C would slide
    left); with coupled jaws C slides right anyway (ċ = v·(1 + 2K'/(−ds/dθ)) > 0) and a band of heights works;
    with the left jaw still the contacts-kept motion slides C left (ċ ∝ K' < 0) and would lift it, but C may
    stick instead: the part pivots about it pushed by A alone while A' lifts off, so a wider band rolls it
    (the LP oracle agrees)."""
    parts = {d: jawgen.Part(gripper={"drive": d, "tip_radius": 0.0}, **QUAD) for d in ("any",) + FIXED}
    bands = {
        d: [c.feasible_d_A for c in jawgen.analyze(p).candidates if c.feasible_d_A] for d, p in parts.items()
    }
    assert bands["any"] == []
    v = jawgen.toppling_verdict(parts["any"], 16.669, 2.542)
    assert v.criterion == "pivot_slip"
    assert jawgen.toppling_verdict(parts["symmetric"], 16.669, 2.542).ok
    (lo, hi), = bands["symmetric"][0]
    assert lo < 16.669 < hi
    (llo, lhi), = bands["left-fixed"][0]
    assert llo < 7.49 < lo and lhi == pytest.approx(hi)  # one jaw still: a wider band, down to 7.26 mm
    assert jawgen.toppling_verdict(parts["left-fixed"], 16.669, 2.542).ok
    g = parts["left-fixed"].geometry
    st_ = toppling.evaluate(g, np.array([0.0]), 16.669, 2.542)
    # C slides left: the right edge of the table's cone ...
    assert st_.table[0] == -1
    com = toppling.pose(g, np.array([0.0])).com
    kept = rolling.contact_statics(st_.point_A, st_.normal_A, st_.point_A_prime, st_.normal_A_prime, com,
                                   np.arctan(g.mu_tip), np.arctan(g.mu_table), 1e-9 * g.size, st_.table)[0]
    # ... where it would lift: C sticks and A' lifts off instead
    assert not kept[0] and st_.rolls[0]
    r = oracle.evaluate_sample(
        g.vertices,
        g.com,
        g.mu_table,
        g.mu_tip,
        0.0,
        16.669,
        2.542,
        predicates=("rolls",),
        a_cone="slip",
        drive="left-fixed",
    )
    assert r.table_generators == ("right",) and r.rolls.value and r.a_prime_generators == ()


def _oracle_aprime_off(g, thetas, d_A_prime):
    """Where A' is off the part with the left jaw still, from the oracle's brute-force poses: the pivot only
    moves right when A' pushes it, so in the world the A' contact sits at y = x' + the pivot's jumps at the
    landings (x of the new pivot relative to the old one), touching where y is at its running minimum.
    Returns (off, y − min)."""
    ys, last, shift = [], None, 0.0
    for th in thetas:
        p = oracle.pose(g.vertices, g.com, th)
        c = oracle.boundary_contact(p, d_A_prime, "left")
        if last is not None and p.pivot != last:
            shift -= p.vertices[last - 1, 0]
        last = p.pivot
        ys.append(np.nan if c is None else c.point[0] + shift)
    y = np.array(ys)
    above = y - np.fmin.accumulate(np.where(np.isfinite(y), y, np.inf))
    return above > 1e-9 * g.size, above


@settings(max_examples=8, deadline=None, derandomize=True, database=None)
@given(spec=convex_parts(), u=st.floats(0.1, 0.95))
def test_aprime_lifts_off_where_the_still_left_jaw_lets_it(spec, u):
    """toppling.aprime_off (A' off the part, left jaw still) against the oracle's poses, on random parts."""
    try:
        g = _part(spec, "left-fixed").geometry
    except PartError:
        return
    td = u * radius.toppling_range(g).theta_n
    th = toppling.theta_grid(g, td)
    for dAp, _ in toppling.candidate_heights(g)[:3]:
        off = toppling.evaluate(g, th, 0.5 * float(np.ptp(g.vertices[:, 1])), dAp).aprime_off
        ref, above = _oracle_aprime_off(g, th, dAp)
        clear = ~(np.abs(above - 1e-9 * g.size) < 1e-7 * g.size)
        assert np.array_equal(off[clear], ref[clear]), (dAp, np.degrees(th[off != ref]))


def test_the_quadrilateral_pivots_away_from_the_still_left_jaw():
    """K' < 0 from θ = 0 on: with the left jaw still A' lifts off at once and stays off up to θd − angle_tol,
    and the part rolls on A alone (C and A' neither hold nor jam it there)."""
    part = jawgen.Part(gripper={"drive": "left-fixed", "tip_radius": 0.0}, **QUAD)
    g = part.geometry
    th = toppling.theta_grid(g, np.radians(QUAD["target_angle"]))
    st_ = toppling.evaluate(g, th, 16.669, 2.542)
    assert not st_.aprime_off[0] and st_.aprime_off[1:].all()
    assert np.array_equal(st_.aprime_off, _oracle_aprime_off(g, th, 2.542)[0])
    assert st_.ok.all() and not st_.holds[1:].any() and not st_.jams[1:].any()


@pytest.mark.slow
@pytest.mark.parametrize("drive, d_A", [("symmetric", 16.669), ("left-fixed", 7.49)])
def test_sim_with_the_drive_the_design_assumes(drive, d_A):
    """jawgen.sim closes coupled jaws (symmetric) or only the right jaw (left-fixed): each pick of the
    analysis for its drive reaches θd with C on the table."""
    pytest.importorskip("mujoco")
    from jawgen.sim import simulate
    from jawgen.verify import sim_setup

    part = jawgen.Part(gripper={"drive": drive, "tip_radius": 0.0}, **QUAD)
    assert jawgen.toppling_verdict(part, d_A, 2.542).ok
    setup = sim_setup(part, {"d_A": d_A, "d_A_prime": 2.542, "d_B": d_A, "d_B_prime": 2.542, "x_AB": 0.0,
                             "x_A_prime_B_prime": 0.0})
    assert setup.drive == drive
    r = simulate(setup, tips="toppling")
    assert r.success, r.to_dict().get("reasons")


def test_drive_field_and_its_mirror():
    kw = dict(outline=[[0, 0], [10, 0], [10, 40], [0, 40]], com=[5, 20], mu_table=0.5, mu_tip=0.3)
    for d in ("symmetric", "any", "left-fixed", "right-fixed"):
        ccw = jawgen.Part(target_angle=30, gripper={"drive": d}, **kw)
        cw = jawgen.Part(target_angle=-30, gripper={"drive": d}, **kw)
        assert ccw.gripper.drive == cw.gripper.drive == d
        assert ccw.geometry.drive == d
        # the file's left jaw is the canonical right one
        assert cw.geometry.drive == canonical_drive(d, True)
    assert canonical_drive("left-fixed", True) == "right-fixed"
    with pytest.raises(PartError, match="gripper.drive"):
        jawgen.Part(target_angle=30, gripper={"drive": "both"}, **kw)


def test_cli_names_the_drive_and_rejects_a_bad_one(tmp_path):
    text = (PARTS / "videotape-lever.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("[gripper]", '[gripper]\ndrive = "sideways"') if "[gripper]" in text
                   else text + '\n[gripper]\ndrive = "sideways"\n')
    r = run_cli("analyze", bad)
    assert r.returncode == 2 and "gripper.drive" in r.stderr, r.stderr
    r = run_cli("analyze", PARTS / "videotape-lever.toml")
    assert r.returncode == 0 and "jaw drive: symmetric" in r.stdout + r.stderr
    r = run_cli("analyze", "--json", PARTS / "videotape-lever.toml")
    assert json.loads(r.stdout)["drive"] == "symmetric"


@pytest.mark.slow
def test_a_design_for_one_jaw_still_fails_with_coupled_jaws_where_the_analysis_says():
    """The quadrilateral's left-fixed pick (dA 7.49 mm, inside that drive's band, below the symmetric one):
    with coupled jaws the analysis rejects it (rolling at 0°) and the simulation fails too (the part turns the
    wrong way and jams); with the left jaw still both pass."""
    pytest.importorskip("mujoco")
    from jawgen.sim import simulate
    from jawgen.verify import sim_setup

    made = jawgen.Part(gripper={"drive": "left-fixed", "tip_radius": 0.0}, **QUAD)
    tips = {
        "d_A": 7.49,
        "d_A_prime": 2.542,
        "d_B": 7.49,
        "d_B_prime": 2.542,
        "x_AB": 0.0,
        "x_A_prime_B_prime": 0.0,
    }
    assert jawgen.toppling_verdict(made, 7.49, 2.542).ok
    coupled = jawgen.Part(gripper={"drive": "symmetric", "tip_radius": 0.0}, **QUAD)
    v = jawgen.toppling_verdict(coupled, 7.49, 2.542)
    assert not v.ok and v.criterion == "rolling"
    r = simulate(sim_setup(made, tips, drive="symmetric"), tips="toppling")
    assert not r.success and r.final_angle < 0                   # turned clockwise: the wrong way
    assert simulate(sim_setup(made, tips), tips="toppling").success
