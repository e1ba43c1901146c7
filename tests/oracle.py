"""Brute-force linear-programming oracle for the planar toppling mechanics (jawgen issue 2).

This module is an *independent* check of ``jawgen.mechanics``: it imports nothing from jawgen and decides
every predicate by a linear program over the contact-force magnitudes (``scipy.optimize.linprog``, HiGHS),
straight from the physics of the brief:

* Planar, quasi-static, rigid part, Coulomb friction, weight normalised to 1 (gravity (0, -1) at the COM).
* The part is a convex polygon given in the canonical frame at theta = 0 (vertices counter-clockwise, v1 = (0,
  0) the pivot C, v2 on +X, COM above the resting edge e1).  Edge k runs from vertex k to vertex k+1 (cyclic).
* At angle theta >= 0 the part is rotated counter-clockwise by theta as a rigid body; the pivot is the LOWEST
  vertex of the rotated polygon (the LEFT-MOST one on a tie) and the pose is translated so that the pivot is
  at the origin.
* Contact A (right jaw, pushes towards -X) at height dA lies on the right boundary (edge direction phi with
  sin(phi) > 0); its force lies on the counter-clockwise edge of the friction cone, u_A = angle(phi + pi/2 +
  alpha_t).
* Contact A' (left jaw, pushes towards +X) at height dA' lies on the left boundary (sin(phi') < 0); inward
  normal n' = angle(phi' + pi/2).  Driven mode: counter-clockwise cone edge (n' + alpha_t) if the contact is
  left of C (x' < 0), clockwise edge (n' - alpha_t) if right of C, anywhere in the cone if |x'| is tiny (the
  tip sticks).
* Table at C: the friction force opposes C's slide along the table.  drive="any" (every split of the closing
  speed): always the left edge of its cone, u_C = (-sin alpha_b, cos alpha_b).  A known drive (jaw speeds v_L
  of the left jaw towards +X, v_R of the right jaw towards -X: "symmetric" 1, 1; "left-fixed" 0, 1;
  "right-fixed" 1, 0) fixes C's velocity by the kinematics (`pivot_velocity`): the left edge where C slides
  right, the right edge (sin alpha_b, cos alpha_b) where it slides left, anywhere in the cone where it stands
  still.  With the left jaw still ("left-fixed") and C sliding left, a second motion is possible: C sticks and
  the part pivots about it, pushed by A alone, while A' lifts off (its contact recedes from the still jaw);
  `rolls` holds if either does.
* alpha_b = atan(mu_table), alpha_t = atan(mu_tip).  Moments are taken about the origin (the pivot),
  M = r_x F_z - r_z F_x.

LP formulation (homogeneous, scale free).  Every force is a non-negative multiple of a unit generator u_j
applied at a point r_j; the weight is w * (0, -1) at the COM with w >= 0 an unknown as well.  A balance of the
real system (weight exactly 1) exists with magnitudes m_j iff the homogeneous system sum_j lambda_j [u_j; r_j
x u_j] = 0 (gravity included as one more generator with magnitude w) has a solution with w > 0 (divide by w).
We add the normalisation sum(lambda) + w = 1 (all magnitudes are force magnitudes, so this is "total force =
1") and maximise t subject to t <= a and t <= w (the magnitudes that must be strictly positive).  The optimum

    t* = max min(a, w) / (total force)       (dimensionless, in [0, 1/2])

is positive iff a balance with a > 0 and weight 1 exists (a = t*-share of the total force).  This avoids the
arbitrary cap "a <= 1e6": near the window boundary where the A force line passes through the corner of the
force triangle, a -> infinity in the weight-1 system, while in the normalised system it is w that goes to 0,
so the verdict stays well conditioned on both sides.  The predicate is decided as t* > STRICT_TOL (1e-9), with
HiGHS feasibility tolerances tightened to 1e-10, and with lengths divided by the part size so that moment rows
are O(1).  An infeasible LP gives t* = -inf (predicate False).

Besides each predicate the oracle computes a *signed margin*: the same LP with every magnitude free in sign
and t <= every magnitude (and w).  It is the smallest normalised force magnitude of the best balance; it is
positive inside the region where all forces are strictly positive, zero on its boundary and negative outside,
and it is continuous in the sample, so |margin| tells how close a sample is to a verdict boundary.  The
comparison tests use it only to exclude ambiguous samples (|margin| < 1e-9) and report how many they excluded.

Units: lengths in the units of the input vertices (mm in jawgen), angles in radians, forces in units of the
part's weight.  Edge and vertex numbers in the results are 1-based (the paper's numbering).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linprog

#: A force magnitude (as a share of the total force) above this counts as strictly positive.
STRICT_TOL = 1e-9
#: |x'| below this (relative to the part size) counts as "A' exactly above C" (the tip may stick).
STICK_TOL = 1e-12
#: Lowest-vertex ties closer than this (relative to the part size) pick the left-most vertex.
TIE_TOL = 1e-12

_HIGHS_OPTIONS = {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10}


# ------------------------------------------------------------------------------------------------------------
# geometry
# ------------------------------------------------------------------------------------------------------------
def _rot(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def _angle_vec(angle: float) -> np.ndarray:
    return np.array([math.cos(angle), math.sin(angle)])


def part_size(vertices) -> float:
    """Diameter of the vertex set (largest vertex-to-vertex distance), in the vertices' length unit."""
    v = np.asarray(vertices, dtype=float)
    d = v[:, None, :] - v[None, :, :]
    return float(np.sqrt((d**2).sum(-1)).max())


