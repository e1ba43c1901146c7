"""Vertex height functions V_i(θ) and tip contacts (paper Section 4, "vertex height function").

With the pivot C at the origin, V_i(θ) is the height of vertex i above the table.  The RIGHT boundary of the
part (what tip A, pushing towards −X, can touch) is made of the edges whose current direction φ = ψ + θ has
sin φ > 0 (they go up); the LEFT boundary (tip A') of those with sin φ < 0.  V_ir / V_il are the vertex
heights restricted to the vertices of the right / left chain; a tip at height h touches the edge of its chain
whose height range contains h.

Shapes: thetas (m,), vertices (n, 2); per-θ-per-edge arrays are (m, n).  Indices are 0-based.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..constants import tol
from ..part import Geometry
from .radius import landings_from_directions, pivot_from_landings

__all__ = ["Pose", "pose", "vertex_heights", "Contact", "tip_contact", "DiscContact",
           "disc_contact", "DiscFrame", "disc_frame", "disc_contact_from_frame"]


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
    v = geometry.vertices
    psi = geometry.edge_directions                      # (radius.edge_directions, kept by the geometry)
    piv = pivot_from_landings(landings_from_directions(psi), thetas)
    base = v[piv]                                                           # (m, 2)
    c, s = np.cos(thetas), np.sin(thetas)                                   # `rotate`, sharing cos and sin
    rel = v[None, :, :] - base[:, None, :]
    x, z = rel[..., 0], rel[..., 1]
    cc, ss = c[:, None], s[:, None]
    verts = np.stack([cc * x - ss * z, ss * x + cc * z], axis=-1)
    verts[np.arange(len(thetas)), piv] = 0.0                                # exact zero at the pivot
    rc = geometry.com[None, :] - base
    com = np.stack([c * rc[:, 0] - s * rc[:, 1], s * rc[:, 0] + c * rc[:, 1]], axis=-1)
    phi = psi[None, :] + thetas[:, None]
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

    A right-chain edge i goes up (sin φ_i > 0) and is touched if V_i <= h < V_(i+1); a left-chain edge goes
    down and is touched if V_(i+1) <= h < V_i.  (A tip exactly at a vertex touches the edge above it.)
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
    with np.errstate(divide="ignore", invalid="ignore"):   # rows without contact are masked below
        w = (h - start[:, 1]) / np.sin(phi)
        point = start + w[:, None] * np.stack([np.cos(phi), np.sin(phi)], axis=-1)
    point[:, 1] = h                                                         # exact height
    nan = ~found
    w = np.where(nan, np.nan, w)
    point[nan] = np.nan
    return Contact(edge, point, w, phi, start)


@dataclass(frozen=True, eq=False)
class DiscContact:
    """Where a round tip (disc of radius r, centre at a fixed height) touches the part, per θ (arrays (m,)).

    The centre lies on the boundary of the part grown by r (P ⊕ disc): on an edge grown outwards by r (contact
    on that edge, `edge` >= 0) or on the arc round a vertex (contact at that vertex, `vertex` >= 0).  With
    r = 0 this is `tip_contact`.  `normal` is the part's outward unit normal at the contact (pointing at the
    centre); the centre is `point + r·normal`.
    """

    edge: np.ndarray       # (m,) edge index or −1
    vertex: np.ndarray     # (m,) vertex index (contact at a vertex) or −1
    point: np.ndarray      # (m, 2) contact point relative to C
    normal: np.ndarray     # (m, 2) outward normal at the contact
    centre: np.ndarray     # (m, 2) tip centre relative to C

    @property
    def found(self) -> np.ndarray:
        return (self.edge >= 0) | (self.vertex >= 0)


def disc_contact(p: Pose, centre_height, radius: float, side: str) -> DiscContact:
    """The contact of a disc tip of `radius` whose centre is at `centre_height` (scalar or (m,)) pushing from
    the right (side "right", tip A or B) or the left (side "left", A' or B').  The extreme point of P ⊕ disc
    at that height on that side is the centre; vectorised over θ and edges."""
    if radius <= 0:
        c = tip_contact(p, centre_height, side)
        nrm = np.stack([np.sin(c.phi), -np.cos(c.phi)], axis=-1)
        nrm[~c.found] = np.nan
        return DiscContact(c.edge, np.full(len(c.edge), -1), c.point, nrm, c.point.copy())
    return disc_contact_from_frame(p, disc_frame(p, radius, side), centre_height)


@dataclass(frozen=True, eq=False)
class DiscFrame:
    """The height-independent part of `disc_contact` for one pose, radius (mm) and side: the part grown by the
    radius (P ⊕ disc), edge by edge (arrays (m, n) over θ and edges, mm): each grown edge a → b (the edge
    moved out by r along its normal), its height range and whether it faces the tip.  Make it with
    `disc_frame`; a caller that asks for the contacts at many centre heights on one pose (a trajectory, a
    height search) makes it once and calls `disc_contact_from_frame`."""

    radius: float
    sgn: float              # +1 right, −1 left
    nrm: np.ndarray         # (m, n, 2) outward edge normals
    ax: np.ndarray          # (m, n) x of the grown edge's first point a
    az: np.ndarray          # (m, n) z of a
    dx: np.ndarray          # (m, n) b − a, x
    dz: np.ndarray          # (m, n) b − a, z
    zlo: np.ndarray         # (m, n) lowest height of the grown edge
    zhi: np.ndarray         # (m, n) highest height of the grown edge
    facing: np.ndarray      # (m, n) bool: the grown edge faces the tip's side (its normal points at the tip)


def disc_frame(p: Pose, radius: float, side: str) -> DiscFrame:
    """The `DiscFrame` of pose `p` (m θ, n vertices) grown by a disc tip of `radius` (mm, > 0) pushing from
    `side` ("right": tip A or B, "left": A' or B')."""
    sgn = 1.0 if side == "right" else -1.0
    v0 = p.vertices
    v1 = np.concatenate([v0[:, 1:], v0[:, :1]], axis=1)                      # np.roll(v0, -1, axis=1)
    nrm = np.stack([np.sin(p.phi), -np.cos(p.phi)], axis=-1)                # outward normals (m, n, 2)
    a = v0 + radius * nrm
    b = v1 + radius * nrm
    zlo, zhi = np.minimum(a[..., 1], b[..., 1]), np.maximum(a[..., 1], b[..., 1])
    return DiscFrame(float(radius), sgn, nrm, a[..., 0], a[..., 1], b[..., 0] - a[..., 0],
                     b[..., 1] - a[..., 1],
                      zlo, zhi, sgn * nrm[..., 0] > 0)


def disc_contact_from_frame(p: Pose, f: DiscFrame, centre_height) -> DiscContact:
    """`disc_contact` (radius > 0) from its height-independent part `f` (`disc_frame` of the same pose, radius
    and side): the contact of a disc tip whose centre is at `centre_height` (mm, scalar
    or (m,)), arrays (m,)."""
    m, n = p.phi.shape
    radius, sgn = f.radius, f.sgn
    zc = np.broadcast_to(np.asarray(centre_height, dtype=float), (m,))[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (zc - f.az) / f.dz
    on_edge = f.facing & (f.zlo <= zc) & (zc <= f.zhi) & np.isfinite(t)
    x_edge = np.where(on_edge, f.ax + t * f.dx, -np.inf * sgn)
    v0 = p.vertices
    dz = zc - v0[..., 1]
    inside = np.abs(dz) <= radius
    x_vert = np.where(inside,
                      v0[..., 0] + sgn * np.sqrt(np.maximum(radius * radius - dz * dz, 0.0)), -np.inf * sgn)
    if sgn > 0:
        ie, iv = np.argmax(x_edge, axis=1), np.argmax(x_vert, axis=1)
    else:
        ie, iv = np.argmin(x_edge, axis=1), np.argmin(x_vert, axis=1)
    rows = np.arange(m)
    xe, xv = x_edge[rows, ie], x_vert[rows, iv]
    fe, fv = np.isfinite(xe), np.isfinite(xv)
    use_edge = fe & (~fv | (sgn * xe >= sgn * xv - tol.disc_tie_rel * radius))
    found = fe | fv
    centre = np.stack([np.where(use_edge, xe, xv), zc[:, 0]], axis=-1)
    with np.errstate(invalid="ignore"):             # rows without contact (inf) are masked below
        normal = np.where(use_edge[:, None], f.nrm[rows, ie], (centre - v0[rows, iv]) / radius)
        point = centre - radius * normal
    edge = np.where(found & use_edge, ie, -1)
    vertex = np.where(found & ~use_edge, iv, -1)
    if not found.all():
        point[~found] = np.nan
        normal[~found] = np.nan
        centre[~found] = np.nan
    return DiscContact(edge, vertex, point, normal, centre)
