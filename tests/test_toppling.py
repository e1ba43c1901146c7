"""Golden cases from the paper's lever (Sections 4 and 6, MECHANICS.md) and properties of the toppling
graph."""
import math
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import jawgen
from jawgen.mechanics import radius, toppling
from jawgen.mechanics.heights import disc_contact, pose, tip_contact
from jawgen.part import part_from_dict


def test_lever_pivots_and_kink_at_e6_landing(lever):
    g = lever.geometry
    rng = radius.toppling_range(g)
    landing = rng.landings[0]
    assert landing[1] == 5                                       # pivot moves v1 -> v6
    assert math.degrees(landing[0]) == pytest.approx(37.0, abs=0.1)
    # R(θ) has a kink there: its slope jumps
    a = landing[0]
    h = 1e-5
    R = radius.radius_function(g, [a - 2 * h, a - h, a + h, a + 2 * h])
    left, right = (R[1] - R[0]) / h, (R[3] - R[2]) / h
    assert abs(left - right) > 1.0                              # mm/rad
    assert math.degrees(rng.theta_t) == pytest.approx(72.4, abs=0.2)   # about v6 (MECHANICS: ~72°)
    assert rng.theta_t > a


def test_lever_A_switches_from_e2_to_e1_near_29deg(lever):
    g = lever.geometry
    th = np.radians(np.linspace(0, 36.9, 3691))
    c = tip_contact(pose(g, th), 20.0, "right")
    switch = np.degrees(th[np.flatnonzero(np.diff(c.edge))[0] + 1])
    assert c.edge[0] == 1 and c.edge[-1] == 0                    # e2 then e1 (0-based 1, 0)
    assert switch == pytest.approx(29.2, abs=0.3)


def test_lever_design_heights_feasible(lever):
    v = jawgen.toppling_verdict(lever, d_A=2.0, d_A_prime=0.9)
    assert v.ok, v.message
    res = jawgen.analyze(lever).to_dict()
    cand = [c for c in res["candidates"] if c["d_A_prime"] == pytest.approx(0.9)][0]
    assert any(lo <= 2.0 <= hi for lo, hi in cand["feasible_d_A"])


def test_lever_printed_heights_fail_rolling_before_37(lever):
    v = jawgen.toppling_verdict(lever, d_A=0.9, d_A_prime=2.0)
    assert not v.ok and v.criterion == "rolling"
    assert 30 < v.angle_deg < 37
    assert "e1" in v.message and v.edge == 1


def test_verdict_agrees_with_feasible_intervals(lever):
    g = lever.geometry
    td = radius.resolve_target(g)
    G = toppling.toppling_graph(g, 8.7, td)
    for h in np.linspace(1, 40, 79):
        inside = any(lo + 1e-6 < h < hi - 1e-6 for lo, hi in G.feasible)
        edge = any(abs(h - lo) < 1e-6 or abs(h - hi) < 1e-6 for lo, hi in G.feasible)
        if not edge:
            assert toppling.verdict(g, h, 8.7, td).ok == inside, h


def test_target_too_far_is_a_field_error(lever):
    with pytest.raises(jawgen.PartError) as e:
        jawgen.toppling_verdict(lever, 2.0, 0.9, target_angle_deg=140)
    assert e.value.field == "target_angle"


def test_bad_heights_are_field_errors(lever):
    with pytest.raises(jawgen.PartError) as e:
        jawgen.toppling_verdict(lever, -1.0, 0.9)
    assert e.value.field == "d_A"


def test_candidates_are_epsilon_above_left_vertices(lever):
    g = lever.geometry
    hs = [h for h, _ in toppling.candidate_heights(g)]
    assert hs[0] == pytest.approx(1.0)                           # ε above v1 on e6 (mm)
    assert any(h == pytest.approx(7.7 + 1.0) for h in hs)        # ε above v6 on e5


def test_round_tip_contact_moves_with_theta(lever):
    g = lever.geometry
    th = np.radians([0.0, 20.0])
    c = disc_contact(pose(g, th), 20.0, 1.0, "right")
    assert np.allclose(np.linalg.norm(c.centre - c.point, axis=1), 1.0)
    assert abs(c.point[0, 1] - c.point[1, 1]) > 0.05            # the true contact height changes


