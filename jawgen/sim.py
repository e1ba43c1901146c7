"""Physics verification of a compensatory grasp with MuJoCo (optional extra: ``pip install jawgen[sim]``).

A rigid-body check of what the quasi-static design promises: the toppling tips A and A' topple the part from
its resting pose to the target angle θd with the pivot C kept on the table (paper, Section 4, Figures 3-7),
the fixturing tips B and B' first touch at θd (accessibility, Section 5.1), and the four tips hold the part
once it is lifted off the table (form closure, Section 5.2).

Frames and units follow the rest of jawgen: millimetres, radians, float64 at the interface; X horizontal (the
closing direction), Z up, the table is z = 0, Y along the part's thickness with y = 0 its mid-plane. θ is the
part's counter-clockwise rotation in the XZ plane seen with X right and Z up, which is a *negative* rotation
about MuJoCo's +Y axis (a right-handed rotation about +Y turns +Z towards +X). The MJCF model is written in SI
units (metres, kilograms, seconds), the units MuJoCo's default contact parameters are tuned for.

``mujoco`` is imported inside the functions that need it; without it they raise
:class:`MujocoNotInstalledError`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from . import errors
from .constants import tol

__all__ = [
    "DEFAULT_DENSITY",
    "POINT_TIP_RADIUS",
    "MujocoNotInstalledError",
    "SimSetup",
    "SimResult",
    "prism_mass_properties",
    "tip_touch_x",
    "place_tip",
    "build_mjcf",
    "simulate",
    "verify",
]

DEFAULT_DENSITY = 1.2e-6
"""Default part density, kg/mm^3 (1.2 g/cm^3, a typical moulded plastic)."""

POINT_TIP_RADIUS = 0.05
"""Capsule radius (mm) used for a point tip (``tip_radius = 0``): MuJoCo needs a solid of non-zero size."""

RIGHT_TIP_NAMES = ("A", "B")
LEFT_TIP_NAMES = ("A_prime", "B_prime")

_MM = 1e-3  # metres per millimetre: the MJCF model is in SI units


class MujocoNotInstalledError(errors.MissingExtra):
    """Raised when the simulation is asked for and the ``mujoco`` package is missing (a MissingExtra)."""


#: jaw drives the simulation models (`[gripper] drive`; "any" is simulated as "symmetric")
SIM_DRIVES = ("symmetric", "left-fixed", "right-fixed")


def install_command(extra: str = "sim", package_dir=None) -> str:
    """The pip command that installs jawgen's optional `extra` (default the simulation's) here
    (jawgen.errors.install_command)."""
    return errors.install_command(extra, package_dir)


def _import_mujoco():
    try:
        import mujoco
    except ImportError as exc:  # the optional extra is missing (or broken)
        raise MujocoNotInstalledError("jawgen.sim", "sim", "mujoco", "the MuJoCo physics engine") from exc
    return mujoco


# ------------------------------------------------------------------------------------------------------------
# Values
# ------------------------------------------------------------------------------------------------------------


class _FrozenDict(dict):
    """A dict that refuses changes; unlike a mapping proxy it pickles (batch runs send values across
    processes) and serialises with json."""

    def _readonly(self, *args, **kwargs):
        raise TypeError("this mapping is read-only; make a new value (dataclasses.replace) instead")

    __setitem__ = __delitem__ = clear = pop = popitem = setdefault = update = __ior__ = _readonly

    def __reduce__(self):
        return (type(self), (dict(self),))


def _frozen_array(value, name: str, shape_tail: tuple[int, ...]) -> np.ndarray:
    arr = np.array(value, dtype=np.float64)
    if arr.ndim != len(shape_tail) + 1 or arr.shape[1:] != shape_tail:
        want = "(n, " + ", ".join(map(str, shape_tail)) + ")"
        raise ValueError(f"{name} must be an array of shape {want}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must hold finite numbers; replace NaN/inf values")
    arr.setflags(write=False)
    return arr


def _check_number(value, name: str, *, low: float | None = None, strict: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f"{name} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if low is not None and (value <= low if strict else value < low):
        raise ValueError(f"{name} must be {'>' if strict else '>='} {low}, got {value!r}")
    return value


def _check_tips(tips, name: str, names: tuple[str, ...], required: tuple[str, ...]) -> Mapping[str, tuple]:
    if not isinstance(tips, Mapping):
        raise ValueError(f"{name} must be a dict name -> (x, z), got {type(tips).__name__}")
    out = {}
    for key, point in tips.items():
        if key not in names:
            raise ValueError(f"{name} has an unknown tip {key!r}; allowed names are {names}")
        p = np.asarray(point, dtype=np.float64)
        if p.shape != (2,) or not np.all(np.isfinite(p)):
            raise ValueError(f"{name}[{key!r}] must be a finite (x, z) pair in mm, got {point!r}")
        out[key] = (float(p[0]), float(p[1]))
    for key in required:
        if key not in out:
            raise ValueError(f"{name} must contain tip {key!r} (the toppling/constraining tip)")
    return _FrozenDict(out)


def _check_pieces(pieces, name: str) -> tuple[np.ndarray, ...] | None:
    if pieces is None:
        return None
    out = []
    for k, piece in enumerate(pieces):
        arr = _frozen_array(piece, f"{name}[{k}]", (2,))
        if len(arr) < 3:
            raise ValueError(f"{name}[{k}] needs at least 3 vertices (a convex polygon), got {len(arr)}")
        out.append(arr)
    if not out:
        raise ValueError(f"{name} is empty; pass None to use the tip capsules instead")
    return tuple(out)


@dataclass(frozen=True, eq=False)
class SimSetup:
    """One grasp to simulate. Lengths in mm, angles in rad, mass in kg, forces in N, world frame (module doc).

    outline: (n, 2) convex outline of the part in the XZ plane at θ = 0, counter-clockwise, pivot C at (0, 0)
    and
        the resting edge C -> next vertex on the table along +X. Stored starting at C (outline[0] = C).
    com: (2,) centre of mass (x, z) at θ = 0.  thickness: extent along Y, centred on y = 0.
    right_tips / left_tips: name -> (x, z) of the tip capsule axes with that jaw at its zero position ("A",
    "B" on
        the right jaw, "A_prime", "B_prime" on the left); at zero A and A' just touch the part at θ = 0.
    right_jaw_pieces / left_jaw_pieces: optional convex polygons (k, 2), same coordinates, extruded along Y
    over
        thickness + 2 mm; when given, the full run uses them instead of the tip capsules.
    mass: None gives DEFAULT_DENSITY x area x thickness. The inertia is that of the uniform extruded polygon.
    tip_radius: 0 means point tips, simulated as capsules of radius POINT_TIP_RADIUS.
    The remaining fields set the gripper motion (close_speed, opening, lift_height, lift_speed) and the
    verdict tolerances (angle_tol, pivot_tol, slip_tol); settle_time, hold_time and max_time (None: derived
    from the stroke) bound the run, jaw_mass is each jaw's moving mass.
    drive: "symmetric" (both jaws close at close_speed, coupled), "left-fixed" / "right-fixed" (that jaw stays
    at
        its open position, the other closes at 2 × close_speed, the same closing rate, pushing the part to
        it).
    """

    outline: np.ndarray
    com: np.ndarray
    thickness: float
    mu_table: float
    mu_tip: float
    tip_radius: float
    right_tips: Mapping[str, tuple]
    left_tips: Mapping[str, tuple]
    target_angle: float
    mass: float | None = None
    grip_force: float = 20.0
    close_speed: float = 5.0
    opening: float = 3.0
    lift_height: float = 20.0
    lift_speed: float = 20.0
    angle_tol: float = math.radians(1.0)
    pivot_tol: float = 0.2
    slip_tol: float = 0.5
    settle_time: float = 0.2
    hold_time: float = 0.3
    max_time: float | None = None
    jaw_mass: float = 0.05
    right_jaw_pieces: tuple | None = None
    left_jaw_pieces: tuple | None = None
    drive: str = "symmetric"

    def __post_init__(self):
        if self.drive not in SIM_DRIVES:
            raise ValueError(f"drive must be one of {SIM_DRIVES}, got {self.drive!r}")
        outline = _frozen_array(self.outline, "outline", (2,))
        if len(outline) < 3:
            raise ValueError(f"outline needs at least 3 vertices, got {len(outline)}")
        at_c = np.flatnonzero(np.hypot(outline[:, 0], outline[:, 1]) <= tol.coincident)
        if len(at_c) == 1 and at_c[0] != 0:  # start the vertex list at C, keeping the counter-clockwise order
            outline = np.roll(outline, -int(at_c[0]), axis=0)
            outline.setflags(write=False)
        if np.hypot(*outline[0]) > tol.coincident:
            raise ValueError(f"outline[0] must be the pivot C at (0, 0), got {outline[0].tolist()}; "
                             "translate it")
        if abs(outline[1, 1]) > tol.coincident or outline[1, 0] <= 0:
            raise ValueError(
                "the vertex after C must lie on the table along +X (resting edge v1->v2), got "
                f"{outline[1].tolist()}; pass the outline counter-clockwise in its resting pose"
            )
        if outline[:, 1].min() < -tol.coincident:
            raise ValueError("outline must lie on or above the table (z >= 0) in its resting pose")
        edges = np.roll(outline, -1, axis=0) - outline
        cross = edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1] - edges[:, 1] * np.roll(edges, -1,
                                                                                       axis=0)[:, 0]
        if np.any(cross <= 0):
            raise ValueError("outline must be strictly convex and counter-clockwise; pass its convex hull, "
                             "CCW")
        object.__setattr__(self, "outline", outline)
        com = np.array(self.com, dtype=np.float64)
        if com.shape != (2,) or not np.all(np.isfinite(com)):
            raise ValueError(f"com must be a finite (x, z) pair in mm, got {self.com!r}")
        com.setflags(write=False)
        object.__setattr__(self, "com", com)
        for name in ("thickness", "grip_force", "close_speed", "lift_speed", "angle_tol", "pivot_tol",
                     "slip_tol", "jaw_mass"):
            object.__setattr__(self, name, _check_number(getattr(self, name), name, low=0.0, strict=True))
        for name in ("mu_table", "mu_tip", "tip_radius", "opening", "lift_height", "settle_time",
                     "hold_time"):
            object.__setattr__(self, name, _check_number(getattr(self, name), name, low=0.0))
        target = _check_number(self.target_angle, "target_angle", low=0.0, strict=True)
        if target >= math.pi:
            raise ValueError(f"target_angle is in radians and must be below pi, got {target!r}")
        object.__setattr__(self, "target_angle", target)
        if self.max_time is not None:
            object.__setattr__(self, "max_time", _check_number(self.max_time, "max_time", low=0.0,
                                                               strict=True))
        if self.mass is None:
            area = 0.5 * float(np.sum(cross_products(outline)))
            object.__setattr__(self, "mass", DEFAULT_DENSITY * area * self.thickness)
        else:
            object.__setattr__(self, "mass", _check_number(self.mass, "mass", low=0.0, strict=True))
        object.__setattr__(
            self, "right_tips", _check_tips(self.right_tips, "right_tips", RIGHT_TIP_NAMES, ("A",)))
        object.__setattr__(
            self, "left_tips", _check_tips(self.left_tips, "left_tips", LEFT_TIP_NAMES, ("A_prime",)))
        object.__setattr__(self, "right_jaw_pieces", _check_pieces(self.right_jaw_pieces, "right_jaw_pieces"))
        object.__setattr__(self, "left_jaw_pieces", _check_pieces(self.left_jaw_pieces, "left_jaw_pieces"))
        if (self.right_jaw_pieces is None) != (self.left_jaw_pieces is None):
            raise ValueError("give both right_jaw_pieces and left_jaw_pieces, or neither")

    @property
    def capsule_radius(self) -> float:
        """Radius (mm) of the simulated tip capsules: tip_radius, or POINT_TIP_RADIUS for point tips."""
        return self.tip_radius if self.tip_radius > 0 else POINT_TIP_RADIUS

    @property
    def width(self) -> float:
        """Extent of the outline along X (mm): bounds how far a jaw can usefully close."""
        return float(np.ptp(self.outline[:, 0]))


@dataclass(frozen=True, eq=False)
class SimResult:
    """Outcome of one simulated run. Angles rad, lengths mm, times s (``to_dict`` converts angles to degrees).

    run: "toppling" (A and A' only) or "full" (all tips, or the jaw pieces).
    success: the run's verdict (see ``simulate``); reasons: why it failed, in words; notes: other
    observations.
    final_angle: θ at the end of the closing phase.  max_angle: the largest θ reached while closing.
    first_touch: tip name -> θ at its first contact with the part, None if it never touched.
    touching_at_end: tip name -> in contact at the end of the closing phase.
    reached_target: θ came within angle_tol of θd while the pivot stayed within pivot_tol of the table.
    c_lifted: the lowest part vertex rose more than pivot_tol above the table before the target was reached
        (toppling run) or during closing (full run).  max_pivot_lift_mm: the largest such height.
    stalled: closing ended with both jaws stopped at their force limit short of θd (the part jammed).
    slid_back: θ rose by more than angle_tol, then fell back by more than angle_tol, short of θd.
    wrong_way: θ went below -angle_tol: the part toppled clockwise, about its right-hand vertex.
    held_after_lift: after lifting, the part moved by at most slip_tol and turned by at most angle_tol
    relative
        to the jaws (full run only; None for the toppling run).  lift_slip_mm, lift_rotation: those measures.
    max_tilt: the largest out-of-plane tilt of the part (its Y axis away from world Y).
    sim_time_s / wall_time_s: simulated and wall-clock duration; steps: number of 1 ms steps.
    t, angle, pivot_lift, separation: (m,) time series of the closing phase (s, rad, mm, mm); separation is
        x_A - x_A' of the tip axes.
    """

    run: str
    success: bool
    final_angle: float
    max_angle: float
    target_angle: float
    first_touch: Mapping[str, float | None]
    touching_at_end: Mapping[str, bool]
    reached_target: bool
    c_lifted: bool
    max_pivot_lift_mm: float
    stalled: bool
    slid_back: bool
    wrong_way: bool
    held_after_lift: bool | None
    lift_slip_mm: float | None
    lift_rotation: float | None
    max_tilt: float
    sim_time_s: float
    wall_time_s: float
    steps: int
    reasons: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()
    t: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    angle: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    pivot_lift: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    separation: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)

    def to_dict(self, series: bool = False) -> dict:
        """JSON-ready summary: angles in degrees (keys ``*_deg``), lengths in mm, times in s.

        series=True adds the closing-phase time series (``t_s``, ``angle_deg``, ``pivot_lift_mm``,
        ``separation_mm``) as lists.
        """

        def deg(v):
            return None if v is None else float(np.degrees(v))

        out = {
            "run": self.run,
            "success": bool(self.success),
            "target_angle_deg": deg(self.target_angle),
            "final_angle_deg": deg(self.final_angle),
            "max_angle_deg": deg(self.max_angle),
            "first_touch_deg": {k: deg(v) for k, v in self.first_touch.items()},
            "touching_at_end": {k: bool(v) for k, v in self.touching_at_end.items()},
            "all_touching_at_end": bool(all(self.touching_at_end.values())),
            "reached_target": bool(self.reached_target),
            "c_lifted": bool(self.c_lifted),
            "max_pivot_lift_mm": float(self.max_pivot_lift_mm),
            "stalled": bool(self.stalled),
            "slid_back": bool(self.slid_back),
            "wrong_way": bool(self.wrong_way),
            "held_after_lift": None if self.held_after_lift is None else bool(self.held_after_lift),
            "lift_slip_mm": None if self.lift_slip_mm is None else float(self.lift_slip_mm),
            "lift_rotation_deg": deg(self.lift_rotation),
            "max_tilt_deg": deg(self.max_tilt),
            "sim_time_s": float(self.sim_time_s),
            "wall_time_s": float(self.wall_time_s),
            "steps": int(self.steps),
            "reasons": list(self.reasons),
            "notes": list(self.notes),
        }
        if series:
            out["t_s"] = self.t.tolist()
            out["angle_deg"] = np.degrees(self.angle).tolist()
            out["pivot_lift_mm"] = self.pivot_lift.tolist()
            out["separation_mm"] = self.separation.tolist()
        return out


# ------------------------------------------------------------------------------------------------------------
# Geometry
# ------------------------------------------------------------------------------------------------------------


def cross_products(polygon: np.ndarray) -> np.ndarray:
    """(n,) cross products x_i z_{i+1} - x_{i+1} z_i of a closed polygon (n, 2): twice the signed fan
    areas."""
    p = np.asarray(polygon, dtype=np.float64)
    q = np.roll(p, -1, axis=0)
    return p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]


def prism_mass_properties(outline, thickness: float, mass: float) -> tuple[np.ndarray, np.ndarray]:
    """Centroid and inertia of a uniform prism: the polygon ``outline`` (n, 2) in XZ extruded over
    ±thickness/2.

    Returns (centroid (3,) in mm, inertia (3, 3) in kg mm^2 about the centroid, axes X, Y, Z) for the given
    mass (kg). Uses the polygon's second moments by the shoelace formulas; the Y extent adds m t^2/12 to Ixx
    and Izz.
    """
    p = np.asarray(outline, dtype=np.float64)
    q = np.roll(p, -1, axis=0)
    c = cross_products(p)
    area = 0.5 * c.sum()
    if area <= 0:
        raise ValueError("outline must be counter-clockwise with positive area")
    x0, z0, x1, z1 = p[:, 0], p[:, 1], q[:, 0], q[:, 1]
    cx = np.sum((x0 + x1) * c) / (6 * area)
    cz = np.sum((z0 + z1) * c) / (6 * area)
    sxx = np.sum(c * (x0 * x0 + x0 * x1 + x1 * x1)) / 12 - area * cx * cx  # ∫ x'^2 dA about the centroid
    szz = np.sum(c * (z0 * z0 + z0 * z1 + z1 * z1)) / 12 - area * cz * cz
    sxz = np.sum(c * (x0 * z1 + 2 * x0 * z0 + 2 * x1 * z1 + x1 * z0)) / 24 - area * cx * cz
    rho_t = mass / area  # mass per unit area of the XZ section
    ty = mass * thickness**2 / 12
    inertia = np.array([
        [rho_t * szz + ty, 0.0, -rho_t * sxz],
        [0.0, rho_t * (sxx + szz), 0.0],
        [-rho_t * sxz, 0.0, rho_t * sxx + ty],
    ])
    return np.array([cx, 0.0, cz]), inertia


def _rotate(points: np.ndarray, theta: float) -> np.ndarray:
    """Points (n, 2) in XZ turned counter-clockwise by θ (rad) about the origin (the pivot C)."""
    c, s = math.cos(theta), math.sin(theta)
    return points @ np.array([[c, s], [-s, c]])


def tip_touch_x(outline, theta: float, height, side: str, tip_radius: float) -> np.ndarray:
    """x (mm) of a tip axis at ``height`` (mm, scalar or (m,)) that touches the part turned by θ about C from
    ``side``.

    The part is ``outline`` (n, 2) turned counter-clockwise by θ about C = (0, 0); "right" gives the
    right-most, "left" the left-most point of the part dilated by tip_radius at that height (the Minkowski
    sum's boundary is the edges offset along their normals plus the vertex circles, so the extreme candidate
    is exact). Raises ValueError if the height misses the dilated part.
    """
    if side not in ("right", "left"):
        raise ValueError(f"side must be 'right' or 'left', got {side!r}")
    p = _rotate(np.asarray(outline, dtype=np.float64), theta)
    h = np.atleast_1d(np.asarray(height, dtype=np.float64))[:, None]  # (m, 1)
    r = float(tip_radius)
    q = np.roll(p, -1, axis=0)
    d = q - p
    normal = np.stack([d[:, 1], -d[:, 0]], axis=1) / np.hypot(d[:, 0], d[:, 1])[:, None]  # outward for CCW
    a = p + r * normal  # offset edge a -> a + d
    with np.errstate(all="ignore"):  # horizontal edges are masked out below
        s = (h - a[:, 1]) / d[:, 1]
        edge_x = a[:, 0] + s * d[:, 0]
    edge_ok = (np.abs(d[:, 1]) > tol.horizontal_edge) & (s >= 0) & (s <= 1)
    dz = h - p[:, 1]
    half = np.sqrt(np.clip(r * r - dz * dz, 0.0, None))
    vert_ok = np.abs(dz) <= r
    sign = 1.0 if side == "right" else -1.0
    cand = np.concatenate([
        np.where(edge_ok, sign * edge_x, -np.inf),
        np.where(vert_ok, sign * (p[:, 0] + half), -np.inf),
        np.where(vert_ok, sign * (p[:, 0] - half), -np.inf),
    ], axis=1)
    best = cand.max(axis=1)
    if not np.all(np.isfinite(best)):
        bad = np.atleast_1d(np.asarray(height, dtype=np.float64))[~np.isfinite(best)]
        raise ValueError(f"height {bad.tolist()} mm misses the part at θ = {math.degrees(theta):.3f}°; "
                         f"choose a height within the part's z-range ± tip_radius")
    out = sign * best
    return out if np.ndim(height) else out[0]


def place_tip(outline, theta: float, height, side: str, anchor_height: float, tip_radius: float):
    """x (mm, world, jaw at zero) of a tip at ``height`` that first meets the part when it has turned to θ.

    The jaw on ``side`` is located by its anchor tip (A on the right, A' on the left, at anchor_height)
    touching the part: at θ = 0 this is the jaw's zero position, at θ the jaw has moved by
    tip_touch_x(θ, anchor) - tip_touch_x(0, anchor) relative to C. The returned x puts the tip on the part's
    dilated boundary at θ in that jaw frame. Valid while C stays the pivot on the table (before the next edge
    lands) and the anchor tip keeps contact; it does not check that earlier poses miss the tip
    (accessibility).
    """
    shift = tip_touch_x(outline, theta, anchor_height, side, tip_radius) - tip_touch_x(
        outline, 0.0, anchor_height, side, tip_radius)
    return tip_touch_x(outline, theta, height, side, tip_radius) - shift


# ------------------------------------------------------------------------------------------------------------
# Model
# ------------------------------------------------------------------------------------------------------------


def _fmt(values) -> str:
    return " ".join(f"{float(v):.10g}" for v in np.ravel(values))


def _extrude(polygon: np.ndarray, half_y: float) -> np.ndarray:
    """(2k, 3) vertices of the polygon (k, 2) in XZ extruded over y in [-half_y, half_y]."""
    k = len(polygon)
    v = np.empty((2 * k, 3))
    v[:k, 0] = v[k:, 0] = polygon[:, 0]
    v[:k, 2] = v[k:, 2] = polygon[:, 1]
    v[:k, 1] = -half_y
    v[k:, 1] = half_y
    return v


def _use_pieces(setup: SimSetup, tips: str) -> bool:
    return tips == "all" and setup.right_jaw_pieces is not None


def _tip_names(setup: SimSetup, tips: str) -> tuple[tuple[str, str, tuple], ...]:
    """(name, side, (x, z)) of the tips of this run, right jaw first."""
    keep = ("A", "A_prime") if tips == "toppling" else RIGHT_TIP_NAMES + LEFT_TIP_NAMES
    out = [(n, "right", setup.right_tips[n]) for n in RIGHT_TIP_NAMES if n in setup.right_tips and n in keep]
    out += [(n, "left", setup.left_tips[n]) for n in LEFT_TIP_NAMES if n in setup.left_tips and n in keep]
    return tuple(out)


#: MuJoCo's contact softness for every pair: time constant 2 dt, critically damped (LIBRARY-NOTES: 0.02 blew
#: up)
_SOLREF = "0.002 1"
#: harder impedance than the default 0.9 0.95: at the 20 N clamp it cut tip penetration from 0.32 mm to
#: 0.03 mm and the overshoot past the B/B' touch from 0.3° to 0.03° (docs/simulation.md)
_SOLIMP = "0.99 0.999 0.001"


def _full_inertia(setup: SimSetup) -> str:
    """The part's fullinertia attribute (kg m², about the given COM): the uniform prism's inertia, in MJCF's
    order Ixx Iyy Izz Ixy Ixz Iyz."""
    centroid, inertia = prism_mass_properties(setup.outline, setup.thickness, setup.mass)
    del centroid  # the given COM is used: a non-uniform part keeps the uniform prism's spread about it
    inertia_si = inertia * _MM**2
    return _fmt([inertia_si[0, 0], inertia_si[1, 1], inertia_si[2, 2], inertia_si[0, 1], inertia_si[0, 2],
                 inertia_si[1, 2]])


def _jaw_geoms(setup: SimSetup, tips: str, half_part: float, half_tip: float):
    """(assets, jaw_geoms, contact_geoms) of the MJCF: the part's mesh and the jaw pieces' meshes (<mesh>
    lines), {side: the jaw's <geom> lines} (pieces, or capsule tips of radius capsule_radius) and the names
    of the geoms that touch the part. half_part, half_tip: half widths (mm) along y."""
    s = setup
    assets = [f'<mesh name="part" vertex="{_fmt(_extrude(s.outline, half_part) * _MM)}"/>']
    jaw_geoms = {"right": [], "left": []}
    contact_geoms = []
    if _use_pieces(s, tips):
        for side, pieces in (("right", s.right_jaw_pieces), ("left", s.left_jaw_pieces)):
            for k, piece in enumerate(pieces):
                name = f"{side}_piece{k}"
                assets.append(f'<mesh name="{name}" vertex="{_fmt(_extrude(piece, half_tip) * _MM)}"/>')
                jaw_geoms[side].append(f'<geom name="{name}" type="mesh" mesh="{name}" rgba=".6 .6 .7 1"/>')
                contact_geoms.append(name)
    else:
        r = s.capsule_radius * _MM
        for name, side, (x, z) in _tip_names(s, tips):
            ft = _fmt([x * _MM, -half_tip * _MM, z * _MM, x * _MM, half_tip * _MM, z * _MM])
            jaw_geoms[side].append(f'<geom name="tip_{name}" type="capsule" fromto="{ft}" size="{r:.10g}"/>')
            contact_geoms.append(f"tip_{name}")
    return assets, jaw_geoms, contact_geoms


def _contact_pairs(setup: SimSetup, contact_geoms) -> list[str]:
    """The explicit <pair> lines: part-table with mu_table, part-each jaw geom with mu_tip (torsional 0.005,
    rolling 1e-4)."""
    fr_tip = _fmt([setup.mu_tip, setup.mu_tip, 0.005, 1e-4, 1e-4])
    fr_table = _fmt([setup.mu_table, setup.mu_table, 0.005, 1e-4, 1e-4])
    pairs = [f'<pair geom1="part" geom2="table" condim="3" friction="{fr_table}" solref="{_SOLREF}" '
             f'solimp="{_SOLIMP}"/>']
    pairs += [f'<pair geom1="part" geom2="{g}" condim="3" friction="{fr_tip}" solref="{_SOLREF}" '
              f'solimp="{_SOLIMP}"/>'
              for g in contact_geoms]
    return pairs


def build_mjcf(setup: SimSetup, tips: str = "all") -> str:
    """MJCF (XML string, SI units) of the grasp: table, free part, two force-limited jaws on a common lift.

    tips="toppling" keeps only the capsules A and A'; tips="all" adds B and B', or uses the jaw pieces when
    the setup has them. Contacts are explicit <pair>s (all geoms have contype = conaffinity = 0), so each pair
    gets exactly mu_table or mu_tip instead of MuJoCo's default maximum of the two geoms' friction.
    """
    if tips not in ("all", "toppling"):
        raise ValueError(f"tips must be 'all' or 'toppling', got {tips!r}")
    s = setup
    half_part = 0.5 * s.thickness
    half_tip = half_part + 1.0  # tips and jaw pieces overhang the part by 1 mm on each side
    full = _full_inertia(s)
    solref, solimp = _SOLREF, _SOLIMP
    kp = s.grip_force / (0.5 * _MM)  # the force limit is reached 0.5 mm behind the target
    kv = 2.0 * math.sqrt(kp * s.jaw_mass)  # critically damped servo
    lift_mass = 0.1
    jaws_mass = lift_mass + 2 * s.jaw_mass
    kp_lift = 1e5
    kv_lift = 2.0 * math.sqrt(kp_lift * jaws_mass)
    lift_force = 50.0 + 100.0 * s.mass * 9.81

    assets, jaw_geoms, contact_geoms = _jaw_geoms(s, tips, half_part, half_tip)
    pairs = _contact_pairs(s, contact_geoms)
    com = _fmt([s.com[0] * _MM, 0.0, s.com[1] * _MM])
    jaw_inertia = _fmt([1e-5, 1e-5, 1e-5])
    return f"""<mujoco model="jawgen-grasp">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="0.001" gravity="0 0 -9.81" cone="elliptic" impratio="10" noslip_iterations="10"
          integrator="implicitfast"/>
  <default><geom contype="0" conaffinity="0" solref="{solref}" solimp="{solimp}"/></default>
  <asset>
    {chr(10).join('    ' + a for a in assets).strip()}
  </asset>
  <worldbody>
    <geom name="table" type="plane" size="0.5 0.5 0.01" rgba=".8 .8 .8 1"/>
    <body name="part" pos="0 0 0">
      <freejoint name="part"/>
      <inertial pos="{com}" mass="{s.mass:.10g}" fullinertia="{full}"/>
      <geom name="part" type="mesh" mesh="part" rgba=".9 .5 .2 1"/>
    </body>
    <body name="lift" pos="0 0 0" gravcomp="1">
      <joint name="lift" type="slide" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="{lift_mass}" diaginertia="{jaw_inertia}"/>
      <body name="right_jaw" pos="0 0 0" gravcomp="1">
        <joint name="right" type="slide" axis="1 0 0"/>
        <inertial pos="0 0 0" mass="{s.jaw_mass:.10g}" diaginertia="{jaw_inertia}"/>
        {chr(10).join('        ' + g for g in jaw_geoms['right']).strip()}
      </body>
      <body name="left_jaw" pos="0 0 0" gravcomp="1">
        <joint name="left" type="slide" axis="1 0 0"/>
        <inertial pos="0 0 0" mass="{s.jaw_mass:.10g}" diaginertia="{jaw_inertia}"/>
        {chr(10).join('        ' + g for g in jaw_geoms['left']).strip()}
      </body>
    </body>
  </worldbody>
  <contact>
    {chr(10).join('    ' + p for p in pairs).strip()}
  </contact>
  <actuator>
    <position name="right" joint="right" kp="{kp:.10g}" kv="{kv:.10g}" forcelimited="true"
              forcerange="{-s.grip_force:.10g} {s.grip_force:.10g}"/>
    <position name="left" joint="left" kp="{kp:.10g}" kv="{kv:.10g}" forcelimited="true"
              forcerange="{-s.grip_force:.10g} {s.grip_force:.10g}"/>
    <position name="lift" joint="lift" kp="{kp_lift:.10g}" kv="{kv_lift:.10g}" forcelimited="true"
              forcerange="{-lift_force:.10g} {lift_force:.10g}"/>
  </actuator>
</mujoco>
"""


# ------------------------------------------------------------------------------------------------------------
# Simulation
# ------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class _Trace:
    """Closing-phase series: t (m,) s, angle (m,) rad, lift (m,) mm (lowest part vertex), sep (m,) mm
    (x_A - x_A'), tilt (m,) rad, touch (m, k) bool per tip; end: why closing stopped ("target", "c_lifted",
    "stalled", "closed", "timeout")."""

    t: np.ndarray
    angle: np.ndarray
    lift: np.ndarray
    sep: np.ndarray
    tilt: np.ndarray
    touch: np.ndarray
    end: str


def _tip_classifier(model, mujoco, setup: SimSetup, tips: str):
    """Map contacts to tips: (names (k,), per-geom tip index (ngeom,), per-geom jaw 0 right / 1 left (ngeom,),
    jaw of each tip (k,), tip axes (k, 2) mm at jaw zero). Non-tip geoms map to -1.

    Capsule tips map by geom id. Jaw pieces (tip index -2) map each contact to the nearest named tip of that
    jaw, measured in the jaw's frame, so B and B' are told apart on a one-piece jaw.
    """
    named = _tip_names(setup, tips) if not _use_pieces(setup, tips) else _tip_names(setup, "all")
    names = tuple(n for n, _, _ in named)
    xz = np.array([p for _, _, p in named], dtype=np.float64).reshape(-1, 2)
    side_of_tip = np.array([0 if sd == "right" else 1 for _, sd, _ in named], dtype=np.int64)
    geom_tip = np.full(model.ngeom, -1, dtype=np.int64)
    geom_side = np.full(model.ngeom, -1, dtype=np.int64)
    for g in range(model.ngeom):
        gname = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
        if gname.startswith("tip_"):
            k = names.index(gname[4:])
            geom_tip[g], geom_side[g] = k, side_of_tip[k]
        elif gname.startswith("right_piece") or gname.startswith("left_piece"):
            geom_tip[g], geom_side[g] = -2, 0 if gname.startswith("right") else 1
    return names, geom_tip, geom_side, side_of_tip, xz


def _touching(data, geom_tip, geom_side, side_of_tip, tip_xz, jaw_x, lift_z) -> np.ndarray:
    """(k,) bool: which tips are in contact (penetration depth >= 0) with the part in this step."""
    out = np.zeros(len(side_of_tip), dtype=bool)
    n = data.ncon
    if n == 0:
        return out
    pair = data.contact.geom[:n]
    hit = data.contact.dist[:n] <= 0.0
    other = np.where(geom_tip[pair[:, 0]] != -1, pair[:, 0], pair[:, 1])  # the part and the table map to -1
    tip = geom_tip[other]
    out[tip[hit & (tip >= 0)]] = True
    piece = hit & (tip == -2)
    if np.any(piece):
        side = geom_side[other[piece]]
        pos = data.contact.pos[:n][piece] / _MM  # mm, world
        local = np.stack([pos[:, 0] - jaw_x[side], pos[:, 2] - lift_z], axis=1)  # in the jaw's frame
        dist = np.hypot(local[:, None, 0] - tip_xz[None, :, 0], local[:, None, 1] - tip_xz[None, :, 1])
        dist[side[:, None] != side_of_tip[None, :]] = np.inf
        out[np.argmin(dist, axis=1)] = True
    return out


def _part_pose(data, body: int, verts: np.ndarray) -> tuple[float, float, float, np.ndarray]:
    """θ (rad, counter-clockwise in XZ), tilt (rad), lowest vertex height (mm), body position (3,) in mm."""
    R = data.xmat[body]  # row-major 3x3
    theta = math.atan2(R[6], R[0])  # the body x axis is (cos θ, ·, sin θ): counter-clockwise seen from -Y
    tilt = math.acos(min(1.0, abs(R[4])))
    low = (data.xpos[body, 2] + float(np.min(verts @ R[6:9]))) / _MM
    return theta, tilt, low, data.xpos[body] / _MM


def _close(model, data, mujoco, setup: SimSetup, tips: str, ids: dict, classify) -> _Trace:
    """Ramp both jaw targets inwards at close_speed until the run's stop condition; returns the trace."""
    s = setup
    dt = model.opt.timestep
    names, geom_tip, geom_side, side_of_tip, tip_xz = classify
    stroke = s.opening + s.width  # no jaw closes further than the part is wide
    t_max = s.max_time if s.max_time is not None else stroke / s.close_speed + 2 * s.settle_time + 0.5
    n_max = int(math.ceil(t_max / dt))
    settle_steps = max(1, int(round(s.settle_time / dt)))
    a_x = s.right_tips["A"][0] - s.left_tips["A_prime"][0]
    slow = 0.2 * s.close_speed * _MM  # of the closing rate, 10 % of the commanded 2 x close_speed
    lift_abort = max(5 * s.pivot_tol, 1.0)
    t = np.empty(n_max)
    angle = np.empty(n_max)
    lift = np.empty(n_max)
    sep = np.empty(n_max)
    tilt = np.empty(n_max)
    touch = np.zeros((n_max, len(names)), dtype=bool)
    qr, ql, qlift = ids["q_right"], ids["q_left"], ids["q_lift"]
    dr, dl = ids["v_right"], ids["v_left"]
    quiet = 0
    end = "timeout"
    k = 0
    for k in range(n_max):
        right_q, left_q, ramp_done = _jaw_targets(s, k * dt)
        data.ctrl[ids["a_right"]] = right_q * _MM
        data.ctrl[ids["a_left"]] = left_q * _MM
        mujoco.mj_step(model, data)
        th, tl, low, _ = _part_pose(data, ids["part"], ids["verts"])
        jaw_x = np.array([data.qpos[qr], data.qpos[ql]]) / _MM
        t[k], angle[k], lift[k], tilt[k] = data.time, th, low, tl
        sep[k] = a_x + jaw_x[0] - jaw_x[1]
        touch[k] = _touching(data, geom_tip, geom_side, side_of_tip, tip_xz, jaw_x, data.qpos[qlift] / _MM)
        if tips == "toppling":
            if th >= s.target_angle:
                end = "target"
                break
            if low > lift_abort:
                end = "c_lifted"
                break
        # The jaws stopped closing: at the force limit (jammed or clamped) or at the end of the ramp. The
        # closing rate, not each jaw's speed, decides: a jammed part with both jaws may still creep sideways
        # on the table.
        still = data.qvel[dl] - data.qvel[dr] < slow
        forced = min(abs(data.actuator_force[ids["a_right"]]), abs(data.actuator_force[ids["a_left"]]))
        quiet = quiet + 1 if still and (forced >= 0.95 * s.grip_force or ramp_done) else 0
        if quiet >= settle_steps:
            end = "stalled" if forced >= 0.95 * s.grip_force else "closed"
            break
    m = k + 1
    return _Trace(t[:m].copy(), angle[:m].copy(), lift[:m].copy(), sep[:m].copy(), tilt[:m].copy(),
                  touch[:m].copy(), end)


def _jaw_targets(s: SimSetup, t: float) -> tuple[float, float, bool]:
    """(right jaw, left jaw position targets (mm, joint coordinates: each jaw's zero is where its first tip
    touches the resting part, the right jaw closes towards −, the left towards +), the ramp has ended) at time
    t (s).

    Coupled jaws ("symmetric") close at close_speed each, from ±opening to past the part's width; with one jaw
    still the other closes at twice that speed (the same closing rate) until it has crossed the whole gap."""
    ramp = s.close_speed * t
    if s.drive == "symmetric":
        q = max(s.opening - ramp, -s.width)
        return q, -q, q <= -s.width
    q = max(s.opening - 2 * ramp, -s.width - s.opening)
    done = q <= -s.width - s.opening
    return (q, -s.opening, done) if s.drive == "left-fixed" else (s.opening, -q, done)


def _lift(model, data, mujoco, setup: SimSetup, ids: dict) -> tuple[float, float, float]:
    """Raise the jaws by lift_height at lift_speed and hold for hold_time, jaw targets frozen.

    Returns (slip mm, rotation rad, lowest part vertex height mm at the end); slip and rotation are the change
    of the part's pose relative to the jaws (their mid-point in X, the lift in Z).
    """
    s = setup
    dt = model.opt.timestep

    def relative():
        th, _, low, pos = _part_pose(data, ids["part"], ids["verts"])
        mid = 0.5 * (data.qpos[ids["q_right"]] + data.qpos[ids["q_left"]]) / _MM
        return th, low, np.array([pos[0] - mid, pos[2] - data.qpos[ids["q_lift"]] / _MM])

    th0, _, rel0 = relative()
    n_lift = int(math.ceil(s.lift_height / s.lift_speed / dt))
    n_hold = int(math.ceil(s.hold_time / dt))
    for k in range(n_lift + n_hold):
        data.ctrl[ids["a_lift"]] = min(s.lift_speed * (k + 1) * dt, s.lift_height) * _MM
        mujoco.mj_step(model, data)
    th1, low1, rel1 = relative()
    return float(np.hypot(*(rel1 - rel0))), th1 - th0, low1


def _deg(x: float) -> str:
    return f"{math.degrees(x):.2f}°"


def simulate(setup: SimSetup, tips: str = "all") -> SimResult:
    """Simulate one grasp (1 ms steps) and judge it; see the module doc for the frames.

    tips="toppling": only A and A'. The jaws close until θ reaches θd, C lifts clearly (> max(5 pivot_tol,
        1 mm)), both jaws stall at the force limit, or time runs out. success = θ came within angle_tol of θd
        while the lowest part vertex stayed within pivot_tol of the table.
    tips="all": A, B, A', B' capsules, or the jaw pieces if the setup has them (contacts are then assigned to
    the
        nearest named tip in the jaw's frame). The jaws close until both stall at the force limit, then lift
        by lift_height and hold. success = final angle within angle_tol of θd, B and B' first touch within
        angle_tol of θd, and the part held after the lift (slip <= slip_tol, turn <= angle_tol).
    """
    mujoco = _import_mujoco()
    _check_run(setup, tips)
    wall0 = time.perf_counter()
    model = mujoco.MjModel.from_xml_string(build_mjcf(setup, tips))
    data = mujoco.MjData(model)
    ids = _model_ids(model, mujoco, setup)
    _open_jaws(model, data, mujoco, setup, ids)
    classify = _tip_classifier(model, mujoco, setup, tips)
    trace = _close(model, data, mujoco, setup, tips, ids, classify)
    closing = _closing_outcome(trace, classify[0], setup, tips)
    held = slip = turn = None
    if tips == "toppling":
        success = closing.reached
        reasons = [] if success else _toppling_reasons(trace, closing, setup)
        notes = []
    else:
        slip, turn, low_end = _lift(model, data, mujoco, setup, ids)
        held = (slip <= setup.slip_tol and abs(turn) <= setup.angle_tol
                and (setup.lift_height == 0 or low_end > 0.5 * setup.lift_height))
        reasons = _full_run_reasons(closing, setup, held, slip, turn, low_end)
        success = not reasons
        notes = _full_run_notes(closing)
    notes += _closing_notes(trace)
    return SimResult(
        run="toppling" if tips == "toppling" else "full",
        success=bool(success), final_angle=closing.final, max_angle=closing.max_angle,
        target_angle=setup.target_angle, first_touch=_FrozenDict(closing.first_touch),
        touching_at_end=_FrozenDict(closing.touching_at_end), reached_target=bool(closing.reached),
        c_lifted=bool(closing.c_lifted), max_pivot_lift_mm=closing.max_lift, stalled=bool(closing.stalled),
        slid_back=bool(closing.slid_back), wrong_way=bool(closing.wrong_way), held_after_lift=held,
        lift_slip_mm=slip, lift_rotation=turn, max_tilt=float(trace.tilt.max()), sim_time_s=float(data.time),
        wall_time_s=time.perf_counter() - wall0, steps=int(round(data.time / model.opt.timestep)),
        reasons=tuple(reasons), notes=tuple(notes),
        t=trace.t, angle=trace.angle, pivot_lift=trace.lift, separation=trace.sep,
    )


def _check_run(setup: SimSetup, tips: str) -> None:
    """ValueError unless `tips` names a run ("all", "toppling") whose tips the setup has."""
    if tips not in ("all", "toppling"):
        raise ValueError(f"tips must be 'all' or 'toppling', got {tips!r}")
    if tips == "all" and not _use_pieces(setup, tips):
        missing = [n for n in ("B",) if n not in setup.right_tips] + [
            n for n in ("B_prime",) if n not in setup.left_tips]
        if missing:
            raise ValueError(f"the full run needs tips {missing}; add them to right_tips/left_tips "
                             f"or run simulate(setup, tips='toppling')")


def _model_ids(model, mujoco, setup: SimSetup) -> dict:
    """The model's ids the run reads: the part body, the jaws' and the lift's joint (qpos, dof) addresses and
    actuators, and the part's prism vertices "verts" (m, part frame)."""
    def joint(name):
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)

    def actuator(name):
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)

    return {
        "part": mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "part"),
        "q_right": model.jnt_qposadr[joint("right")], "q_left": model.jnt_qposadr[joint("left")],
        "q_lift": model.jnt_qposadr[joint("lift")],
        "v_right": model.jnt_dofadr[joint("right")], "v_left": model.jnt_dofadr[joint("left")],
        "a_right": actuator("right"), "a_left": actuator("left"), "a_lift": actuator("lift"),
        "verts": _extrude(setup.outline, 0.5 * setup.thickness) * _MM,
    }


