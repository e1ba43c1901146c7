"""The closed-form toppling mechanics (jawgen.mechanics.toppling.evaluate) against the independent brute-force
LP oracle (tests/oracle.py) on random convex parts (jawgen issue 2, "Tests that must exist").

One test run draws N_PARTS random parts (tests/strategies.py; hypothesis, derandomized so the run is
reproducible) and, for each, N_ROLLING angles in the rolling phase (g > 0) and N_SETTLING in the settling
phase (g < 0), each with random tip heights dA, dA' (mm) within the part (a few above its top).  At each
sample it compares

* the pose: pivot vertex and g = x_COM - x_C;
* the contacts: which edge A and A' touch (or none above the part's top) and the contact points;
* rolling phase: `rolls` (the intended driven mode is force-consistent);
* settling phase: `jams` (= a braking A force is possible and C with A' alone cannot hold the part);
* every phase: `holds` (C and A' alone hold the part);
* settling phase: the `rolling` verdict (C and A' hold the part, the driven mode does not balance and the part
  does not turn ahead of A: the kept motion balances with A pulling, oracle predicate `ahead`), and the
  `jamming` verdict (the part may jam — also where the driven mode balances too: the motion is not unique
  there, so the verdict stays conservative, docs/mechanics.md §6; those ambiguous samples are counted);
* the window bounds: just inside / just outside rolling_lo, rolling_hi (rolling phase) and jam_top (settling)
  the LP verdict must flip, wherever the bound lies strictly inside the contact edge's height range.

Samples within BOUNDARY (1e-9, relative to the part's diameter) of a verdict boundary are excluded and
counted:
|dA - rolling_lo|, |dA - rolling_hi|, |dA - jam_top|, a contact within BOUNDARY of a vertex, |x_A'| or |x_A|
below BOUNDARY (the A' cone edge, and under the "slip" diagnostic the A cone edge, switch there), or an
oracle signed margin (smallest normalised force of the best balance) below BOUNDARY in magnitude for the
predicate being compared (the closed form gives no window for `holds`, nor for the lower end of the jamming
window). The printed table quotes agreements, disagreements and exclusions per check; disagreements are
printed with the full sample (part, theta, heights) so they can be reproduced with oracle.evaluate_sample.
"""

import math
import os
import time
from collections import Counter, defaultdict

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

try:
    from . import oracle
    from .strategies import PartSpec, convex_parts, sample_poses
except ImportError:
    import oracle
    from strategies import PartSpec, convex_parts, sample_poses

N_PARTS = 200
N_ROLLING = 12
N_SETTLING = 7
BOUNDARY = 1e-9     #: exclusion distance, relative to the part's diameter
GEOM_TOL = 1e-9     #: g and contact points must agree to this, relative to the part's diameter
FLIP_STEP = 1e-6    #: window-bound check: probe the LP this far (relative) inside and outside the bound
MIN_ROLLS_AGREE = 2000
MIN_JAMS_AGREE = 1000
#: Cone edge of the A force in the oracle.  "slip" (the physics, docs/mechanics.md): the part slips past A at
#: θ̇·x_A/sin φ, so A's friction lies on the counter-clockwise cone edge where A is right of C and on the
#: clockwise edge where A is left of C (this happens on random parts, e.g. a contact on an edge leaning over
#: C).  "ccw" (always n + α_t, the paper's fl, valid only for x_A > 0) can be selected with
#: JAWGEN_ORACLE_A_CONE=ccw for diagnosis: it disagrees exactly on the samples with x_A < 0.
A_CONE = os.environ.get("JAWGEN_ORACLE_A_CONE", "slip")


