"""Unit tests of the brute-force LP oracle (tests/oracle.py) on cases solved by hand, and of its LP encoding
against direct linear algebra (no LP) on random parts."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

try:
    from . import oracle
    from .strategies import convex_parts, sample_poses
except ImportError:
    import oracle
    from strategies import convex_parts, sample_poses

SQUARE = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]])
SQUARE_COM = np.array([1.0, 1.0])


# ------------------------------------------------------------------------------------------------------------
# geometry
# ------------------------------------------------------------------------------------------------------------
def test_square_pivots_and_toppling_angles():
    # each side lands after a quarter turn; v4, v3, v2 take over as pivot (left end of the landed edge)
    sched = oracle.pivot_schedule(SQUARE)
    assert [s[0] for s in sched] == [1, 4, 3, 2]
    assert np.allclose([s[2] for s in sched], [math.pi / 2, math.pi, 3 * math.pi / 2, 2 * math.pi])
    ang = oracle.toppling_angles(SQUARE, SQUARE_COM)
    assert ang["theta_t"] == pytest.approx(math.pi / 4)
    assert ang["theta_n"] == pytest.approx(math.pi / 2)
    # brute-force pose: at exactly 90 deg v1 and v4 tie as lowest; the left-most (v4) is the pivot
    assert oracle.pose(SQUARE, SQUARE_COM, math.pi / 2).pivot == 4
    p = oracle.pose(SQUARE, SQUARE_COM, math.radians(100))
    assert p.pivot == 4 and np.allclose(p.vertices[3], 0.0)
    # COM - v4 = (1, -1) in the canonical frame, rotated by 100 deg: x = cos 100 + sin 100
    assert p.g == pytest.approx(math.cos(math.radians(100)) + math.sin(math.radians(100)))


def test_obtuse_triangle_rolls_over_a_landing_before_theta_t():
    # v1 = (0,0), v2 = (4,0), v3 = (-3,1), COM (0.3, 0.3).  e3 = v3 -> v1 lands at atan(1/3) = 18.43 deg (v3
    # becomes the pivot, still rolling: g about v1 would vanish only at 45 deg).  About v3 the COM offset is
    # (3.3, -0.7), so g = 0 at 90 deg + atan(0.7/3.3).  e2 = v2 -> v3 (direction 180 - atan(1/7)) lands at 180
    # + atan(1/7); then the COM is 7.07 - 3.37 cos(...) right of v2: stable, theta_n.
    tri = np.array([[0.0, 0.0], [4.0, 0.0], [-3.0, 1.0]])
    com = np.array([0.3, 0.3])
    ang = oracle.toppling_angles(tri, com)
    assert ang["landings"] == pytest.approx([math.atan(1 / 3)])
    assert ang["theta_t"] == pytest.approx(math.pi / 2 + math.atan(0.7 / 3.3))
    assert ang["theta_n"] == pytest.approx(math.pi + math.atan(1 / 7))
    assert oracle.pose(tri, com, math.radians(18)).pivot == 1
    assert oracle.pose(tri, com, math.radians(19)).pivot == 3


def test_square_contacts_at_60_degrees():
    # at 60 deg: right chain e1 (z 0..1.732), e2 (1.732..2.732); left chain e3 (2.732..1), e4 (1..0)
    p = oracle.pose(SQUARE, SQUARE_COM, math.radians(60))
    s3 = math.sqrt(3)
    assert p.top == pytest.approx(1 + s3)
    cA = oracle.boundary_contact(p, 1.0, "right")
    assert cA.edge == 1 and np.allclose(cA.point, [1 / s3, 1.0])
    cA = oracle.boundary_contact(p, 2.0, "right")
    # e2 runs from (1, 1.732) in direction 150 deg
    assert cA.edge == 2 and np.allclose(cA.point, [1 - (2 - s3) * s3, 2.0])
    assert cA.phi == pytest.approx(math.radians(150))
    cAp = oracle.boundary_contact(p, 0.5, "left")
    assert cAp.edge == 4 and np.allclose(cAp.point, [-0.5 * s3, 0.5])
    assert np.allclose(cAp.normal, [0.5, s3 / 2])      # inward: (cos 60, sin 60)
    assert oracle.boundary_contact(p, 2.0, "left").edge == 3
    assert oracle.boundary_contact(p, 2.8, "right") is None
    r = oracle.evaluate_sample(SQUARE, SQUARE_COM, 0.3, 0.3, math.radians(60), 2.8, 0.5)
    assert r.edge_A is None and r.rolls is None and r.holds is None and r.jams is None


# ------------------------------------------------------------------------------------------------------------
# statics, frictionless square (solved on paper)
# ------------------------------------------------------------------------------------------------------------
# Square of side 2, COM at its centre, mu = 0, rotated by theta < 90 deg about v1.  A on e2 at height dA
# pushes along
# -(cos th, sin th); A' on e4 at height dA' pushes along (cos th, sin th); the table pushes straight up.
# Fx: a = a'.  Fz: c = 1.  Moments about C: the A force at distance s = (dA - 2 sin th)/cos th along e2 from
# v2 has moment a*s; the A' force at distance q = dA'/cos th along e4 from C has moment -a'*q; gravity -g with
# g = cos th - sin th.  So a = g cos th / (dA - dA' - 2 sin th).
def _square_a(theta, dA, dAp):
    return math.cos(theta) * (math.cos(theta) - math.sin(theta)) / (dA - dAp - 2 * math.sin(theta))


@pytest.mark.parametrize("theta_deg,dA,dAp,expect", [
    (10, 1.0, 0.5, True),    # dA - dA' = 0.5 > 2 sin 10 = 0.347
    (10, 1.0, 0.7, False),   # 0.3 < 0.347: a would be negative
    (30, 1.9, 0.3, True),    # 1.6 > 1.0
    (30, 1.5, 0.6, False),   # 0.9 < 1.0
])
def test_frictionless_square_rolling(theta_deg, dA, dAp, expect):
    th = math.radians(theta_deg)
    r = oracle.evaluate_sample(SQUARE, SQUARE_COM, 0.0, 0.0, th, dA, dAp)
    assert r.edge_A == 2 and r.edge_A_prime == 4 and r.pivot == 1
    assert r.g == pytest.approx(math.cos(th) - math.sin(th))
    assert r.a_prime_generators == ("ccw",)             # A' is left of C
    assert r.rolls.value is expect
    assert (r.rolls.margin > 0) is expect
    if expect:
        a = _square_a(th, dA, dAp)
        f = r.rolls.forces
        assert f["a"] == pytest.approx(a, rel=1e-7)
        assert f["a_prime_ccw"] == pytest.approx(a, rel=1e-7)
        assert f["c"] == pytest.approx(1.0, rel=1e-7)
    assert r.holds.value is False                      # mu = 0: C and A' cannot resist a gravity moment


@pytest.mark.parametrize("dA,expect", [(2.0, True), (2.2, True), (2.3, False), (2.6, False)])
def test_frictionless_square_jamming(dA, expect):
    # settling at 60 deg (g = 0.5 - 0.866 < 0), A' on e4 at 0.5; the A force brakes iff dA < dA' + 2 sin 60 =
    # 2.232
    th = math.radians(60)
    r = oracle.evaluate_sample(SQUARE, SQUARE_COM, 0.0, 0.0, th, dA, 0.5)
    assert r.g < 0 and r.edge_A == 2 and r.edge_A_prime == 4
    assert r.holds.value is False
    assert r.jam_possible.value is expect and r.jams is expect
    if expect:
        assert r.jam_possible.forces["a"] == pytest.approx(_square_a(th, dA, 0.5), rel=1e-7)


# ------------------------------------------------------------------------------------------------------------
# statics with friction: holding the settling square (solved on paper)
# ------------------------------------------------------------------------------------------------------------
# A' on e4 at height h, distance q = h / cos th from C along e4, with normal force N along n' = (cos th, sin
# th) and tangential force T along t' = (-sin th, cos th).  Both the table force (at C) and T (along a line
# through C) have no moment about C, so moments give N q = -g.  Forces: N cos th - T sin th - c sin ab = 0 and
# N sin th + T cos th + c cos ab = 1, two linear equations in (T, c).  Held iff c >= 0 and |T| <= mu_tip N.
def _square_hold(theta, h, mu_table, mu_tip):
    g = math.cos(theta) - math.sin(theta)
    q = h / math.cos(theta)
    N = -g / q
    ab = math.atan(mu_table)
    M = np.array([[-math.sin(theta), -math.sin(ab)], [math.cos(theta), math.cos(ab)]])
    T, c = np.linalg.solve(M, [-N * math.cos(theta), 1 - N * math.sin(theta)])
    return N, T, c


@pytest.mark.parametrize("theta_deg,h,mu_table,mu_tip", [
    (60, 0.5, 0.3, 0.2), (60, 0.5, 0.3, 0.8), (60, 0.9, 0.5, 0.6), (70, 0.3, 0.1, 0.7), (80, 0.3, 0.8, 0.3),
    (55, 0.2, 0.4, 0.05), (65, 0.6, 0.05, 0.5),
])
def test_square_held_by_table_and_constraining_tip(theta_deg, h, mu_table, mu_tip):
    th = math.radians(theta_deg)
    N, T, c = _square_hold(th, h, mu_table, mu_tip)
    expect = bool(c >= 0 and abs(T) <= mu_tip * N)
    slack = min(c, mu_tip * N - abs(T))
    assert abs(slack) > 1e-3, "hand case too close to its boundary"
    r = oracle.evaluate_sample(SQUARE, SQUARE_COM, mu_table, mu_tip, th, 1.0, h)
    assert r.edge_A_prime == 4
    assert r.holds.value is expect
    if expect:
        f = r.holds.forces
        # the two cone generators (n' rotated by +-at, unit) recombine into N and T
        at = math.atan(mu_tip)
        n_lp = (f["a_prime_ccw"] + f["a_prime_cw"]) * math.cos(at)
        t_lp = (f["a_prime_ccw"] - f["a_prime_cw"]) * math.sin(at)
        assert n_lp == pytest.approx(N, rel=1e-7) and t_lp == pytest.approx(T, rel=1e-6, abs=1e-9)
        assert f["c"] == pytest.approx(c, rel=1e-7)


def test_hold_cases_cover_both_verdicts():
    cases = [(60, 0.5, 0.3, 0.2), (60, 0.5, 0.3, 0.8), (70, 0.3, 0.1, 0.7), (55, 0.2, 0.4, 0.05)]
    verdicts = set()
    for th, h, mb, mt in cases:
        N, T, c = _square_hold(math.radians(th), h, mb, mt)
        verdicts.add(c >= 0 and abs(T) <= mt * N)
    assert verdicts == {True, False}


# ------------------------------------------------------------------------------------------------------------
# the A' cone edge follows the sign of x'
# ------------------------------------------------------------------------------------------------------------
def test_constraining_tip_cone_edge_follows_sign_of_x():
    tri = np.array([[0.0, 0.0], [4.0, 0.0], [1.0, 3.0]])
    com = np.array([1.5, 1.0])
    r = oracle.evaluate_sample(tri, com, 0.3, 0.2, math.radians(5), 1.5, 1.0)
    assert r.edge_A_prime == 3 and r.x_A_prime > 0 and r.a_prime_generators == ("cw",)
    r = oracle.evaluate_sample(tri, com, 0.3, 0.2, math.radians(30), 1.5, 1.0)
    assert r.x_A_prime < 0 and r.a_prime_generators == ("ccw",)
    # e3 vertical (theta = atan(1/3)): A' exactly above C, both cone edges
    r = oracle.evaluate_sample(tri, com, 0.3, 0.2, math.atan2(1.0, 3.0), 1.5, 1.0)
    assert abs(r.x_A_prime) < 1e-12 and r.a_prime_generators == ("ccw", "cw")


def test_toppling_tip_cone_edge_rule():
    # brief's rule: A always on the ccw cone edge.  Diagnostic "slip" rule: by the sign of x_A (like A').
    # Thin triangle leaning left: at 20 deg the top of e2 is left of C (x_A < 0).
    tri = np.array([[0.0, 0.0], [49.22, 0.0], [-104.38, 128.09]])
    com = np.array([36.78, 5.28])
    th, dA, dAp = math.radians(20), 60.0, 50.0
    r = oracle.evaluate_sample(tri, com, 0.5, 0.43, th, dA, dAp)
    assert r.edge_A == 2 and r.x_A < 0 and r.a_generators == ("ccw",)
    s = oracle.evaluate_sample(tri, com, 0.5, 0.43, th, dA, dAp, a_cone="slip")
    assert s.a_generators == ("cw",)
    s = oracle.evaluate_sample(tri, com, 0.5, 0.43, th, 5.0, dAp, a_cone="slip")
    assert s.x_A > 0 and s.a_generators == ("ccw",)
    # with mu_tip = 0 both rules give the same force, hence the same verdicts
    r0 = oracle.evaluate_sample(tri, com, 0.5, 0.0, th, dA, dAp)
    s0 = oracle.evaluate_sample(tri, com, 0.5, 0.0, th, dA, dAp, a_cone="slip")
    assert (r0.rolls.value, r0.jam_possible.value) == (s0.rolls.value, s0.jam_possible.value)


# ------------------------------------------------------------------------------------------------------------
# the LP encoding against direct linear algebra on random parts
# ------------------------------------------------------------------------------------------------------------
def _generators(part, r):
    """Unit force generators [F_x, F_z, M] (moment about C) of the sample, recomputed from the brief."""
    at, ab = math.atan(part.mu_tip), math.atan(part.mu_table)

    def col(ang, pt):
        u = np.array([math.cos(ang), math.sin(ang)])
        return np.array([u[0], u[1], pt[0] * u[1] - pt[1] * u[0]])

    A, Ap = r.contact_A, r.contact_A_prime
    return {
        "A": col(A.phi + math.pi / 2 + at, A.point),
        "ccw": col(Ap.phi + math.pi / 2 + at, Ap.point),
        "cw": col(Ap.phi + math.pi / 2 - at, Ap.point),
        "C": np.array([-math.sin(ab), math.cos(ab), 0.0]),
        "rhs": np.array([0.0, 1.0, r.g]),  # minus gravity: (0, +1) and moment +g
    }


def _direct(part, r):
    """(rolls, holds, jam_possible, min |decisive quantity|) by solving the 3x3 systems directly."""
    G = _generators(part, r)
    ap = G["ccw"] if r.a_prime_generators == ("ccw",) else G["cw"]
    x = np.linalg.solve(np.column_stack([G["A"], ap, G["C"]]), G["rhs"])
    rolls = bool(np.all(x > 0))
    y = np.linalg.solve(np.column_stack([G["ccw"], G["cw"], G["C"]]), G["rhs"])
    holds = bool(np.all(y >= 0))
    # jam: a >= 0 free parameter, (ccw, cw, c)(a) = y - a * z must stay >= 0 for some a > 0
    z = np.linalg.solve(np.column_stack([G["ccw"], G["cw"], G["C"]]), G["A"])
    lo, hi = 0.0, math.inf
    for yi, zi in zip(y, z, strict=True):
        if zi > 0:
            hi = min(hi, yi / zi)
        elif zi < 0:
            lo = max(lo, yi / zi)
        elif yi < 0:
            hi = -1.0
    jam = bool(hi > lo and hi > 0)
    scale = 1 + np.abs(x).max() + np.abs(y).max()
    close = min(np.abs(x).min(), np.abs(y).min(), abs(hi - lo) if np.isfinite(hi) else math.inf) / scale
    return rolls, holds, jam, close


@pytest.mark.slow
def test_lp_verdicts_match_direct_linear_algebra():
    """On random parts and samples with a single A' cone edge, rolls / holds / jam_possible from the LP equal
    the sign tests of the directly solved 3x3 systems; samples whose decisive quantity is within 1e-7 of zero
    are skipped (and counted)."""
    stats = {"compared": 0, "near_boundary": 0, "rolls": 0, "holds": 0, "jam": 0}

    @settings(max_examples=60, deadline=None, derandomize=True, database=None,
              suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow])
    @given(part=convex_parts(), seed=st.integers(0, 2**32 - 1))
    def run(part, seed):
        rng = np.random.default_rng(seed)
        for _phase, th, dA, dAp in sample_poses(part, rng, 3, 3, above_top_fraction=0.0):
            r = oracle.evaluate_sample(part.vertices, part.com, part.mu_table, part.mu_tip, th, dA, dAp)
            if r.contact_A is None or r.contact_A_prime is None or len(r.a_prime_generators) != 1:
                continue
            rolls, holds, jam, close = _direct(part, r)
            if close < 1e-7:
                stats["near_boundary"] += 1
                continue
            sample = (part.as_dict(), th, dA, dAp)
            assert r.rolls.value is rolls, sample
            assert r.holds.value is holds, sample
            assert r.jam_possible.value is jam, sample
            stats["compared"] += 1
            stats["rolls"] += rolls
            stats["holds"] += holds
            stats["jam"] += jam

    run()
    print("LP vs direct linear algebra:", stats)
    assert stats["compared"] >= 300
    for key in ("rolls", "holds", "jam"):  # both verdicts occur
        assert 0 < stats[key] < stats["compared"], key