def check_canonical(vertices, com, tol: float = 1e-9) -> None:
    """Raise ValueError unless (vertices, com) is a part in the canonical frame described in the module
    doc."""
    v = np.asarray(vertices, dtype=float)
    c = np.asarray(com, dtype=float)
    n = len(v)
    if v.ndim != 2 or v.shape[1] != 2 or n < 3:
        raise ValueError("vertices must be an (n, 2) array with n >= 3")
    L = part_size(v)
    if np.abs(v[0]).max() > tol * L:
        raise ValueError("v1 must be at the origin")
    if abs(v[1, 1]) > tol * L or v[1, 0] <= 0:
        raise ValueError("v2 must lie on +X")
    for k in range(n):
        p, q, r = v[k], v[(k + 1) % n], v[(k + 2) % n]
        cross = (q[0] - p[0]) * (r[1] - q[1]) - (q[1] - p[1]) * (r[0] - q[0])
        if cross <= 0:
            raise ValueError(
                f"polygon is not strictly convex and counter-clockwise at vertex {(k + 1) % n + 1}"
            )
    if v[:, 1].min() < -tol * L:
        raise ValueError("part must lie above the resting edge")
    if not (0.0 < c[0] < v[1, 0] and c[1] > 0):
        raise ValueError("COM must lie above the interior of the resting edge")


@dataclass(frozen=True)
class Pose:
    """The part at angle theta, translated so that the pivot is at the origin (lengths in input units)."""

    theta: float            #: rad
    pivot: int              #: 1-based vertex number of the pivot C
    vertices: np.ndarray    #: (n, 2) current vertex positions, pivot at the origin
    com: np.ndarray         #: (2,) current COM
    size: float             #: part diameter

    @property
    def g(self) -> float:
        """Horizontal offset of the COM from the pivot, x_COM - x_C (> 0 rolling, < 0 settling)."""
        return float(self.com[0])

    @property
    def top(self) -> float:
        """Height of the highest vertex above the table."""
        return float(self.vertices[:, 1].max())


def pose(vertices, com, theta: float) -> Pose:
    """Rotate the canonical part counter-clockwise by theta (rad) and put its lowest (left-most on a tie)
    vertex at the origin.  Brute force over the vertices; no pivot bookkeeping."""
    v = np.asarray(vertices, dtype=float)
    c = np.asarray(com, dtype=float)
    L = part_size(v)
    R = _rot(theta)
    V = v @ R.T
    C = R @ c
    zmin = V[:, 1].min()
    cand = np.flatnonzero(V[:, 1] <= zmin + TIE_TOL * L)
    piv = int(cand[np.argmin(V[cand, 0])])
    origin = V[piv].copy()
    return Pose(theta=float(theta), pivot=piv + 1, vertices=V - origin, com=C - origin, size=L)


@dataclass(frozen=True)
class Contact:
    """A tip touching the part's boundary at a given height."""

    side: str               #: "right" (tip A) or "left" (tip A')
    edge: int               #: 1-based edge number (edge k: vertex k -> vertex k+1)
    point: np.ndarray       #: (2,) contact point, current pose (pivot at the origin)
    phi: float              #: current direction of the edge, rad
    #: distance in height from the contact to the nearer end of the edge (length units)
    vertex_gap: float

    @property
    def normal(self) -> np.ndarray:
        """Inward unit normal (-sin phi, cos phi)."""
        return _angle_vec(self.phi + math.pi / 2)