class Tally:
    """Agreement counts per check, exclusion reasons, disagreement samples."""

    def __init__(self):
        self.agree = Counter()
        self.disagree = Counter()
        self.excluded = defaultdict(Counter)
        self.truths = defaultdict(Counter)
        self.samples = defaultdict(list)
        self.notes = Counter()
        self.rejected = []

    def check(self, name, ok, sample, truth=None):
        if ok:
            self.agree[name] += 1
            if truth is not None:
                self.truths[name][bool(truth)] += 1
        else:
            self.disagree[name] += 1
            if len(self.samples[name]) < 5:
                self.samples[name].append(sample)

    def exclude(self, name, reasons):
        for r in reasons:
            self.excluded[name][r] += 1
        self.excluded[name]["(samples)"] += 1

    def report(self) -> str:
        names = sorted(set(self.agree) | set(self.disagree) | set(self.excluded))
        lines = [
            f"{'check':<22}{'agree':>8}{'disagree':>10}{'excluded':>10}   true/false   exclusion reasons"
        ]
        for nm in names:
            ex = self.excluded.get(nm, Counter())
            reasons = ", ".join(f"{k}: {v}" for k, v in sorted(ex.items()) if k != "(samples)")
            tf = self.truths.get(nm)
            tfs = f"{tf[True]}/{tf[False]}" if tf else ""
            lines.append(
                f"{nm:<22}{self.agree[nm]:>8}{self.disagree[nm]:>10}{ex['(samples)']:>10}   {tfs:<12} "
                f"{reasons}"
            )
        for k, v in sorted(self.notes.items()):
            lines.append(f"  {k}: {v}")
        for smp in self.rejected[:5]:
            lines.append(f"REJECTED PART: {smp}")
        for nm, smp in self.samples.items():
            for s in smp:
                lines.append(f"DISAGREEMENT {nm}: {s}")
        return "\n".join(lines)


#: the jaw drives compared (`[gripper] drive`); each part is compared under one of them, in turn by its seed
DRIVES = ("any", "symmetric", "left-fixed", "right-fixed")
#: C's speed (per unit jaw speed, relative to the part's diameter) below which the table's cone edge is
#: ambiguous
STILL_EXCLUDE = 1e-6


def _make_part(jawgen, spec: PartSpec, drive: str = "any"):
    kw = dict(outline=spec.vertices.tolist(), com=spec.com.tolist(), units="mm", thickness=10.0,
              mu_table=spec.mu_table, mu_tip=spec.mu_tip, gripper={"drive": drive})
    try:
        return jawgen.Part(target_angle=1.0, **kw), None
    except Exception as exc:  # validation rejected the part: report it, do not compare
        return None, f"{type(exc).__name__}: {exc}"


def _near(x, ref, tol):
    return ref is not None and np.isfinite(ref) and abs(x - ref) < tol


def _flip_checks(tally, geom, spec, theta, dA, dAp, r, ev, L, phase, sample, drive="any"):
    """The LP verdict flips across the closed form's window bound, where the bound is inside the edge's
    range."""
    V = r.pose.vertices
    e = r.contact_A.edge - 1
    z0, z1 = V[e, 1], V[(e + 1) % len(V), 1]
    step = FLIP_STEP * L
    if phase == "rolling":
        bounds = [("rolling_lo", float(ev.rolling_lo[0]), +1), ("rolling_hi", float(ev.rolling_hi[0]), -1)]
        pred = ("rolls",)
    else:
        if r.holds.value:  # jams is False on both sides of any bound
            return
        bounds = [("jam_top", float(ev.jam_top[0]), -1)]
        pred = ("jam_possible",)
    for name, b, inward in bounds:
        if not np.isfinite(b) or not (z0 + 2 * step < b < z1 - 2 * step):
            continue
        if phase == "rolling":
            other = float(ev.rolling_hi[0] if name == "rolling_lo" else ev.rolling_lo[0])
            if abs(other - b) < 2 * step:
                continue
        verdicts = []
        for h in (b + inward * step, b - inward * step):  # inside, outside
            rr = oracle.evaluate_sample(geom.vertices, geom.com, geom.mu_table, geom.mu_tip, theta, h, dAp,
                                        predicates=pred, margins=False, a_cone=A_CONE, drive=drive)
            if rr.contact_A is None or rr.edge_A != r.edge_A or rr.table_generators != r.table_generators:
                verdicts = None
                break
            if phase == "rolling" and rr.a_prime_generators == ():
                # left jaw still: A alone rolls the part about a sticking C (A' lifts off), a motion outside
                # the contacts-kept window whose bound is probed here; the per-sample `rolls` check covers it
                tally.notes["window checks skipped: A' lifts off (left-fixed)"] += 1
                verdicts = None
                break
            verdicts.append(
                rr.rolls.value if phase == "rolling" else rr.jam_possible.value and not r.holds.value
            )
        if verdicts is None:
            continue
        ok = verdicts == [True, False]
        tally.check(f"window {name}", ok, {**sample, "bound": b, "lp_inside_outside": verdicts})