def test_jamming_blocks_low_tip_while_settling():
    # a tall thin part tipped past its unstable angle: with high tip friction a low toppling tip can jam
    p = jawgen.Part(outline=[[0, 0], [10, 0], [10, 40], [0, 40]], com=[5, 20], mu_table=0.5, mu_tip=0.8,
                    target_angle=60)
    g = p.geometry
    rng = radius.toppling_range(g)
    assert rng.theta_t < math.radians(60)
    G = toppling.toppling_graph(g, 1.0, math.radians(60))
    settling = (G.g < 0) & ~G.holds
    assert settling.any()
    assert np.isfinite(G.J[settling]).any()                     # some jamming window exists while settling


@settings(max_examples=40, deadline=None)
@given(st.floats(0.2, 0.95), st.floats(0.05, 0.8), st.floats(0.05, 0.8))
def test_box_rolling_window_monotone(frac, mu_b, mu_t):
    # a 20x30 box toppled at a fraction of its height: if a tip rolls it at the start, any higher tip on the
    # same edge does too (the window on the vertical edge is [H, top])
    p = jawgen.Part(outline=[[0, 0], [20, 0], [20, 30], [0, 30]], com=[10, 15], mu_table=mu_b, mu_tip=mu_t,
                    target_angle=20)
    g = p.geometry
    st_ = toppling.evaluate(g, [0.01], frac * 30, 1.0)
    if st_.rolls[0]:
        higher = toppling.evaluate(g, [0.01], min(frac * 30 + 2, 29.9), 1.0)
        assert higher.rolls[0]


# ---- verdict_ok_many: the array-wise verdict over heights --------------------------------------------------

try:  # tests/ may or may not be a package
    from .strategies import convex_parts
except ImportError:  # pragma: no cover
    from strategies import convex_parts


def _ok_many_agrees(g, hs, dAp, td, thetas, r, **mu):
    """verdict_ok_many against the scalar verdicts; returns the scalar verdicts' criteria (None where ok)."""
    many = toppling.verdict_ok_many(g, hs, dAp, td, thetas=thetas, tip_radius=r, **mu)
    vs = [toppling.verdict(g, h, dAp, td, thetas=thetas, tip_radius=r, **mu) for h in hs]
    assert many.shape == (len(hs),) and many.dtype == bool
    assert many.tolist() == [v.ok for v in vs], (dAp, r, mu)
    return [v.criterion for v in vs]


@pytest.mark.slow
@pytest.mark.parametrize("r", [0.0, 1.0])
def test_verdict_ok_many_matches_verdict_on_lever(lever, r):
    g = lever.geometry
    td = radius.resolve_target(g)
    th = toppling.theta_grid(g, td)
    hs = np.linspace(0.5, 40.0, 24)
    seen = set()
    for dAp in (8.7, 9.7, 10.3, 20.0):
        seen |= set(_ok_many_agrees(g, hs, dAp, td, th, r))
    seen |= set(_ok_many_agrees(g, hs, 10.3, td, th, r, mu_table=0.0, mu_tip=0.0))
    seen |= set(_ok_many_agrees(g, hs, 10.3, td, None, r, mu_table=0.6, mu_tip=0.4))   # default θ grid
    # some heights work, some fail in different ways
    assert None in seen and len(seen - {None}) >= 2
    assert toppling.verdict_ok_many(g, [], 8.7, td).shape == (0,)


@pytest.mark.slow
def test_verdict_ok_many_every_criterion():
    # single-θ grids on the lever and a tall box: every criterion is the one that fails for some height, and
    # the array-wise verdict agrees with the scalar one at every height, with point and round tips
    lever = jawgen.load_part(
        __import__("pathlib").Path(__file__).parents[1] / "parts" / "videotape-lever.toml"
    )
    box = jawgen.Part(outline=[[0, 0], [10, 0], [10, 40], [0, 40]], com=[5, 20], mu_table=0.5, mu_tip=0.8,
                      # pivot_slip is drive "any"'s criterion
                      target_angle=60, gripper={"drive": "any"})
    cases = [
        (lever, 3.83, 1.266, 0.0),
        (lever, 30.6, 1.266, 1.358),
        (lever, 30.6, 1.986, 1.358),
        (lever, 3.83, 0.0, 0.0),
        (box, 12.2, 1.527, 0.0),
        (box, 37.2, 0.745, 0.825),
        (box, 29.4, 1.05, 0.8246),
        (box, 37.2, 1.527, 0.825),
    ]
    seen = set()
    for part, dAp, theta, r in cases:
        g = part.geometry
        hs = np.linspace(0.01, 1.0, 30) * np.ptp(g.vertices[:, 1])
        seen |= set(_ok_many_agrees(g, hs, dAp, theta + 0.01, np.array([theta]), r))
    assert seen >= set(toppling.CRITERIA) | {None}, seen