def boundary_contact(p: Pose, height: float, side: str) -> Contact | None:
    """The point of the part's right (side="right": edges with sin(phi) > 0) or left (side="left": sin(phi) <
    0) boundary at the given height, or None if the height is outside [0, top]."""
    V = p.vertices
    n = len(V)
    if height < 0 or height > p.top:
        return None
    best = None
    for k in range(n):
        a, b = V[k], V[(k + 1) % n]
        dz = b[1] - a[1]
        if side == "right":
            if dz <= 0 or not (a[1] <= height <= b[1]):
                continue
        elif side == "left":
            if dz >= 0 or not (b[1] <= height <= a[1]):
                continue
        else:
            raise ValueError(side)
        s = (height - a[1]) / dz
        point = a + s * (b - a)
        gap = min(abs(height - a[1]), abs(height - b[1]))
        c = Contact(side=side, edge=k + 1, point=point, phi=math.atan2(dz, b[0] - a[0]), vertex_gap=gap)
        # at a shared vertex two edges qualify: keep the one where the height is farther from the ends
        if best is None or c.vertex_gap > best.vertex_gap:
            best = c
    return best


def pivot_schedule(vertices) -> list[tuple[int, float, float]]:
    """The pivot sequence for theta in [0, 2*pi): a list of (1-based pivot vertex, theta_start, theta_end).

    With pivot v_k, the edge e_{k-1} = v_{k-1} -> v_k (canonical direction psi_{k-1}) turns towards the table
    and lands when psi_{k-1} + theta = 2*pi; then v_{k-1}, its left end, becomes the pivot."""
    v = np.asarray(vertices, dtype=float)
    n = len(v)
    psi = [math.atan2(*(v[(k + 1) % n] - v[k])[::-1]) % (2 * math.pi) for k in range(n)]
    out = []
    start, k = 0.0, 0  # 0-based pivot index
    while k > -n:
        e = (k - 1) % n  # edge ending at the pivot
        end = 2 * math.pi - psi[e] if e != 0 else 2 * math.pi
        out.append((k % n + 1, start, end))
        if e == 0:
            break
        start, k = end, k - 1
    return out


def toppling_angles(vertices, com) -> dict:
    """theta_t (first angle with g = 0) and theta_n (the next stable landing), rad, plus the landing angles
    before theta_n, by following the pivot schedule."""
    v = np.asarray(vertices, dtype=float)
    c = np.asarray(com, dtype=float)
    theta_t = None
    landings = []
    for piv, t0, t1 in pivot_schedule(v):
        r = c - v[piv - 1]
        beta = math.atan2(r[1], r[0])
        if theta_t is None:
            # g(theta) = |r| cos(beta + theta) crosses 0 where beta + theta = pi/2 (mod 2*pi)
            cand = (math.pi / 2 - beta) % (2 * math.pi)
            if t0 <= cand < t1:
                theta_t = cand
        if theta_t is not None and t1 > theta_t:
            # settling about this pivot until e_{piv-1} lands; stable if the COM is then right of the new
            # pivot
            nxt = v[(piv - 2) % len(v)]
            R = _rot(t1)
            if (R @ (c - nxt))[0] > 0:
                return {"theta_t": theta_t, "theta_n": t1, "landings": landings}
        landings.append(t1)
    raise RuntimeError("no stable landing found")  # impossible for a COM inside the part


# ------------------------------------------------------------------------------------------------------------
# kinematics of the drive
# ------------------------------------------------------------------------------------------------------------
#: jaw speeds (v_L towards +X, v_R towards -X) of the drives that fix them
JAW_SPEEDS = {"symmetric": (1.0, 1.0), "left-fixed": (0.0, 1.0), "right-fixed": (1.0, 0.0)}
#: C's speed below this (relative to the part size per unit jaw speed) counts as "C stands still"
STILL_TOL = 1e-7
_FD_STEP = 1e-6


def _contact_x(vertices, com, theta, height, side, pivot):
    """x of the tip contact at `height` in the pose at theta, relative to the pivot, if that pose keeps
    `pivot`."""
    p = pose(vertices, com, theta)
    c = boundary_contact(p, height, side)
    return None if c is None or p.pivot != pivot else float(c.point[0])


