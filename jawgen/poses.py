"""The pose table of a mesh part: stable poses, the transitions one roll away, and whether a compensatory
grasp makes each (onto the neighbour or part-way), computed in parallel (issue 16; docs/meshes.md, "jawgen
poses")."""
from __future__ import annotations

import math
import multiprocessing
import sys
import time
from pathlib import Path

import numpy as np

from .constants import tol
from .grasp.search import design
from .mechanics.analysis import analyze
from .mesh import MeshInput, planar_problem, pose_groups, posed_mesh
from .part import Part, PartError
from .plots import new_figure

__all__ = ["PARTIAL_STEP_DEG", "CLUSTER_DEG", "PART_FIELDS", "transitions", "transition_task",
           "partial_angles", "grasp_for_transition", "not_computed", "fill_grasps", "ProgressBar",
           "pose_rows", "grasp_text", "draw_poses"]

PARTIAL_STEP_DEG = 5.0      # partial targets tried below a landing angle: every 5° down to 5°
CLUSTER_DEG = 2.0           # stable poses (and a pose's neighbours) closer than this are listed as one
PART_FIELDS = ("mu_table", "mu_tip", "epsilon", "com_uncertainty", "gripper", "d_A_prime")


def transitions(source: MeshInput, cluster_deg: float = CLUSTER_DEG) -> list[dict]:
    """The re-orientations one roll away, per pose group (`pose_groups`: the stable poses a user cannot tell
    apart), from the group's first pose (the one a part file names) across each of its hull edges. A
    neighbour in the pose's own group, or whose normal lies within `cluster_deg` of the pose's, is no
    transition (a roll a user cannot tell from staying put: on a finely tessellated cylinder every strip
    borders the next, 0.7° away); the neighbours in one other pose group are listed as one, as are unstable
    neighbours whose normals lie within `cluster_deg` of each other (the first, lowest index, stands for the
    rest: on a curved part hundreds of strips border one flat face). Members of a group other than its first
    pose get no transitions of their own (their grasps are the first's, up to a fraction of a degree).
    Returns dicts, most probable group first: from, to, members (neighbour indices), stable (of `to`)."""
    poses, out = source.poses, []
    cos_limit = math.cos(math.radians(cluster_deg))
    groups = pose_groups(poses, cluster_deg)
    group_of = {m: g["index"] for g in groups for m in g["members"]}
    for g in groups:
        pose = poses[g["index"]]
        found: list[list[int]] = []
        for other in sorted(set(int(o) for o in pose.neighbours)):
            if group_of.get(other) == g["index"] or poses[other].normal @ pose.normal >= cos_limit:
                continue
            for near in found:
                first = near[0]
                same = (group_of[other] == group_of.get(first) if other in group_of
                        else first not in group_of and poses[first].normal @ poses[other].normal >= cos_limit)
                if same:
                    near.append(other)
                    break
            else:
                found.append([other])
        out += [{"from": pose.index, "to": n[0], "members": n,
                 "stable": bool(poses[n[0]].stable)} for n in found]
    return out


def transition_task(source: MeshInput, data: dict, name: str, t: dict, budget_s: float) -> dict:
    """The picklable work for one transition: the planar problem (mm -> part units) and the Part's fields."""
    pp = planar_problem(source.mesh, source.mass.com, t["from"], target_pose=t["to"], poses=source.poses)
    sc = source.scale
    fields = {k: data[k] for k in PART_FIELDS if k in data}
    fields.update(outline=pp.outline / sc, com=pp.com / sc, thickness=pp.thickness / sc, units=source.units,
                  name=f"{name}-{t['from']}-to-{t['to']}")
    return {"fields": fields, "landing_deg": math.degrees(pp.landing_angle), "edge": pp.toppling_edge,
            "budget_s": budget_s}


def partial_angles(landing_deg: float, step: float = PARTIAL_STEP_DEG) -> list[float]:
    """The targets tried for a transition (degrees): the landing itself, exactly (the full roll, θd = θn: a
    rounding of it may lie beyond θn and be refused), then every `step` degrees below it, largest first (a
    grasp that tips the part most of the way is the more useful one)."""
    below = [step * k for k in range(int(math.ceil(landing_deg / step)) - 1, 0, -1)]
    return [float(landing_deg)] + [a for a in below if a < landing_deg - tol.target_snap_deg]