@pytest.mark.slow
@settings(max_examples=12, deadline=None, derandomize=True, database=None)
@given(spec=convex_parts(), frac=st.floats(0.1, 0.9), radius_frac=st.sampled_from([0.0, 0.01, 0.03]))
def test_verdict_ok_many_matches_verdict_on_random_parts(spec, frac, radius_frac):
    try:
        part = jawgen.Part(outline=spec.vertices.tolist(), com=spec.com.tolist(), mu_table=spec.mu_table,
                           mu_tip=spec.mu_tip, units="mm", thickness=10.0, target_angle=1.0)
    except Exception:  # validation rejected the part
        return
    g = part.geometry
    rng = radius.toppling_range(g)
    td = min(rng.theta_n, 2 * np.pi) * 0.95
    th = toppling.theta_grid(g, td)[::3]
    top = np.ptp(g.vertices[:, 1])
    hs = np.linspace(0.02, 1.0, 16) * top
    for h_p, _ in toppling.candidate_heights(g)[:3] + [(frac * top, None)]:
        _ok_many_agrees(g, hs, h_p, td, th, radius_frac * g.size)


def test_height_margins_equal_the_scalar_margin_and_frames_change_nothing(lever):
    """height_margins (k heights at once) equals height_margin per height; evaluate and verdict give the same
    with a shared pose frame, a frame for another grid is ignored, and no frame outlives its caller."""
    from jawgen.mechanics import analysis

    a = analysis.analyze(lever)
    g = lever.geometry
    cand = next(c for c in a.candidates if c.feasible_d_A)
    hs = np.linspace(0.5, 40.0, 23)
    many = toppling.height_margins(cand.graph, hs)
    for h, row in zip(hs, many, strict=True):
        assert np.array_equal(row, toppling.height_margin(cand.graph, h))
    thetas = toppling.theta_grid(g, a.theta_d)
    frame = toppling.pose_frame(g, thetas)
    other = toppling.pose_frame(g, thetas[::2])
    for dA in (10.0, 14.0, 30.0):
        plain = toppling.verdict(g, dA, 9.3, a.theta_d, thetas=thetas, tip_radius=1.0)
        for fr in (frame, other):
            v = toppling.verdict(g, dA, 9.3, a.theta_d, thetas=thetas, tip_radius=1.0, frame=fr)
            assert (v.ok, v.criterion, v.angle_deg, v.margins) == (plain.ok, plain.criterion, plain.angle_deg,
                                                                    plain.margins)
    assert not hasattr(toppling, "_POSE_FRAMES"), (
        "a module-level frame cache is back: frames belong to the caller"
    )


# ---- issue 16.3: a suggestion in a failure message changes the criterion it names --------------------------

_CHANGES = ("raise A", "lower A", "lower A'", "reduce mu_tip")


def _cited_gap(st, crit, i):
    """What the failure message cites, as a gap that must shrink (mm; ds/dθ for closing): read off the
    state."""
    h = st.point_A[i, 1]
    if crit == "jamming":
        return st.jam_top[i] - h
    if crit == "rolling":
        return max(st.rolling_lo[i] - h, h - st.rolling_hi[i])
    return st.ds_dtheta[i]


def _scan_failures(part_dict):
    part = part_from_dict(part_dict, name="scan")
    an = jawgen.analyze(part)
    g = part.geometry
    for cand in an.candidates:
        top0 = float(np.nanmax(cand.graph.V[0]))
        for h in np.linspace(0.03, 0.97, 12) * top0:
            v = toppling.verdict(g, float(h), cand.d_A_prime * part.scale, an.theta_d)
            if not v.ok and v.criterion in ("rolling", "jamming", "closing"):
                yield g, float(h), cand.d_A_prime * part.scale, v


TRIANGLE = {"units": "mm", "thickness": 5, "outline": [[0, 0], [30, 0], [18, 40]], "com": [16, 13.333],
            "mu_table": 0.3, "mu_tip": 0.1, "epsilon": 0.5}


