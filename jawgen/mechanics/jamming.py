"""Constrained jamming during settling: the jamming height J_i(θ) (paper Section 4.2,
defined as in MECHANICS.md).

Past θt gravity turns the part forward by itself (g < 0) and tip A can only act as a brake.  The part JAMS at
A's height h if the table force (on its left cone edge: C slides right), an A' force anywhere in its friction
cone (A' may stick), an A force on its sliding cone edge with a > 0, and gravity can balance — while C and A'
alone cannot hold the part (`rolling.holding`); then the jaws can stall with the part short of the target.
The set of such contact positions on an edge is an interval (docs/mechanics.md: the feasible (a, a·w, forces)
form a convex set, so w = a·w / a ranges over an interval), the hull of the three pair windows of
`rolling.edge_windows`.  J_i(θ) is its top: tip heights below it may jam and are eliminated (conservative, as
the paper intends).  The paper's recipe (a minimum over three corners of a four-corner region) takes the
intersection of the windows instead of their union and is not used.
"""
from __future__ import annotations

import numpy as np

from .rolling import EdgeWindows, window_hull

__all__ = ["jam_window", "jamming_height"]


def jam_window(win: EdgeWindows):
    """(lo, hi) heights (m, k, 2) where tip A can jam the part
    (A' anywhere in its cone); empty where lo > hi."""
    return window_hull(win.with_ccw, win.with_cw, win.cone_only)


def jamming_height(win: EdgeWindows) -> np.ndarray:
    """J_i(θ) (m, k): the top of the jamming window on each edge (both sides of C), NaN where A cannot jam."""
    lo, hi = jam_window(win)
    top = np.max(np.where(lo <= hi, hi, -np.inf), axis=-1)
    return np.where(np.isfinite(top), top, np.nan)