def pivot_velocity(vertices, com, theta: float, d_A: float, d_A_prime: float, drive: str,
                   return_rates: bool = False) -> tuple:
    """(C's velocity along the table, the turn rate theta_dot) per unit jaw speed, point tips at heights d_A
    (right jaw) and d_A_prime (left jaw) kept in contact, C on the table.

    The tips translate horizontally: x_left = x_C + x'(theta) moves at +v_L, x_right = x_C + x_A(theta) at
    -v_R. Differentiating both, v_L = c_dot + theta_dot dx'/dtheta and -v_R = c_dot + theta_dot dx_A/dtheta,
    two linear equations in (c_dot, theta_dot), solved here; dx/dtheta by central (or, at a landing,
    one-sided) differences of the brute-force contacts.  (nan, nan) where the rates cannot be formed (a tip
    leaves the part).
    return_rates: return (dx_A/dtheta, dx'/dtheta) instead."""
    v_L, v_R = JAW_SPEEDS[drive]
    p0 = pose(vertices, com, theta)
    rates = []
    for h, side in ((d_A, "right"), (d_A_prime, "left")):
        c = boundary_contact(p0, h, side)
        if c is None:
            return math.nan, math.nan
        x0 = float(c.point[0])
        xp = _contact_x(vertices, com, theta + _FD_STEP, h, side, p0.pivot)
        xm = _contact_x(vertices, com, theta - _FD_STEP, h, side, p0.pivot) if theta > _FD_STEP else None
        if xp is not None and xm is not None:
            rates.append((xp - xm) / (2 * _FD_STEP))
        elif xp is not None:
            rates.append((xp - x0) / _FD_STEP)
        elif xm is not None:
            rates.append((x0 - xm) / _FD_STEP)
        else:
            return math.nan, math.nan
    rate_A, rate_P = rates
    if return_rates:
        return rate_A, rate_P
    # [1, rate_P; 1, rate_A] (c_dot, theta_dot) = (v_L, -v_R)
    det = rate_A - rate_P
    if abs(det) < 1e-15:
        return math.nan, math.nan
    theta_dot = (-v_R - v_L) / det
    return v_L - theta_dot * rate_P, theta_dot


# ------------------------------------------------------------------------------------------------------------
# statics
# ------------------------------------------------------------------------------------------------------------
def _column(direction: np.ndarray, point: np.ndarray, L: float) -> np.ndarray:
    """Force row [F_x, F_z, M/L] of a unit force along `direction` applied at `point` (moment about the
    origin)."""
    return np.array([direction[0], direction[1], (point[0] * direction[1] - point[1] * direction[0]) / L])


def max_min_share(columns: np.ndarray, strict, signed: bool = False):
    """Solve  max t  s.t.  columns @ lam = 0,  sum(lam) = 1,  t <= lam_j for j in strict,
    lam >= 0 (or free in sign when signed=True; then `strict` should list every index).  An entry of `strict`
    may be a tuple of indices: then t <= the sum of those magnitudes (one force split over two cone edges).

    Returns (t*, lam) with t* = -inf and lam = None when infeasible.  `columns` is (3, k): each column is one
    force generator [F_x, F_z, M/L] (gravity included as a generator with its own magnitude)."""
    k = columns.shape[1]
    c = np.zeros(k + 1)
    c[-1] = -1.0
    A_eq = np.zeros((4, k + 1))
    A_eq[:3, :k] = columns
    A_eq[3, :k] = 1.0
    b_eq = np.array([0.0, 0.0, 0.0, 1.0])
    strict = [j if isinstance(j, (tuple, list)) else (j,) for j in strict]
    A_ub = np.zeros((len(strict), k + 1))
    for row, group in enumerate(strict):
        A_ub[row, list(group)] = -1.0  # t <= sum of the group's magnitudes
        A_ub[row, -1] = 1.0
    lam_bounds = (None, None) if signed else (0.0, None)
    bounds = [lam_bounds] * k + [(None, 1.0)]
    res = linprog(c, A_ub=A_ub, b_ub=np.zeros(len(strict)), A_eq=A_eq, b_eq=b_eq, bounds=bounds,
                  method="highs", options=_HIGHS_OPTIONS)
    if res.status == 2:
        return -math.inf, None
    if res.status != 0:
        raise RuntimeError(f"linprog failed: {res.message}")
    return float(-res.fun), res.x[:k]


