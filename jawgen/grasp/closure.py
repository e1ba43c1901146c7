"""Frictionless form closure of the four tips at θd (paper Section 5.2), for the grasp layer.

The measure lives one layer down, in jawgen.mechanics.closure (the robust checks of the mechanics use it on
every perturbed outline, and mechanics may not import grasp); this module re-exports it so that
`grasp.closure` keeps its public API.
"""
from __future__ import annotations

from ..mechanics.closure import closure_margin, contact_wrenches

__all__ = ["contact_wrenches", "closure_margin"]