def _open_jaws(model, data, mujoco, setup: SimSetup, ids: dict) -> None:
    """Start with each jaw (and its position target) at the setup's opening (mm) from its touching
    position."""
    data.qpos[ids["q_right"]] = setup.opening * _MM
    data.qpos[ids["q_left"]] = -setup.opening * _MM
    data.ctrl[ids["a_right"]] = setup.opening * _MM
    data.ctrl[ids["a_left"]] = -setup.opening * _MM
    mujoco.mj_forward(model, data)


@dataclass(frozen=True)
class _Closing:
    """What the closing phase did (angles rad, lengths mm): each tip's first-touch angle (None: never) and
    whether it touched at the end; θ at the end and its maximum; the largest lift of the lowest vertex (over
    the whole run, or up to reaching the target in the toppling run) and whether it passed pivot_tol; whether
    θd was reached with C on the table, the jaws stalled short of it, the part slid back or turned the wrong
    way."""

    first_touch: dict
    touching_at_end: dict
    final: float
    max_angle: float
    max_lift: float
    c_lifted: bool
    reached: bool
    stalled: bool
    slid_back: bool
    wrong_way: bool


def _closing_outcome(trace: _Trace, names, setup: SimSetup, tips: str) -> _Closing:
    """The closing phase's _Closing from its trace (`names`: the tips of the trace's touch columns)."""
    th_d, tol = setup.target_angle, setup.angle_tol
    touched_at = [np.flatnonzero(trace.touch[:, k]) for k in range(len(names))]
    first_touch = {n: (float(trace.angle[i[0]]) if len(i) else None)
                   for n, i in zip(names, touched_at, strict=True)}
    # Over the last 10 ms: a light contact (the toppling run) flickers from step to step.
    touching_at_end = {n: bool(trace.touch[-10:, k].any()) for k, n in enumerate(names)}
    near = np.flatnonzero(trace.angle >= th_d - tol)
    reach_idx = int(near[0]) if len(near) else None
    upto = len(trace.t) if (tips == "all" or reach_idx is None) else reach_idx + 1
    max_lift = float(trace.lift[:upto].max())
    lifted_before_reach = reach_idx is not None and float(trace.lift[: reach_idx + 1].max()) > setup.pivot_tol
    reached = reach_idx is not None and not lifted_before_reach
    final = float(trace.angle[-1])
    max_angle = float(trace.angle.max())
    return _Closing(first_touch=first_touch, touching_at_end=touching_at_end, final=final,
                    max_angle=max_angle,
                    max_lift=max_lift, c_lifted=max_lift > setup.pivot_tol, reached=reached,
                    stalled=trace.end == "stalled" and not reached,
                    slid_back=not reached and max_angle > tol and final < max_angle - tol,
                    wrong_way=float(trace.angle.min()) < -tol)