@dataclass
class LPVerdict:
    """One predicate: the LP optimum t*, the verdict t* > STRICT_TOL, the signed margin, and (when it holds)
    the balancing force magnitudes per unit weight, keyed by force name."""

    share: float
    value: bool
    margin: float
    forces: dict = field(default_factory=dict)


def _verdict(names, columns, strict, want_margin: bool) -> LPVerdict:
    share, lam = max_min_share(columns, strict)
    value = bool(share > STRICT_TOL)
    forces = {}
    if value:
        w = lam[-1]
        forces = {nm: float(x / w) for nm, x in zip(names, lam, strict=True)}
    margin = math.nan
    if want_margin:
        margin, _ = max_min_share(columns, range(columns.shape[1]), signed=True)
    return LPVerdict(share=share, value=value, margin=margin, forces=forces)


@dataclass
class OracleResult:
    """Everything the oracle found at one sample (theta, dA, dA').  Lengths in input units, angles in rad,
    forces per unit weight.  Predicates are None when a tip has no contact (height above the part's top)."""

    theta: float
    d_A: float
    d_A_prime: float
    pose: Pose
    contact_A: Contact | None
    contact_A_prime: Contact | None
    a_prime_generators: tuple = ()     #: A' cone edge(s) used for `rolls`: "ccw", "cw" or both
    a_generators: tuple = ()           #: A cone edge(s): ("ccw",) under the brief's rule
    #: table cone edge(s): the left one where C slides right (drive "any")
    table_generators: tuple = ("left",)
    #: C's velocity along the table per unit jaw speed (nan for drive "any")
    c_dot: float = math.nan
    rolls: LPVerdict | None = None
    holds: LPVerdict | None = None
    jam_possible: LPVerdict | None = None
    #: the kept motion balances only with A pulling (the part turns ahead of A)
    ahead: LPVerdict | None = None

    @property
    def g(self) -> float:
        return self.pose.g

    @property
    def pivot(self) -> int:
        return self.pose.pivot

    @property
    def edge_A(self) -> int | None:
        return None if self.contact_A is None else self.contact_A.edge

    @property
    def edge_A_prime(self) -> int | None:
        return None if self.contact_A_prime is None else self.contact_A_prime.edge

    @property
    def x_A(self) -> float:
        return math.nan if self.contact_A is None else float(self.contact_A.point[0])

    @property
    def x_A_prime(self) -> float:
        return math.nan if self.contact_A_prime is None else float(self.contact_A_prime.point[0])

    @property
    def jams(self) -> bool | None:
        """jam_possible and not holds (meaningful in settling, g < 0); None unless both were evaluated."""
        if self.jam_possible is None or self.holds is None:
            return None
        return self.jam_possible.value and not self.holds.value


