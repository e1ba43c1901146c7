"""Vertex height functions V_i(θ) and tip contacts (paper Section 4, "vertex height function").

With the pivot C at the origin, V_i(θ) is the height of vertex i above the table.  The RIGHT boundary of the part (what
tip A, pushing towards −X, can touch) is made of the edges whose current direction φ = ψ + θ has sin φ > 0 (they go up);
the LEFT boundary (tip A') of those with sin φ < 0.  V_ir / V_il are the vertex heights restricted to the vertices of the
right / left chain; a tip at height h touches the edge of its chain whose height range contains h.

Shapes: thetas (m,), vertices (n, 2); per-θ-per-edge arrays are (m, n).  Indices are 0-based.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..part import Geometry
from .radius import edge_directions, pivot_index, rotate

__all__ = ["Pose", "pose", "vertex_heights", "Contact", "tip_contact"]


@dataclass(frozen=True, eq=False)
class Pose:
    """The part at each θ, pivot at the origin: everything (m, ...)."""

    thetas: np.ndarray     # (m,)
    pivot: np.ndarray      # (m,) vertex index of C
    vertices: np.ndarray   # (m, n, 2) current vertex positions relative to C
    com: np.ndarray        # (m, 2)
    phi: np.ndarray        # (m, n) current edge directions ψ + θ

    @property
    def heights(self) -> np.ndarray:
        """V_i(θ) (m, n)."""
        return self.vertices[..., 1]

    @property
    def g(self) -> np.ndarray:
        return self.com[:, 0]


def pose(geometry: Geometry, thetas) -> Pose:
    """Pose of the part at each θ (m,) with the pivot at the origin."""
    thetas = np.atleast_1d(np.asarray(thetas, dtype=float))
    piv = pivot_index(geometry.vertices, thetas)
    base = geometry.vertices[piv]                                           # (m, 2)
    verts = rotate(geometry.vertices[None, :, :] - base[:, None, :], thetas[:, None])
    verts[np.arange(len(thetas)), piv] = 0.0                                # exact zero at the pivot
    com = rotate(geometry.com[None, :] - base, thetas)
    phi = edge_directions(geometry.vertices)[None, :] + thetas[:, None]
    return Pose(thetas, piv, verts, com, phi)


def vertex_heights(geometry: Geometry, thetas) -> np.ndarray:
    """V_i(θ) (m, n): the height of every vertex above the table (mm)."""
    return pose(geometry, thetas).heights


@dataclass(frozen=True, eq=False)
class Contact:
    """A tip's contact at a fixed height on one chain, per θ (arrays (m,)); edge = −1 where there is none."""

    edge: np.ndarray       # (m,) edge index
    point: np.ndarray      # (m, 2) contact point relative to C
    w: np.ndarray          # (m,) distance along the edge from its first vertex
    phi: np.ndarray        # (m,) current direction of the contacted edge
    start: np.ndarray      # (m, 2) the edge's first vertex, relative to C

    @property
    def found(self) -> np.ndarray:
        return self.edge >= 0


def tip_contact(p: Pose, height, side: str) -> Contact:
    """Where a tip at `height` (scalar or (m,)) touches the part: side "right" (tip A) or "left" (tip A').

    A right-chain edge i goes up (sin φ_i > 0) and is touched if V_i <= h < V_(i+1); a left-chain edge goes down and is
    touched if V_(i+1) <= h < V_i.  (A tip exactly at a vertex touches the edge above it.)
    """
    m, n = p.phi.shape
    h = np.broadcast_to(np.asarray(height, dtype=float), (m,))
    z0 = p.heights
    z1 = np.roll(z0, -1, axis=1)
    s = np.sin(p.phi)
    if side == "right":
        mask = (s > 0) & (z0 <= h[:, None]) & (h[:, None] < z1)
    elif side == "left":
        mask = (s < 0) & (z1 <= h[:, None]) & (h[:, None] < z0)
    else:
        raise ValueError(f"side must be 'right' or 'left', got {side!r}")
    found = mask.any(axis=1)
    edge = np.where(found, np.argmax(mask, axis=1), -1)
    k = np.maximum(edge, 0)
    rows = np.arange(m)
    start = p.vertices[rows, k]
    phi = p.phi[rows, k]
    w = (h - start[:, 1]) / np.sin(phi)
    point = start + w[:, None] * np.stack([np.cos(phi), np.sin(phi)], axis=-1)
    point[:, 1] = h                                                         # exact height
    nan = ~found
    w = np.where(nan, np.nan, w)
    point[nan] = np.nan
    return Contact(edge, point, w, phi, start)