def _toppling_reasons(trace: _Trace, closing: _Closing, setup: SimSetup) -> list:
    """Why a toppling run did not reach θd, in words (at least one reason)."""
    th_d, reasons = setup.target_angle, []
    if closing.c_lifted:
        i = int(np.flatnonzero(trace.lift > setup.pivot_tol)[0])
        reasons.append(f"C lifted off the table: the lowest vertex rose {closing.max_lift:.2f} mm (limit "
                       f"{setup.pivot_tol} mm), first beyond the limit at θ = {_deg(trace.angle[i])}")
    if closing.stalled:
        reasons.append(f"the part jammed at θ = {_deg(closing.final)} (target {_deg(th_d)}): both jaws "
                       f"stopped at the {setup.grip_force:g} N force limit")
    if closing.slid_back:
        reasons.append(f"the part slid back from θ = {_deg(closing.max_angle)} to {_deg(closing.final)}")
    if closing.wrong_way:
        reasons.append(f"the part toppled the wrong way (clockwise, about its right-hand vertex) to "
                       f"θ = {_deg(trace.angle.min())}: A' pushes above A")
    if not reasons:
        reasons.append(f"θ reached only {_deg(closing.max_angle)} of the target {_deg(th_d)} "
                       f"(closing ended: {trace.end})")
    return reasons