def grasp_for_transition(task: dict) -> dict:
    """Whether a compensatory grasp makes this transition, trying the full landing and then partial targets
    (`partial_angles`) until one designs or the time budget runs out (checked between attempts; one design
    attempt is not interrupted). Returns grasp (True/False), target_angle_deg, partial, tips (part units) for
    a yes; reason (the landing's, the most telling) and tried_deg for a no; cut_short and seconds always."""
    start = time.monotonic()
    landing, tried, reason = task["landing_deg"], [], None
    for angle in partial_angles(landing):
        if tried and time.monotonic() - start > task["budget_s"]:
            return {"grasp": False, "reason": reason, "tried_deg": tried, "cut_short": True,
                    "seconds": round(time.monotonic() - start, 3)}
        tried.append(angle)
        try:
            part = Part(target_angle=angle, **task["fields"])
            if angle != tried[0] and not analyze(part).feasible:
                # no toppling-tip height: the full search cannot succeed
                continue
            found = design(part, max_alternatives=0)
        except PartError as exc:
            reason = reason or str(exc)
            continue
        if found.feasible:
            return {"grasp": True, "target_angle_deg": angle, "partial": angle != tried[0],
                    "toppling_edge": task["edge"], "tips": found.to_dict()["tips"], "tried_deg": tried,
                    "cut_short": False, "seconds": round(time.monotonic() - start, 3)}
        reason = reason or (found.reasons[0] if found.reasons else "no design")
    return {"grasp": False, "reason": reason, "tried_deg": tried, "cut_short": False,
            "seconds": round(time.monotonic() - start, 3)}


def not_computed(total_budget_s: float) -> dict:
    """The result of a transition the overall budget left out (`fill_grasps`)."""
    return {"grasp": None, "reason": f"not computed: the overall budget of {total_budget_s:g} s ran out "
                                     f"(--total-budget)", "over_budget": True}


def fill_grasps(tasks: list[dict], jobs: int, progress, total_budget_s: float = math.inf) -> list[dict]:
    """Run `grasp_for_transition` over tasks on `jobs` processes (in this process when 1), calling
    progress(done, total) as each finishes, until `total_budget_s` seconds have passed: then the transitions
    not finished are `not_computed` (the worker processes are stopped; in this process a transition started
    before the deadline runs to its end). Results in the order of `tasks`."""
    results: list[dict] = [not_computed(total_budget_s)] * len(tasks)
    deadline = time.monotonic() + total_budget_s
    if jobs <= 1:
        for k, task in enumerate(tasks):
            if time.monotonic() > deadline:
                break
            results[k] = grasp_for_transition(task)
            progress(k + 1, len(tasks))
        return results
    with multiprocessing.Pool(jobs) as pool:     # leaving the block terminates the workers still running
        pending = {k: pool.apply_async(grasp_for_transition, (task,)) for k, task in enumerate(tasks)}
        done = 0
        while pending and time.monotonic() <= deadline:
            finished = [k for k, r in pending.items() if r.ready()]
            for k in finished:
                results[k] = pending.pop(k).get()
                done += 1
                progress(done, len(tasks))
            if not finished:
                time.sleep(0.02)
    return results


class ProgressBar:
    """A progress bar on standard error: redrawn in place on a terminal, a line per tenth otherwise."""

    def __init__(self, enabled: bool):
        self.enabled, self.tty, self.start, self.last = enabled, sys.stderr.isatty(), time.monotonic(), -1

    def __call__(self, done: int, total: int):
        if not self.enabled or total == 0:
            return
        elapsed = time.monotonic() - self.start
        if self.tty:
            filled = int(30 * done / total)
            print(f"\r  grasps [{'#' * filled}{'.' * (30 - filled)}] {done}/{total} ({elapsed:.0f} s)",
                  end="",
                  file=sys.stderr, flush=True)
            if done == total:
                print(file=sys.stderr)
        elif done * 10 // total != self.last:
            self.last = done * 10 // total
            print(f"  grasps: {done}/{total} transitions ({elapsed:.1f} s)", file=sys.stderr, flush=True)


