"""Physics verification of a design (issue 6): the design's tips placed on simulated jaws (jawgen.sim,
MuJoCo).

`sim_setup(part, tips)` turns a design's tip heights and offsets into the simulation's input: the world frame
of the simulation is the canonical one at θ = 0 (pivot C at the origin); each jaw at its zero position has its
first tip just touching the part, so a tip centre (x, z) in a jaw frame sits at x − X(0) in the world, X(0)
being the pivot's x in that jaw frame.  `verify_design(design)` runs the toppling run (A and A' only) and the
full run (all four tips, then a lift) and returns the verify.json contract: {"success", "toppling", "full"}
plus the design's tips.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import shapely

from . import sim
from .cad.build import convex_pieces
from .grasp.trajectory import trajectory
from .mechanics.analysis import analyze
from .part import Part, part_from_dict

__all__ = ["sim_setup", "verify_design", "verify_file"]


def sim_setup(part: Part, tips: dict, *, jaw_pieces=None, **overrides):
    """A jawgen.sim.SimSetup for design tips (design.json "tips", part units), with the jaw drive the design
    assumes (`[gripper] drive` in the canonical frame; "any" is simulated with coupled jaws).  overrides:
    SimSetup fields, e.g. drive= to simulate a design with another drive than it was made for."""
    g, sc, grip = part.geometry, part.scale, part.gripper
    theta_d = analyze(part).theta_d
    sign = -1.0 if g.mirrored else 1.0
    r = grip.tip_radius
    tr = trajectory(g, theta_d, tips["d_A"] * sc, tips["d_A_prime"] * sc, r)
    X0 = {side: float(tr.offset(side, [0.0])[0]) for side in ("right", "left")}
    aR, aL = tr.a_x["right"], tr.a_x["left"]
    right = {"A": (aR - X0["right"], tips["d_A"] * sc),
             "B": (aR + sign * tips["x_AB"] * sc - X0["right"], tips["d_B"] * sc)}
    left = {"A_prime": (aL - X0["left"], tips["d_A_prime"] * sc),
            "B_prime": (aL + sign * tips["x_A_prime_B_prime"] * sc - X0["left"], tips["d_B_prime"] * sc)}
    kw = dict(outline=g.vertices, com=g.com, thickness=g.thickness, mu_table=g.mu_table, mu_tip=g.mu_tip,
              tip_radius=r, right_tips=right, left_tips=left, target_angle=theta_d,
              grip_force=grip.grip_force,
              angle_tol=np.radians(1.0), drive=g.drive if g.drive != "any" else "symmetric")
    if jaw_pieces is not None:
        kw["right_jaw_pieces"] = [p - np.array([X0["right"], 0.0]) for p in jaw_pieces["right"]]
        kw["left_jaw_pieces"] = [p - np.array([X0["left"], 0.0]) for p in jaw_pieces["left"]]
    kw.update(overrides)
    return sim.SimSetup(**kw)


def _verdict(part, tips, jaw_pieces=None) -> dict:
    res = sim.verify(sim_setup(part, tips, jaw_pieces=jaw_pieces))
    reasons = []
    for run in ("toppling", "full"):
        reasons += [f"{run}: {r}" for r in res[run].get("reasons", [])]
    res["reasons"] = reasons
    res["part"] = part.name
    res["tips"] = tips
    res["simulate_with"] = "jaws" if jaw_pieces is not None else "capsules"
    return res


def verify_design(design, *, simulate_with: str = "capsules", jaw_dir=None) -> dict:
    """Simulate a feasible Design (from jawgen.design) and return the verify.json dict."""
    tips = design.to_dict()["tips"]
    pieces = _jaw_pieces(design.part, tips, jaw_dir) if simulate_with == "jaws" else None
    return _verdict(design.part, tips, pieces)


def _jaw_pieces(part, tips, jaw_dir, margin: float = 2.0):
    """Convex pieces of the swept jaws' profiles (canonical jaw frames, mm) from the DXF files of a design
    folder, kept only within `margin` mm of where the part goes relative to each jaw (approach and
    rotation)."""
    g, sc, grip = part.geometry, part.scale, part.gripper
    theta_d = analyze(part).theta_d
    tr = trajectory(g, theta_d, tips["d_A"] * sc, tips["d_A_prime"] * sc, grip.tip_radius)
    opening = grip.stroke / 2 if grip.stroke else float(np.ptp(g.vertices[:, 0]))
    th = np.linspace(0.0, theta_d, max(int(np.ceil(np.degrees(theta_d) * 4)), 2) + 1)
    keep = {}
    for side, sgn in (("right", -1.0), ("left", 1.0)):
        V = tr.part_vertices(side, th)
        hulls = shapely.convex_hull(shapely.multipoints([np.vstack([v, v + [sgn * opening,
                                                                            0.0]]) for v in V]))
        keep[side] = shapely.union_all(hulls).buffer(margin)
    return convex_pieces(Path(jaw_dir), keep=keep, mirrored=g.mirrored)


def verify_file(design_json, *, simulate_with: str = "capsules") -> dict:
    """Verify the design in a design.json (written by `jawgen design`): the part is rebuilt from its
    `part_input`."""
    path = Path(design_json)
    doc = json.loads(path.read_text())
    if not doc.get("feasible"):
        raise ValueError(f"{path}: the design is not feasible; there is nothing to verify")
    part = part_from_dict(doc["part_input"], name=doc["part"])
    pieces = _jaw_pieces(part, doc["tips"], path.parent) if simulate_with == "jaws" else None
    return _verdict(part, doc["tips"], pieces)