@pytest.mark.parametrize("target", [45.0, 82.2])
def test_every_suggestion_moves_its_criterion_the_right_way(target):
    """Each change a failure message suggests, applied at the failing angle, shrinks the gap the message cites
    (J_i minus A's height, A's distance from the rolling window, ds/dθ); each change it does not suggest does
    not."""
    n = 0
    for g, h, hp, v in _scan_failures({**TRIANGLE, "target_angle": target}):
        tail = v.message.rsplit("; ", 1)[-1]
        said = {c for c in _CHANGES if re.search(rf"(^|, | or ){re.escape(c)}(,| or |$)", tail)}
        st = toppling.evaluate(g, [math.radians(v.angle_deg)], h, hp)
        before = _cited_gap(st, v.criterion, 0)
        step = toppling.SUGGESTION_STEP * g.size
        trials = {"raise A": (h + step, hp, g.mu_tip), "lower A": (h - step, hp, g.mu_tip),
                  "lower A'": (h, hp - step, g.mu_tip), "reduce mu_tip": (h, hp, g.mu_tip / 2)}
        for change in said:
            a, ap, mu = trials[change]
            after = toppling.evaluate(g, [math.radians(v.angle_deg)], a, ap, mu_tip=mu)
            still = after.failures()[v.criterion][0]
            assert not still or _cited_gap(after, v.criterion, 0) < before, (v.message, change)
            n += 1
        offered = {
            "rolling": _CHANGES,
            "jamming": ("raise A", "reduce mu_tip"),
            "closing": ("raise A", "lower A"),
        }
        for change in set(offered[v.criterion]) - said:
            if change in ("raise A", "lower A") and said & {"raise A", "lower A"}:
                continue                               # only the better of two opposite changes is said
            a, ap, mu = trials[change]
            if min(a, ap) <= 0:
                continue
            after = toppling.evaluate(g, [math.radians(v.angle_deg)], a, ap, mu_tip=mu)
            assert (
                after.failures()[v.criterion][0] and not _cited_gap(after, v.criterion, 0) < before - 1e-9
            ), (v.message, change)
    assert n > 0


BOX = {"units": "mm", "thickness": 5, "outline": [[0, 0], [10, 0], [10, 40], [0, 40]], "com": [5, 20],
       "mu_table": 0.5}


def test_jamming_advice_leaves_out_a_friction_it_does_not_depend_on():
    """Issue 16.3: "J_2 = 39.42 mm; raise A or reduce mu_tip", but J_2 does not move when mu_tip is halved."""
    jams = [(g, h, hp, v) for g, h, hp, v in _scan_failures({**TRIANGLE, "target_angle": 82.2})
            if v.criterion == "jamming"]
    assert jams
    g, h, hp, v = jams[0]
    th = [math.radians(v.angle_deg)]
    J = toppling.evaluate(g, th, h, hp).jam_top[0]
    assert toppling.evaluate(g, th, h, hp, mu_tip=g.mu_tip / 4).jam_top[0] == pytest.approx(J, abs=1e-6)
    assert v.message.endswith("; raise A")


@pytest.mark.parametrize("mu_tip, target", [(0.5, 60.0), (0.8, 60.0)])
def test_jamming_advice_names_mu_tip_only_where_the_jamming_height_depends_on_it(mu_tip, target):
    """Issue 16.3 on a box: the advice names mu_tip iff J_i moves down with it at the failing angle."""
    jams = [(g, h, hp, v) for g, h, hp, v in _scan_failures({**BOX, "mu_tip": mu_tip, "target_angle": target})
            if v.criterion == "jamming"]
    assert jams
    for g, h, hp, v in jams:
        th = [math.radians(v.angle_deg)]
        J = toppling.evaluate(g, th, h, hp).jam_top[0]
        J_half = toppling.evaluate(g, th, h, hp, mu_tip=g.mu_tip * toppling.SUGGESTION_MU_FACTOR).jam_top[0]
        assert ("reduce mu_tip" in v.message) == (J_half < J - 1e-9), (v.message, J, J_half)


#: a random pentagon (bench/bench_drive.py's generator, seed 17) whose rolling window closes over A just
#: before θd
STOP_SHORT = dict(outline=[[0.0, 0.0], [5.94221641508195, 0.0], [12.143173261839735, 2.311997352731698],
                           [2.440375616433586, 26.181556286330835], [-10.36212958136798, 12.134530872684621]],
                  com=[3.0667708283854713, 12.66159563602833], mu_table=0.28979285139326927,
                  mu_tip=0.23484116701465887, target_angle=8.162590029892103, units="mm", thickness=10.0)