def _full_run_reasons(closing: _Closing, setup: SimSetup, held: bool, slip: float, turn: float,
                      low_end: float) -> list:
    """Why a full run failed, in words (empty: it succeeded): the final angle, B's and B''s first touch, the
    hold after the lift (slip mm, turn rad, the lowest vertex's final height low_end mm)."""
    th_d, tol, final, reasons = setup.target_angle, setup.angle_tol, closing.final, []
    if abs(final - th_d) > tol:
        reasons.append(f"final angle {_deg(final)} is {_deg(abs(final - th_d))} from the target {_deg(th_d)} "
                       f"(tolerance {_deg(tol)})")
    for n in ("B", "B_prime"):
        ft = closing.first_touch.get(n)
        if ft is None:
            reasons.append(f"tip {n} never touched the part")
        elif ft < th_d - tol:
            reasons.append(f"tip {n} first touched at θ = {_deg(ft)}, {_deg(th_d - ft)} before the target "
                           f"{_deg(th_d)} (tolerance {_deg(tol)}): it blocks the toppling early")
        elif ft > th_d + tol:
            reasons.append(f"tip {n} first touched at θ = {_deg(ft)}, {_deg(ft - th_d)} after the target "
                           f"{_deg(th_d)} (tolerance {_deg(tol)})")
    if not held:
        reasons.append(f"not held after the {setup.lift_height:g} mm lift: the part moved {slip:.2f} mm and "
                       f"turned {_deg(abs(turn))} relative to the jaws (limits {setup.slip_tol:g} mm, "
                       f"{_deg(tol)}); lowest vertex at {low_end:.1f} mm")
    return reasons