def evaluate_sample(vertices, com, mu_table: float, mu_tip: float, theta: float, d_A: float, d_A_prime: float,
                    predicates=("rolls", "holds", "jam_possible"), margins: bool = True,
                    a_cone: str = "ccw", drive: str = "any") -> OracleResult:
    """Brute-force evaluation at one sample: pose, contacts, and the LP verdicts named in `predicates`.

    vertices, com: canonical frame (see module doc); theta in rad; d_A, d_A_prime heights above the table in
    the vertices' length unit; mu_table, mu_tip the Coulomb coefficients.

    a_cone picks the cone edge of the A force: "ccw" (default, the rule of the brief: always n rotated by
    +alpha_t) or "slip" (a diagnostic alternative: the same sign rule as for A' -- ccw edge where the contact
    is right of C, x_A > 0, cw edge where x_A < 0, both where |x_A| is tiny -- i.e. friction opposing the slip
    theta_dot * x_A / sin(phi) along the edge).

    drive: "any" (the table force on its left cone edge) or one of JAW_SPEEDS, whose kinematics
    (`pivot_velocity`) pick the table's cone edge."""
    p = pose(vertices, com, theta)
    L = p.size
    cA = boundary_contact(p, d_A, "right")
    cAp = boundary_contact(p, d_A_prime, "left")
    res = OracleResult(theta=float(theta), d_A=float(d_A), d_A_prime=float(d_A_prime), pose=p,
                       contact_A=cA, contact_A_prime=cAp)
    if cA is None or cAp is None:
        return res

    at, ab = math.atan(mu_tip), math.atan(mu_table)
    xa = float(cA.point[0])
    if a_cone == "ccw":
        a_gens = ("ccw",)
    elif a_cone == "slip":
        a_gens = ("ccw",) if xa > STICK_TOL * L else ("cw",) if xa < -STICK_TOL * L else ("ccw", "cw")
    else:
        raise ValueError(a_cone)
    res.a_generators = a_gens
    colsA = [_column(_angle_vec(cA.phi + math.pi / 2 + (at if gname == "ccw" else -at)), cA.point, L)
             for gname in a_gens]
    namesA = [f"a_{gname}" if len(a_gens) > 1 else "a" for gname in a_gens]
    strictA = tuple(range(len(a_gens)))
    n_ang = cAp.phi + math.pi / 2
    col_ccw = _column(_angle_vec(n_ang + at), cAp.point, L)
    col_cw = _column(_angle_vec(n_ang - at), cAp.point, L)
    colC_left = _column(np.array([-math.sin(ab), math.cos(ab)]), np.zeros(2), L)
    colC_right = _column(np.array([math.sin(ab), math.cos(ab)]), np.zeros(2), L)
    colG = _column(np.array([0.0, -1.0]), p.com, L)
    if drive == "any":
        t_gens = ("left",)
    else:
        c_dot, theta_dot = pivot_velocity(vertices, com, theta, d_A, d_A_prime, drive)
        res.c_dot = c_dot
        # jaws that do not turn the part: no drive to speak of
        if not (theta_dot > 0) or c_dot > STILL_TOL * L:
            t_gens = ("left",)
        elif c_dot < -STILL_TOL * L:
            t_gens = ("right",)
        else:
            t_gens = ("left", "right")
    res.table_generators = t_gens
    colsC = [colC_left if t == "left" else colC_right for t in t_gens]
    namesC = [f"c_{t}" for t in t_gens] if len(t_gens) > 1 else ["c"]

    xp = float(cAp.point[0])
    if xp < -STICK_TOL * L:
        gens = ("ccw",)
    elif xp > STICK_TOL * L:
        gens = ("cw",)
    else:
        gens = ("ccw", "cw")
    res.a_prime_generators = gens

    if "rolls" in predicates:
        cols = colsA + [col_ccw if gname == "ccw" else col_cw for gname in gens] + colsC + [colG]
        names = namesA + [f"a_prime_{gname}" for gname in gens] + namesC + ["w"]
        res.rolls = _verdict(names, np.column_stack(cols), [strictA, len(cols) - 1], margins)
        if drive == "left-fixed" and t_gens == ("right",) and not res.rolls.value:
            # The left jaw still and C would slide left: the part may instead pivot about a sticking C, A'
            # lifting off (its contact recedes from the still jaw), pushed by A alone, if the right jaw turns
            # it forward that way (dx_A/dtheta < 0).  Rolls if that balance exists: A, the whole table cone,
            # gravity.
            rate_A, _ = pivot_velocity(vertices, com, theta, d_A, d_A_prime, drive, return_rates=True)
            if rate_A < 0:
                cols = colsA + [colC_left, colC_right, colG]
                alone = _verdict(namesA + ["c_left", "c_right", "w"], np.column_stack(cols),
                                 [strictA, len(cols) - 1], margins)
                if alone.value:
                    res.rolls = alone
                    res.a_prime_generators = ()
    if "ahead" in predicates:
        # the contacts-kept motion balanced with A PULLING (its force reversed): gravity turns the part faster
        # than the jaws, so a settling part held by C and A' turns ahead of A
        cols = ([-c for c in colsA] + [col_ccw if gname == "ccw" else col_cw for gname in gens] + colsC
                + [colG])
        names = namesA + [f"a_prime_{gname}" for gname in gens] + namesC + ["w"]
        res.ahead = _verdict(names, np.column_stack(cols), [strictA, len(cols) - 1], margins)
    if "holds" in predicates:
        cols = [col_ccw, col_cw] + colsC + [colG]
        res.holds = _verdict(["a_prime_ccw", "a_prime_cw"] + namesC + ["w"], np.column_stack(cols),
                             [len(cols) - 1], margins)
    if "jam_possible" in predicates:
        cols = colsA + [col_ccw, col_cw] + colsC + [colG]
        res.jam_possible = _verdict(namesA + ["a_prime_ccw", "a_prime_cw"] + namesC + ["w"],
                                    np.column_stack(cols), [strictA, len(cols) - 1], margins)
    return res