def test_toppling_criteria_stop_short_of_the_target_by_the_angle_tolerance():
    """From θd − angle_tol on, the early-touch test lets B and B' touch and take over, so the toppling
    criteria are judged on [0, θd − angle_tol]: a height whose rolling fails only at 7.86° (θd 8.16°) passes
    with the default
    0.5° and fails when the tolerance is (nearly) zero, as it did when the grid ran to θd."""
    def part(tol):
        return jawgen.Part(gripper={"drive": "any", "tip_radius": 0.0, "angle_tol_deg": tol}, **STOP_SHORT)
    g = part(0.5).geometry
    th = toppling.theta_grid(g, math.radians(STOP_SHORT["target_angle"]))
    assert th[-1] == pytest.approx(math.radians(STOP_SHORT["target_angle"] - 0.5), abs=1e-12)
    assert jawgen.toppling_verdict(part(0.5), 9.3943, 0.052829).ok
    v = jawgen.toppling_verdict(part(1e-6), 9.3943, 0.052829)
    assert not v.ok and v.criterion == "rolling" and STOP_SHORT["target_angle"] - 0.5 < v.angle_deg
    wide = jawgen.toppling_verdict(part(1.0), 9.3943, 0.052829)       # a larger tolerance stops earlier still
    assert wide.ok


#: a random octagon of bench/bench_drive.py's generator (seed 11), toppled past θt = 7.668° to 14.988°
#: (settling)
SETTLE = dict(outline=[[0.0, 0.0], [16.9949, 0.0], [26.3709, 9.2581], [38.5064, 29.9072], [4.3469, 45.4489],
                       [-22.983, 23.2856], [-17.8904, 16.7365], [-8.036, 6.5095]], com=[3.5069, 26.0473],
              mu_table=0.2529, mu_tip=0.2795, target_angle=14.988, units="mm", thickness=10.0)


def test_settling_part_that_may_jam_or_be_driven_on_is_rejected_as_ambiguous():
    """Just past θt (g < 0 by 0.012 mm) friction still holds the part back: the driven mode needs A to push
    (a > 0), so the part may jam (C, A' and a braking A balance gravity) AND the jaws may drive it on (the
    driven mode balances too).  Quasi-static analysis cannot say which motion happens, and in the MuJoCo sweep
    such designs are fragile (docs/mechanics.md §6: 6 of 14 reached θd), so jamming fails there, with the
    ambiguity in the message.  The LP oracle (tests/oracle.py, independent of jawgen) finds both balances at
    that sample: the rejection is the ambiguity, not an error of the closed form."""
    try:
        from . import oracle
    except ImportError:  # pragma: no cover
        import oracle
    part = jawgen.Part(gripper={"drive": "any", "tip_radius": 0.0}, **SETTLE)
    g = part.geometry
    td = math.radians(SETTLE["target_angle"])
    th = toppling.theta_grid(g, td)
    st_ = toppling.evaluate(g, th, 3.598, 0.0618)
    jam = st_.failures()["jamming"]
    assert jam.sum() == 1 and math.degrees(th[jam][0]) == pytest.approx(7.694, abs=0.01)
    i = int(np.flatnonzero(jam)[0])
    assert st_.g[i] < 0 and st_.jams[i] and st_.rolls[i] and not st_.holds[i]
    lp = oracle.evaluate_sample(g.vertices, g.com, g.mu_table, g.mu_tip, th[i], 3.598, 0.0618, a_cone="slip")
    assert lp.g < 0 and lp.jams and lp.jam_possible.value and not lp.holds.value     # a jamming balance
    assert lp.rolls.value and lp.rolls.forces["a"] > 0          # and the driven one: A pushes the part on
    v = jawgen.toppling_verdict(part, 3.598, 0.0618)
    assert not v.ok and v.criterion == "jamming" and v.angle_deg == pytest.approx(7.694, abs=0.01)
    assert "ambiguous: the driven mode balances too" in v.message, v.message
    assert not toppling.verdict_ok_many(g, [3.598], 0.0618, td)[0]
    assert not any(lo < 3.598 < hi for lo, hi in toppling.toppling_graph(g, 0.0618, td).feasible)
    # the message names the ambiguity iff the driven mode balances at the failing sample: on the box every
    # first jamming sample is just past θt (ambiguous); from a later sample with no driven balance it is plain
    plain_seen = False
    for gb, h, hp, vb in _scan_failures({**BOX, "mu_tip": 0.8, "target_angle": 60.0}):
        if vb.criterion != "jamming":
            continue
        at = toppling.evaluate(gb, [math.radians(vb.angle_deg)], h, hp)
        assert ("ambiguous" in vb.message) == bool(at.rolls[0]), vb.message
        thb = toppling.theta_grid(gb, math.radians(60.0))
        stb = toppling.evaluate(gb, thb, h, hp)
        plain = np.flatnonzero(stb.failures()["jamming"] & ~stb.rolls)
        if plain.size and not plain_seen:
            later = toppling.verdict(gb, h, hp, math.radians(60.0), thetas=thb[plain[0]:])
            assert later.criterion == "jamming" and "ambiguous" not in later.message, later.message
            plain_seen = True
    assert plain_seen