def _full_run_notes(closing: _Closing) -> list:
    """What a full run's closing did that is no failure: tips off the part at the end, C lifted."""
    notes = []
    off = [n for n, v in closing.touching_at_end.items() if not v]
    if off:
        notes.append(f"tips not touching at the end of closing: {', '.join(off)}")
    if closing.c_lifted:
        notes.append(f"the lowest vertex rose {closing.max_lift:.2f} mm above the table while closing")
    return notes


def _closing_notes(trace: _Trace) -> list:
    """Notes of either run: closing cut at the time limit, the part tilted out of the XZ plane (> 1°)."""
    notes = []
    if trace.end == "timeout":
        notes.append(f"closing stopped at the time limit ({trace.t[-1]:.2f} s)")
    max_tilt = float(trace.tilt.max())
    if max_tilt > math.radians(1.0):
        notes.append(f"the part tilted {_deg(max_tilt)} out of the XZ plane")
    return notes


def verify(setup: SimSetup) -> dict:
    """Run the toppling run and the full run; returns the verify.json contract.

    {"success": both runs succeeded, "toppling": SimResult.to_dict(), "full": SimResult.to_dict()}
    (angles in degrees, lengths in mm).
    """
    toppling = simulate(setup, tips="toppling")
    full = simulate(setup, tips="all")
    return {"success": bool(toppling.success and full.success), "toppling": toppling.to_dict(),
            "full": full.to_dict()}