@pytest.mark.slow
def test_closed_form_toppling_agrees_with_brute_force_lp():
    import jawgen
    from jawgen.mechanics.toppling import evaluate

    tally = Tally()
    t_start = time.perf_counter()

    @settings(max_examples=N_PARTS, deadline=None, derandomize=True, database=None, phases=[Phase.generate],
              suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow])
    @given(spec=convex_parts(), seed=st.integers(0, 2**32 - 1))
    def run(spec, seed):
        drive = DRIVES[seed % len(DRIVES)]
        part, err = _make_part(jawgen, spec, drive)
        if part is None:  # not a mechanics disagreement: noted, printed, and bounded below
            tally.notes["parts rejected by jawgen.Part"] += 1
            tally.rejected.append({"part": spec.as_dict(), "error": err})
            return
        tally.notes["parts compared"] += 1
        tally.notes[f"parts compared with drive {drive}"] += 1
        geom = part.geometry
        # the loader's canonical frame should reproduce the strategy's canonical part (the oracle uses geom
        # anyway)
        same = (
            geom.vertices.shape == spec.vertices.shape
            and np.allclose(geom.vertices, spec.vertices, atol=1e-9)
            and np.allclose(geom.com, spec.com, atol=1e-9)
        )
        if not same:
            tally.notes["parts whose canonical geometry differs from the strategy's"] += 1
        gspec = PartSpec(vertices=np.asarray(geom.vertices, float), com=np.asarray(geom.com, float),
                         mu_table=float(geom.mu_table), mu_tip=float(geom.mu_tip))
        L = gspec.size
        tol = BOUNDARY * L
        rng = np.random.default_rng(seed)
        for phase, th, dA, dAp in sample_poses(gspec, rng, N_ROLLING, N_SETTLING):
            sample = {"part": gspec.as_dict(), "theta_rad": th, "theta_deg": math.degrees(th), "d_A": dA,
                      "d_A_prime": dAp}
            ev = evaluate(geom, np.array([th]), dA, dAp)
            preds = ("rolls", "holds") if phase == "rolling" else ("rolls", "holds", "jam_possible", "ahead")
            r = oracle.evaluate_sample(gspec.vertices, gspec.com, gspec.mu_table, gspec.mu_tip, th, dA, dAp,
                                       predicates=preds, a_cone=A_CONE, drive=drive)
            tally.notes[f"samples {phase}"] += 1
            if (r.g > 0) != (phase == "rolling"):
                tally.notes["sampler phase mismatch (bug in the sampler)"] += 1
                continue

            # pose
            tally.check("pivot", int(ev.pivot[0]) + 1 == r.pivot, {**sample, "cf": int(ev.pivot[0]) + 1,
                                                                   "lp": r.pivot})
            tally.check("g", abs(float(ev.g[0]) - r.g) <= GEOM_TOL * L, {**sample, "cf": float(ev.g[0]),
                                                                          "lp": r.g})
            # contacts
            for label, c, e_cf, p_cf in (
                ("A", r.contact_A, int(ev.edge_A[0]), ev.point_A[0]),
                ("A'", r.contact_A_prime, int(ev.edge_A_prime[0]), ev.point_A_prime[0]),
            ):
                name = f"edge {label}"
                if c is not None and c.vertex_gap < tol:
                    tally.exclude(name, ["contact at a vertex"])
                    continue
                e_lp = -1 if c is None else c.edge - 1
                tally.check(name, e_cf == e_lp, {**sample, "cf_edge": e_cf + 1 if e_cf >= 0 else None,
                                                 "lp_edge": None if c is None else c.edge},
                            truth=c is not None)
                if c is not None and e_cf == e_lp:
                    tally.check(f"point {label}", np.allclose(p_cf, c.point, atol=GEOM_TOL * L, rtol=0),
                                {**sample, "cf": np.asarray(p_cf).tolist(), "lp": c.point.tolist()})
            if r.contact_A is None or r.contact_A_prime is None:
                tally.notes["samples without a contact (height above the top)"] += 1
                continue

            common = []
            if r.contact_A.vertex_gap < tol or r.contact_A_prime.vertex_gap < tol:
                common.append("contact at a vertex")
            if abs(r.x_A_prime) < tol:
                common.append("|x_A'| tiny")
            if abs(r.x_A) < tol:
                common.append("|x_A| tiny")
            if abs(r.c_dot) < STILL_EXCLUDE * L:
                common.append("C nearly still")
            if "right" in r.table_generators:
                tally.notes[f"samples with C sliding left ({drive})"] += 1
            sample["x_A"] = r.x_A
            sample["x_A_prime"] = r.x_A_prime

            # holds (both phases)
            why = list(common)
            if abs(r.holds.margin) < BOUNDARY:
                why.append("holds margin")
            if why:
                tally.exclude(f"holds ({phase})", why)
            else:
                tally.check(f"holds ({phase})", bool(ev.holds[0]) == r.holds.value,
                            {**sample, "cf": bool(ev.holds[0]), "lp": r.holds.value,
                             "lp_margin": r.holds.margin}, truth=r.holds.value)

            if phase == "rolling":
                why = list(common)
                if _near(dA, float(ev.rolling_lo[0]), tol) or _near(dA, float(ev.rolling_hi[0]), tol):
                    why.append("window bound")
                if abs(r.rolls.margin) < BOUNDARY:
                    why.append("rolls margin")
                if why:
                    tally.exclude("rolls", why)
                else:
                    if bool(ev.rolls[0]) != r.rolls.value:
                        tally.notes[f"rolls disagreements with x_A {'<' if r.x_A < 0 else '>'} 0"] += 1
                    tally.check(
                        "rolls",
                        bool(ev.rolls[0]) == r.rolls.value,
                        {
                            **sample,
                            "cf": bool(ev.rolls[0]),
                            "lp": r.rolls.value,
                            "cf_window": [float(ev.rolling_lo[0]), float(ev.rolling_hi[0])],
                            "lp_share": r.rolls.share,
                            "lp_margin": r.rolls.margin,
                            "lp_forces": r.rolls.forces,
                            "edge_A": r.edge_A,
                            "edge_A_prime": r.edge_A_prime,
                            "x_A_prime": r.x_A_prime,
                        },
                        truth=r.rolls.value,
                    )
            else:
                why = list(common)
                if _near(dA, float(ev.jam_top[0]), tol):
                    why.append("window bound")
                if abs(r.holds.margin) < BOUNDARY:
                    why.append("holds margin")
                if abs(r.jam_possible.margin) < BOUNDARY:
                    why.append("jam margin")
                if why:
                    tally.exclude("jams", why)
                else:
                    if bool(ev.jams[0]) != r.jams:
                        tally.notes[f"jams disagreements with x_A {'<' if r.x_A < 0 else '>'} 0"] += 1
                    tally.check("jams", bool(ev.jams[0]) == r.jams,
                                {**sample, "cf": bool(ev.jams[0]), "lp": r.jams, "lp_holds": r.holds.value,
                                 "cf_jam_top": float(ev.jam_top[0]), "lp_jam_margin": r.jam_possible.margin,
                                 "lp_holds_margin": r.holds.margin, "edge_A": r.edge_A,
                                 "edge_A_prime": r.edge_A_prime, "x_A_prime": r.x_A_prime}, truth=r.jams)
                # the settling verdict: jamming fails wherever the part may jam, also where the driven mode
                # balances too (two quasi-static motions: the analysis cannot say which happens)
                if why:
                    tally.exclude("jamming verdict", why)
                else:
                    lp_fails = bool(r.jams)
                    cf = bool(ev.failures()["jamming"][0])
                    tally.check("jamming verdict", cf == lp_fails,
                                {**sample, "cf": cf, "lp": lp_fails, "lp_jams": r.jams,
                                 "lp_rolls": r.rolls.value}, truth=lp_fails)
                    if r.jams and r.rolls.value and abs(r.rolls.margin) >= BOUNDARY:
                        tally.notes["settling samples that may jam or be driven on (ambiguous: jamming "
                                    "fails)"] += 1
                # ... and rolling fails where C and A' hold it, the jaws cannot roll it and it does not turn
                # ahead of A
                if _near(dA, float(ev.rolling_lo[0]), tol) or _near(dA, float(ev.rolling_hi[0]), tol):
                    why.append("window bound")
                if abs(r.rolls.margin) < BOUNDARY:
                    why.append("rolls margin")
                if abs(r.ahead.margin) < BOUNDARY:
                    why.append("ahead margin")
                if why:
                    tally.exclude("rolling verdict (settling)", why)
                else:
                    lp_fails = bool(r.holds.value and not r.rolls.value and not r.ahead.value)
                    cf = bool(ev.failures()["rolling"][0])
                    tally.check("rolling verdict (settling)", cf == lp_fails,
                                {**sample, "cf": cf, "lp": lp_fails, "lp_holds": r.holds.value,
                                 "lp_rolls": r.rolls.value, "lp_ahead": r.ahead.value}, truth=lp_fails)
                    if r.holds.value and not r.rolls.value and r.ahead.value:
                        tally.notes["settling samples held by C and A' that turn ahead of A (not a "
                                    "failure)"] += 1
            if not common:
                _flip_checks(tally, geom, gspec, th, dA, dAp, r, ev, L, phase, sample, drive)

    run()
    elapsed = time.perf_counter() - t_start
    print(
        f"\nclosed form vs brute-force LP (A cone edge: {A_CONE}): {N_PARTS} hypothesis parts, "
        f"{elapsed:.1f} s"
    )
    print(tally.report())

    assert tally.notes["parts rejected by jawgen.Part"] <= 0.05 * N_PARTS
    assert sum(tally.disagree.values()) == 0, "closed form and LP disagree (samples above)"
    for drive in DRIVES:                        # every drive compared, and the right table edge exercised
        assert tally.notes[f"parts compared with drive {drive}"] > 0, drive
    assert sum(v for k, v in tally.notes.items() if k.startswith("samples with C sliding left")) >= 20
    assert tally.agree["rolls"] >= MIN_ROLLS_AGREE
    assert tally.agree["jams"] >= MIN_JAMS_AGREE
    # both verdicts seen
    for name in ("rolls", "jams", "holds (rolling)", "holds (settling)", "jamming verdict"):
        assert tally.truths[name][True] > 0 and tally.truths[name][False] > 0, name
    # the conservative jamming verdict was compared where it matters: samples with both balances
    assert tally.notes["settling samples that may jam or be driven on (ambiguous: jamming fails)"] > 0
    # exclusions must stay rare, or the comparison would not be testing anything
    for name in ("rolls", "jams"):
        assert tally.excluded[name]["(samples)"] <= 0.01 * tally.agree[name], name