def pose_rows(source: MeshInput) -> list[dict]:
    """Every hull facet (the JSON contract: index, normal, stable, probability, height and area in part units,
    rolls_onto, transitions: filled for each group's first pose, `transitions`), with `group` (the first pose
    of the group a user cannot tell this one from, when stable)."""
    sc, rows = source.scale, []
    group_of = {m: g["index"] for g in pose_groups(source.poses, CLUSTER_DEG) for m in g["members"]}
    for p in source.poses:
        rows.append({"index": p.index, "normal": [round(float(x), 12) + 0.0 for x in p.normal],
                     "stable": bool(p.stable), "probability": round(float(p.probability), 12),
                     "height": round(float(p.height / sc), 9), "area": round(float(p.area / sc / sc), 9),
                     "rolls_onto": int(p.rolls_onto), "group": group_of.get(p.index), "transitions": []})
    return rows


def grasp_text(t: dict, units: str) -> str:
    """One transition's grasp column in words: "yes" with where and dA, dA', xAB (part units), or "no:
    reason"."""
    g = t.get("grasp")
    if g is None:
        return "grasp: — (" + t.get("reason", "not computed") + ")"
    if g:
        tips = t["tips"]
        where = (f"part-way, at {t['target_angle_deg']:.0f}° (toppling_edge = {t['toppling_edge']}, "
                 f"target_angle = {t['target_angle_deg']:g})" if t["partial"] else "onto it")
        return (f"grasp: yes {where}: dA = {tips['d_A']:.4g}, dA' = {tips['d_A_prime']:.4g}, "
                f"xAB = {tips['x_AB']:.4g} {units}")
    cut = f"; cut short after {t['seconds']:.1f} s (--budget)" if t.get("cut_short") else ""
    tried = t.get("tried_deg") or []
    also = f" (tried {tried[0]:.4g}° down to {tried[-1]:.4g}°{cut})" if len(tried) > 1 else cut
    return f"grasp: no: {t.get('reason')}{also}"


def draw_poses(source: MeshInput, groups: list[dict], folder: Path, name: str) -> None:
    """One PNG per pose group, pose_<index>.png: the part resting on the table in that pose (Pose.transform),
    seen from the side and from above, written into a temporary folder and moved into place."""
    tmp = folder.with_name(folder.name + ".tmp")
    tmp.mkdir(parents=True, exist_ok=True)
    for g in groups:
        pose = source.poses[g["index"]]
        posed = posed_mesh(source.mesh, pose.transform)
        fig = new_figure((6, 3.2))
        for k, (elev, azim) in enumerate(((8, -60), (60, -60))):
            ax = fig.add_subplot(1, 2, k + 1, projection="3d")
            ax.plot_trisurf(*posed.vertices.T, triangles=posed.faces, color="#8aa6c1", edgecolor="none",
                            shade=True)
            lo, hi = posed.bounds
            span = float(np.max(hi - lo))
            grid = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [-1, -1]]) * 0.6 * span
            ax.plot(grid[:, 0], grid[:, 1], 0 * grid[:, 0], color="0.4", lw=1)
            ax.set_box_aspect((1, 1, 1))
            ax.set_xlim(-0.6 * span, 0.6 * span), ax.set_ylim(-0.6 * span,
                                                              0.6 * span), ax.set_zlim(0, 1.2 * span)
            ax.view_init(elev=elev, azim=azim)
            ax.set_axis_off()
        fig.suptitle(f"{name}: pose {pose.index}, p = {g['probability']:.3f}", fontsize=10)
        fig.savefig(tmp / f"pose_{pose.index}.png", dpi=80)
    if folder.exists():
        for old in folder.glob("pose_*.png"):
            old.unlink()
        for new in tmp.iterdir():
            new.replace(folder / new.name)
        tmp.rmdir()
    else:
        tmp.replace(folder)