@pytest.mark.slow
def test_settling_part_that_may_jam_or_be_driven_on_sim():
    """One of the two motions of the ambiguous sample above: here coupled jaws topple the part to θd with C on
    the table (in the verify sweep 8 of 14 such designs did not: docs/mechanics.md §6)."""
    pytest.importorskip("mujoco")
    from jawgen.sim import simulate
    from jawgen.verify import sim_setup

    part = jawgen.Part(gripper={"drive": "any", "tip_radius": 0.0}, **SETTLE)
    tips = {"d_A": 3.598, "d_A_prime": 0.0618, "d_B": 3.598, "d_B_prime": 0.0618, "x_AB": 0.0,
            "x_A_prime_B_prime": 0.0}
    r = simulate(sim_setup(part, tips), tips="toppling")
    assert r.success, r.to_dict().get("reasons")


#: a random pentagon of bench/bench_drive.py's generator (seed 11), toppled past θt = 8.144° to 66.335°
#: (settling)
AHEAD = dict(outline=[[0.0, 0.0], [15.2194, 0.0], [51.1829, 7.8], [47.9268, 14.0055], [-1.2122, 57.8969]],
             com=[5.9673, 41.6969], mu_table=0.5646, mu_tip=0.3033, target_angle=66.335, units="mm",
             thickness=10.0)


def test_settling_part_held_by_c_and_a_prime_that_turns_ahead_of_a_passes():
    """At 8.19° (just past θt, g = −0.035 mm) C and A' could hold the part, so it was judged as driven, and
    the driven mode does not balance ("rolling fails … at 8.19°" while settling).  But the kept motion
    balances with A pulling: gravity turns the part faster than the jaws, so it turns ahead of A — it
    settles, as the phase expects.  The LP oracle agrees on every predicate (holds, not rolls, ahead with a
    pull > 0); the height is accepted, and the coupled-jaw simulation reaches θd (test_..._ahead_sim)."""
    try:
        from . import oracle
    except ImportError:  # pragma: no cover
        import oracle
    part = jawgen.Part(gripper={"drive": "any", "tip_radius": 0.0}, **AHEAD)
    g = part.geometry
    td = math.radians(AHEAD["target_angle"])
    th = toppling.theta_grid(g, td)
    st_ = toppling.evaluate(g, th, 2.316, 0.0725)
    # the rule before 2026-12-22
    old = st_.found_A & st_.found_A_prime & (st_.g <= 0) & st_.holds & ~st_.rolls
    assert old.sum() == 1 and math.degrees(th[old][0]) == pytest.approx(8.192, abs=0.01)
    i = int(np.flatnonzero(old)[0])
    assert st_.ahead[i] and not st_.failures()["rolling"].any()
    lp = oracle.evaluate_sample(g.vertices, g.com, g.mu_table, g.mu_tip, th[i], 2.316, 0.0725, a_cone="slip",
                                predicates=("rolls", "holds", "ahead"))
    assert lp.g < 0 and lp.holds.value and not lp.rolls.value and lp.ahead.value and lp.ahead.forces["a"] > 0
    assert jawgen.toppling_verdict(part, 2.316, 0.0725).ok
    assert toppling.verdict_ok_many(g, [2.316], 0.0725, td)[0]
    assert any(lo < 2.316 < hi for lo, hi in toppling.toppling_graph(g, 0.0725, td).feasible)


@pytest.mark.slow
def test_settling_part_held_by_c_and_a_prime_that_turns_ahead_of_a_passes_sim():
    pytest.importorskip("mujoco")
    from jawgen.sim import simulate
    from jawgen.verify import sim_setup

    part = jawgen.Part(gripper={"drive": "any", "tip_radius": 0.0}, **AHEAD)
    tips = {"d_A": 2.316, "d_A_prime": 0.0725, "d_B": 2.316, "d_B_prime": 0.0725, "x_AB": 0.0,
            "x_A_prime_B_prime": 0.0}
    r = simulate(sim_setup(part, tips), tips="toppling")
    assert r.success, r.to_dict().get("reasons")
