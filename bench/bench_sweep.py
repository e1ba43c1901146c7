"""Benchmark (jawgen issue 9, goal 1): certified 2D sweep + jaw cut against the obvious 3D approach.

2D (jawgen): `swept_region` (union of hulls of the leading boundary chains, dilated by the certified error),
extruded along Y and subtracted from a jaw block with manifold3d.
3D (baseline): manifold3d union of the convex hulls of consecutive posed prisms (the part extruded along Y),
then the same block difference. Both use the SAME poses (the 2D adaptive grid), so both have the same step
bound; the 3D union is not dilated (it may undercut by up to that bound; the 2D region cannot).

Cases: (a) the paper's lever (DESIGN.md outline, cm → mm, thickness 6 mm) turning 0 → 37° about v1, with the
pivot offset from tip A's contact kinematics at h = 20 mm on edge v2→v3; (b) a random 40-vertex convex part,
same kinematics on its right-side edge at 40 % of its height. Run: `python bench/bench_sweep.py [--quick]`.
The last printed line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time

import manifold3d
import numpy as np
import shapely

from jawgen.grasp.sweep import MotionSegment, distance_to_sweep, pose_points, sweep_angles, swept_region

LEVER_CM = [[0, 0], [4.1, 0], [5.61, 2.24], [3.6, 3.75], [1.02, 3.49], [-1.02, 0.77]]
THICKNESS = 6.0  # mm, along Y
TARGET = math.radians(37.0)


# ------------------------------------------------------------------------------------------------------------
# Tip-contact kinematics and a rigorous |X''| bound (interval arithmetic)
# ------------------------------------------------------------------------------------------------------------
def _cos_range(lo: float, hi: float) -> tuple[float, float]:
    """Exact range of cos on [lo, hi] (rad)."""
    values = [math.cos(lo), math.cos(hi)]
    k = math.ceil(lo / math.pi)
    while k * math.pi <= hi:
        values.append(1.0 if k % 2 == 0 else -1.0)
        k += 1
    return min(values), max(values)


def _imul(a, b):
    p = (a[0] * b[0], a[0] * b[1], a[1] * b[0], a[1] * b[1])
    return min(p), max(p)


def _iadd(*terms):
    return sum(t[0] for t in terms), sum(t[1] for t in terms)


def _iscale(k: float, a):
    return (k * a[0], k * a[1]) if k >= 0 else (k * a[1], k * a[0])


def _isquare(a):
    lo, hi = a
    if lo <= 0 <= hi:
        return 0.0, max(lo * lo, hi * hi)
    return min(lo * lo, hi * hi), max(lo * lo, hi * hi)


class ContactOffset:
    """X(θ) = x_A(0) − x_A(θ): the pivot's offset in the jaw frame when tip A, fixed on the jaw at height h,
    stays on the line of edge v→w of the part (v its lower vertex) while the part turns by θ about `pivot`.

    x_A(θ) = Xv + (h − Zv)·cot φ, with (Xv, Zv) = Rot(θ)(v − pivot), φ = ψ + θ, ψ the edge direction at θ = 0.
    Differentiating twice (Xv' = −Zv, Zv' = Xv, cot' = −csc², csc² = 1 + cot²) gives, with C = cot φ,
        x_A'' = Xv (1 + 2C²) + C (2h − Zv) + 2 (h − Zv) C³,        X'' = −x_A''.
    `accel_bound(a, b)` bounds |X''| on [a, b] by interval arithmetic on that formula: Xv = ρ cos(θ + β) and
    Zv = ρ sin(θ + β) get their exact ranges, C is monotone on φ ∈ (0, π); the result is a true upper bound.
    """

    def __init__(self, outline_mm: np.ndarray, pivot: np.ndarray, v: int, w: int, height: float):
        self.rel_v = np.asarray(outline_mm[v] - pivot, dtype=np.float64)
        direction = outline_mm[w] - outline_mm[v]
        self.psi = math.atan2(direction[1], direction[0])
        self.h = float(height)
        self.rho = float(np.hypot(*self.rel_v))
        self.beta = math.atan2(self.rel_v[1], self.rel_v[0])
        self.x0 = float(self.contact_x(np.array([0.0]))[0])

    def contact_x(self, theta: np.ndarray) -> np.ndarray:
        theta = np.asarray(theta, dtype=np.float64)
        Xv = self.rho * np.cos(theta + self.beta)
        Zv = self.rho * np.sin(theta + self.beta)
        return Xv + (self.h - Zv) / np.tan(self.psi + theta)

    def __call__(self, theta: np.ndarray) -> np.ndarray:
        return self.x0 - self.contact_x(theta)

    def accel(self, theta: np.ndarray) -> np.ndarray:
        """X''(θ), mm/rad² (closed form above)."""
        theta = np.asarray(theta, dtype=np.float64)
        Xv = self.rho * np.cos(theta + self.beta)
        Zv = self.rho * np.sin(theta + self.beta)
        C = 1.0 / np.tan(self.psi + theta)
        return -(Xv * (1 + 2 * C * C) + C * (2 * self.h - Zv) + 2 * (self.h - Zv) * C**3)

    def accel_bound(self, a: float, b: float) -> float:
        if not 0.0 < self.psi + a < self.psi + b < math.pi:
            raise ValueError("edge direction leaves (0, pi): the contact line turns past vertical downwards")
        Xv = _iscale(self.rho, _cos_range(a + self.beta, b + self.beta))
        Zv = _iscale(self.rho, _cos_range(a + self.beta - math.pi / 2, b + self.beta - math.pi / 2))
        C = (1.0 / math.tan(self.psi + b), 1.0 / math.tan(self.psi + a))
        C2 = _isquare(C)
        C3 = (C[0] ** 3, C[1] ** 3)
        term1 = _imul(Xv, _iadd((1.0, 1.0), _iscale(2.0, C2)))
        term2 = _imul(C, _iadd((2 * self.h, 2 * self.h), _iscale(-1.0, Zv)))
        term3 = _iscale(2.0, _imul(_iadd((self.h, self.h), _iscale(-1.0, Zv)), C3))
        lo, hi = _iadd(term1, term2, term3)
        # no directed rounding in plain floats: widen by a relative 1e-9 to stay an upper bound
        return max(abs(lo), abs(hi)) * (1 + 1e-9) + 1e-12


def random_part(n_vertices: int = 40, seed: int = 7) -> np.ndarray:
    """A random convex n-gon, mm, CCW: points at sorted random angles on an ellipse (semi-axes 32 and 22 mm,
    turned by a random angle), re-posed so that its lowest edge lies on the table with its left end (the pivot
    v1) at the origin."""
    rng = np.random.default_rng(seed)
    angles = np.sort(rng.uniform(0, 2 * np.pi, n_vertices))
    tilt = rng.uniform(0, np.pi)
    pts = np.stack([32 * np.cos(angles), 22 * np.sin(angles)], axis=-1)
    c, s = math.cos(tilt), math.sin(tilt)
    pts = pts @ np.array([[c, s], [-s, c]])
    edges = np.roll(pts, -1, axis=0) - pts
    # rest on the edge whose outward normal points most nearly down: turn that edge horizontal
    normal_angle = np.arctan2(-edges[:, 0], edges[:, 1])
    j = int(np.argmin(np.abs(((normal_angle + np.pi / 2) + np.pi) % (2 * np.pi) - np.pi)))
    phi = math.atan2(edges[j, 1], edges[j, 0])
    c, s = math.cos(-phi), math.sin(-phi)
    pts = pts @ np.array([[c, s], [-s, c]])
    pts = np.roll(pts, -j, axis=0)
    return pts - pts[0]


def right_side_edge(outline: np.ndarray, height: float) -> tuple[int, int]:
    """(v, w): the edge of the rising right chain (CCW from the pivot v1) that spans `height` at θ = 0."""
    z = outline[:, 1]
    for i in range(1, len(outline) - 1):
        if z[i] <= height <= z[i + 1]:
            return i, i + 1
    raise ValueError(f"no right-chain edge spans height {height}")


# ------------------------------------------------------------------------------------------------------------
# Cases, jaw block, the two approaches
# ------------------------------------------------------------------------------------------------------------
def lever_case():
    outline = np.asarray(LEVER_CM, dtype=np.float64) * 10.0
    offset = ContactOffset(outline, outline[0], 1, 2, 20.0)  # tip A at h = 20 mm on e2 = v2→v3
    return "lever", outline, MotionSegment(0.0, TARGET, outline[0], offset, offset.accel_bound)


def random_case():
    outline = random_part(40, seed=7)
    height = 0.4 * outline[:, 1].max()
    v, w = right_side_edge(outline, height)
    offset = ContactOffset(outline, outline[0], v, w, height)
    return "random40", outline, MotionSegment(0.0, TARGET, outline[0], offset, offset.accel_bound)


MARGIN_Y = 1.0  # mm: the part is extruded this much beyond the block on each side, so every cut goes through


def jaw_block(outline, segment) -> manifold3d.Manifold:
    """Right-jaw stand-in: a block over the right half of the swept set's X range, from z = 0.5 mm (table gap)
    to 5 mm above it, as thick as the part (Y ∈ [−t/2, t/2])."""
    angles = np.linspace(segment.theta0, segment.theta1, 200)
    poses = pose_points(outline, segment.pivot, angles, segment.offset(angles)).reshape(-1, 2)
    (x_lo, _), (x_hi, z_hi) = poses.min(axis=0), poses.max(axis=0)
    x0 = 0.5 * (x_lo + x_hi)
    return manifold3d.Manifold.cube([x_hi + 5.0 - x0, THICKNESS, z_hi + 5.0 - 0.5]).translate(
        [x0, -THICKNESS / 2, 0.5])


def extrude_y(section: manifold3d.CrossSection, half: float) -> manifold3d.Manifold:
    """Prism of an XZ section over Y ∈ [−half, half] (extrude along +Z, rotate (u, v) → (x, z))."""
    return manifold3d.Manifold.extrude(section, 2 * half).rotate([90, 0, 0]).translate([0, half, 0])


def region_section(region) -> manifold3d.CrossSection:
    coords = np.asarray(region.polygon.exterior.coords)[:-1]
    return manifold3d.CrossSection([coords if region.polygon.exterior.is_ccw else coords[::-1]])


def cut_2d(outline, segment, tol, block):
    """jawgen, 3D-boolean route: certified sweep, extruded along Y and subtracted from the block."""
    region = swept_region(outline, [segment], tol=tol)
    jaw = block - extrude_y(region_section(region), THICKNESS / 2 + MARGIN_Y)
    jaw.num_tri()  # force evaluation
    return jaw, region


def cut_2d_profile(outline, segment, tol, block_section):
    """jawgen, profile route (headline): subtract in 2D (block profile − sweep) and extrude once. Same solid
    as `cut_2d` because the block is a prism along Y that the extruded sweep spans; no 3D boolean is
    needed."""
    region = swept_region(outline, [segment], tol=tol)
    jaw = extrude_y(block_section - region_section(region), THICKNESS / 2)
    jaw.num_tri()
    return jaw


def prism_pair_hulls(outline, segment, tol, max_steps=None):
    angles, bounds = sweep_angles(outline, segment, tol)
    poses = pose_points(outline, segment.pivot, angles, segment.offset(angles))
    steps = len(angles) - 1 if max_steps is None else min(max_steps, len(angles) - 1)
    half = THICKNESS / 2 + MARGIN_Y
    hulls = []
    for i in range(steps):
        q = np.concatenate([poses[i], poses[i + 1]])
        xyz = np.concatenate([np.stack([q[:, 0], np.full(len(q), -half), q[:, 1]], axis=-1),
                              np.stack([q[:, 0], np.full(len(q), half), q[:, 1]], axis=-1)])
        hulls.append(manifold3d.Manifold.hull_points(xyz))
    return hulls, float(bounds.max()), len(angles) - 1


def union_tree(solids):
    from jawgen.grasp.sweep import tree_union

    return tree_union(solids)


def cut_3d(outline, segment, tol, block, method, max_steps=None):
    """Baseline: union of the hulls of consecutive posed prisms, then the block difference."""
    hulls, bound, steps = prism_pair_hulls(outline, segment, tol, max_steps)
    union = manifold3d.Manifold.batch_boolean(hulls, manifold3d.OpType.Add) if method == "batch" else \
        union_tree(hulls)
    jaw = block - union
    jaw.num_tri()
    return jaw, bound, steps


def best_time(fn, repeats):
    """(best CPU seconds, best wall seconds, last result). CPU time (time.process_time) is the headline: the
    machine is shared and wall time of a long run is inflated by other processes far more than that of a short
    one. manifold3d ran single-threaded here (CPU ≈ wall on an idle core)."""
    best_cpu = best_wall = math.inf
    result = None
    for _ in range(repeats):
        wall, cpu = time.perf_counter(), time.process_time()
        result = fn()
        best_cpu = min(best_cpu, time.process_time() - cpu)
        best_wall = min(best_wall, time.perf_counter() - wall)
    return best_cpu, best_wall, result


def pair_hull_overshoot(outline, segment, tol):
    """Largest distance (mm) from the pose-pair-hull union (the 3D baseline's XZ section) to the exact
    sweep."""
    angles, _ = sweep_angles(outline, segment, tol)
    poses = pose_points(outline, segment.pivot, angles, segment.offset(angles))
    union = shapely.union_all(
        shapely.convex_hull(shapely.multipoints(np.concatenate([poses[:-1], poses[1:]], 1)))
    )
    boundary = shapely.get_coordinates(shapely.segmentize(union.exterior, 0.25))
    return float(distance_to_sweep(boundary, outline, segment, samples=800).max())


def region_overshoot(outline, segment, region):
    boundary = shapely.get_coordinates(shapely.segmentize(region.polygon.exterior, 0.25))
    return float(distance_to_sweep(boundary, outline, segment, samples=800).max())


def run_case(case, tol, repeats_2d, repeats_3d, max_3d_steps):
    name, outline, segment = case
    block = jaw_block(outline, segment)
    bb = block.bounding_box()
    block_section = manifold3d.CrossSection.square([bb[3] - bb[0], bb[5] - bb[2]]).translate([bb[0], bb[2]])
    n_steps = len(sweep_angles(outline, segment, tol)[0]) - 1
    subset = None if n_steps <= max_3d_steps else max_3d_steps
    scale = n_steps / subset if subset else 1.0
    c2d, w2d, (jaw2d, region) = best_time(lambda: cut_2d(outline, segment, tol, block), repeats_2d)
    c2p, w2p, jaw2d_profile = best_time(
        lambda: cut_2d_profile(outline, segment, tol, block_section), repeats_2d
    )
    csw, wsw, _ = best_time(lambda: swept_region(outline, [segment], tol=tol), repeats_2d)
    cpu3, wall3, jaws3 = {}, {}, {}
    for method in ("batch", "tree"):
        cpu3[method], wall3[method], (jaws3[method], bound3d, _) = best_time(
            lambda method=method: cut_3d(outline, segment, tol, block, method, subset), repeats_3d)
    method = min(cpu3, key=cpu3.get)
    jaw3d = jaws3[method]
    return {
        "case": name,
        "tol_um": tol * 1e3,
        "poses": n_steps + 1,
        "cpu_2d_ms": c2d * 1e3,
        "wall_2d_ms": w2d * 1e3,
        "cpu_2d_profile_ms": c2p * 1e3,
        "cpu_sweep_ms": csw * 1e3,
        "cpu_3d_ms": cpu3[method] * scale * 1e3,
        "wall_3d_ms": wall3[method] * scale * 1e3,
        "method_3d": method,
        "extrapolated_from_steps": subset,
        "tri_2d": jaw2d.num_tri(),
        "tri_2d_profile": jaw2d_profile.num_tri(),
        "volume_2d_profile": jaw2d_profile.volume(),
        "tri_3d": None if subset else jaw3d.num_tri(),
        "volume_2d": jaw2d.volume(),
        "volume_3d": None if subset else jaw3d.volume(),
        "cert_2d_um": region.certified_error * 1e3,
        "undercut_3d_um": bound3d * 1e3,
        "overshoot_2d_um": region_overshoot(outline, segment, region) * 1e3,
        "overshoot_3d_um": pair_hull_overshoot(outline, segment, tol) * 1e3,
        "speedup": cpu3[method] * scale / c2d,
        "speedup_profile": cpu3[method] * scale / c2p,
        "speedup_wall": wall3[method] * scale / w2p,
        "region_vertices": len(region.polygon.exterior.coords) - 1,
    }


def machine() -> str:
    cpu = platform.processor() or ""
    try:
        with open("/proc/cpuinfo") as handle:
            cpu = next(line.split(":", 1)[1].strip() for line in handle if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    from importlib.metadata import version
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return (
        f"{cpu}, {os.cpu_count()} logical cores (load {load:.1f}), {platform.system()}, Python "
        f"{platform.python_version()}, manifold3d {version('manifold3d')}, shapely {shapely.__version__}, "
        f"numpy {np.__version__}"
    )


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats (noisier timings)")
    parser.add_argument("--max-3d-steps", type=int, default=2000,
                        help="time the 3D baseline on at most this many steps and extrapolate linearly")
    args = parser.parse_args(argv)
    repeats_2d, repeats_3d = (5, 2) if args.quick else (25, 5)
    rows = [run_case(case, tol, repeats_2d, repeats_3d, args.max_3d_steps)
            for case in (lever_case(), random_case()) for tol in (1e-3, 1e-2)]
    print(f"# bench_sweep  {time.strftime('%Y-%m-%d %H:%M')}  {machine()}")
    print(
        f"# best CPU time (ms) of {repeats_2d} (2D) / {repeats_3d} (3D) runs. 2D = swept_region, then the "
        "jaw: "
        "'profile' = (block profile − sweep) in 2D, extruded along Y (DESIGN.md: 2D profiles → extrusion); "
        "'3D-bool' = block − (sweep extruded along Y), a manifold3d 3D difference. Both give the same solid."
    )
    header = ("case", "tol µm", "poses", "sweep", "2D profile", "2D 3D-bool", "3D baseline", "speedup",
              "speedup 3D-bool", "tri 2D", "tri 3D", "cert 2D µm", "undercut 3D ≤ µm", "overshoot 2D µm",
              "overshoot 3D µm")
    print(" | ".join(header))
    for r in rows:
        tri3 = r["tri_3d"] if r["tri_3d"] is not None else "n/a"
        note = (
            f"  [3D extrapolated from {r['extrapolated_from_steps']} steps]"
            if r["extrapolated_from_steps"]
            else ""
        )
        print(
            f"{r['case']} | {r['tol_um']:.0f} | {r['poses']} | {r['cpu_sweep_ms']:.2f} | "
            f"{r['cpu_2d_profile_ms']:.2f} | {r['cpu_2d_ms']:.2f} | {r['cpu_3d_ms']:.1f} ({r['method_3d']}) "
            f"| {r['speedup_profile']:.1f} | {r['speedup']:.1f} | {r['tri_2d_profile']} | {tri3} | "
            f"{r['cert_2d_um']:.3f} | {r['undercut_3d_um']:.3f} | {r['overshoot_2d_um']:.2f} | "
            f"{r['overshoot_3d_um']:.1f}{note}"
        )
    print(
        "# cert 2D: the 2D region contains the whole sweep (it is dilated by this bound); the 3D union is "
        "not "
        "dilated and may miss swept points by up to the same step bound. overshoot: largest distance of the "
        "result's XZ boundary from the exact sweep (3D: pose-pair hulls bridge the reflex corner at tip A)."
    )
    print("# same solid: " + ", ".join(
        f"{r['case']}@{r['tol_um']:.0f}µm |ΔV| = {abs(r['volume_2d'] - r['volume_2d_profile']):.1e} mm³"
        for r in rows))
    print("# wall-clock speedups, profile route (machine shared, noisier): " + ", ".join(
        f"{r['case']}@{r['tol_um']:.0f}µm {r['speedup_wall']:.1f}" for r in rows))
    head = next(r for r in rows if r["case"] == "lever" and r["tol_um"] == 1.0)
    ten = next(r for r in rows if r["case"] == "lever" and r["tol_um"] == 10.0)
    rnd = next(r for r in rows if r["case"] == "random40" and r["tol_um"] == 1.0)
    summary = {
        "speedup": round(head["speedup_profile"], 1),
        "certified_error_um": round(head["cert_2d_um"], 4),
        "certified_error_3d_um": round(head["undercut_3d_um"], 4),
        "speedup_10um": round(ten["speedup_profile"], 1),
        "speedup_3d_boolean_cut": round(head["speedup"], 1),
        "speedup_random40": round(rnd["speedup_profile"], 1),
        "triangles_2d_random40": rnd["tri_2d_profile"],
        "triangles_3d_random40": rnd["tri_3d"],
        "triangles_2d": head["tri_2d_profile"],
        "triangles_3d": head["tri_3d"],
        "time_2d_ms": round(head["cpu_2d_profile_ms"], 3),
        "time_2d_3d_boolean_ms": round(head["cpu_2d_ms"], 3),
        "time_3d_ms": round(head["cpu_3d_ms"], 2),
        "poses": head["poses"],
        "overshoot_2d_um": round(head["overshoot_2d_um"], 3),
        "overshoot_3d_um": round(head["overshoot_3d_um"], 2),
        "timing": "cpu",
        "extrapolated_3d": head["extrapolated_from_steps"] is not None,
    }
    print(json.dumps(summary))


if __name__ == "__main__":
    sys.exit(main())
