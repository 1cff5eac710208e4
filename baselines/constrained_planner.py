#!/usr/bin/env python3
"""The paper's constrained-planner baseline: OMPL's projected state space keeps the hand on the
handle's path while RRT-Connect plans from the first waypoint's IK solution to the last's; the
path found is handed to mpao and checked with the method's criteria (`mpao.check_trajectory`:
goal, deviation of every state interpolated at 0.01 rad, collisions).

The planning state is x = (q, s): the 7 joints and the opening fraction s in [0, 1]. The
constraint F(x) = 0 has 6 equations — the tip's position minus the path point's at s, and the
rotation vector from the path's orientation at s to the tip's — so the planner moves on the
2-dimensional manifold of configurations that hold the handle at some opening. States are valid
when mpao finds them within the joint limits and free of contacts (self, scene, the part at
opening s: `mpao.StateChecker`). The robot stands where the object's first feasible candidate
stands (else the furthest failure that solved every waypoint), as for `mpao rrt`.

    python baselines/constrained_planner.py --dataset D --labels L --split test --out R.json

Needs the mpao module (`pip install .`) and baselines/requirements.txt (OMPL's wheel, scipy).
"""

import argparse
import json
import os
import statistics
import sys
import time

import numpy as np
import pyarrow.parquet as pq
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

import mpao

FAMILIES = ["prismatic", "vertical_hinge", "down_hinge", "up_hinge"]


class OnPath(ob.Constraint):
    """The hand on the handle's path: F(q, s) = (p_tip(q) - p_path(s), log(R_path(s)^T R_tip(q))),
    and its Jacobian, both from mpao (`StateChecker.constraint`: the robot's geometric Jacobian)."""

    def __init__(self, checker, dof, tolerance):
        super().__init__(dof + 1, 6, tolerance)
        self.c, self.dof = checker, dof

    def function(self, x, out):
        out[:] = self.c._c.constraint(list(x))[0]

    def jacobian(self, x, out):
        out[:, :] = self.c._c.constraint(list(x))[1]


def pick_candidate(labels_file):
    """The strategy both classical baselines start from: the first feasible candidate, else the
    furthest failure that solved every waypoint (the rule of `mpao rrt`)."""
    t = pq.read_table(labels_file, columns=["index", "success", "reason", "progress"]).to_pydict()
    for i, ok in zip(t["index"], t["success"]):
        if ok:
            return i, True
    best = None
    for i, r, p in zip(t["index"], t["reason"], t["progress"]):
        if r not in ("base_in_collision", "ik_failed") and (best is None or p > best[1]):
            best = (i, p)
    return (best[0], False) if best else (None, False)


def plan_object(scene, obj, candidate, flags, a):
    p = mpao.plan(scene, obj, candidate, **flags)
    height = int(p["candidate"]["height"])
    base = p["base_pose"]
    start_q, goal_q = p["waypoint_q"][0], p["waypoint_q"][-1]
    checker = mpao.StateChecker(scene, obj, height, base, **flags)
    dof = len(start_q)
    lo, hi = mpao.Robot().limits
    space = ob.RealVectorStateSpace(dof + 1)
    bounds = ob.RealVectorBounds(dof + 1)
    for j in range(dof):
        bounds.setLow(j, float(lo[j]))
        bounds.setHigh(j, float(hi[j]))
    bounds.setLow(dof, 0.0)
    bounds.setHigh(dof, 1.0)
    space.setBounds(bounds)
    constraint = OnPath(checker, dof, a.tolerance)
    css = ob.ProjectedStateSpace(space, constraint)
    css.setDelta(a.delta)
    csi = ob.ConstrainedSpaceInformation(css)
    ss = og.SimpleSetup(csi)

    def valid(state):
        x = [state[i] for i in range(dof + 1)]
        return checker.free(x[:dof], x[dof])

    ss.setStateValidityChecker(valid)
    start, goal = css.allocState(), css.allocState()
    start.copy([*map(float, start_q), 0.0])
    goal.copy([*map(float, goal_q), 1.0])
    ss.setStartAndGoalStates(start, goal, a.goal_threshold)
    planner = og.RRTConnect(csi)
    planner.setRange(a.range)
    ss.setPlanner(planner)
    t0 = time.time()
    solved = ss.solve(a.time)
    seconds = time.time() - t0
    row = {"candidate": int(candidate), "seconds": seconds, "found": bool(solved) and ss.haveExactSolutionPath()}
    if not row["found"]:
        return row
    path = ss.getSolutionPath()
    path.interpolate()
    qs = [[path.getState(k)[j] for j in range(dof)] for k in range(path.getStateCount())]
    r = mpao.check_trajectory(scene, obj, qs, base, p["column_height"], **flags)
    row.update(success=bool(r["success"]), reason=r["reason"], configurations=len(qs),
               max_translation=r["deviation"]["max_translation"], max_rotation=r["deviation"]["max_rotation"],
               goal=[r["goal"]["translation"], r["goal"]["rotation"]])
    if a.trajectories:
        os.makedirs(a.trajectories, exist_ok=True)
        doc = {"format": "mpao.trajectory", "version": 1, "object": obj.id, "base_pose": base.tolist(),
               "column_height": p["column_height"], "q": qs}
        json.dump(doc, open(os.path.join(a.trajectories, f"{obj.id}.trajectory.json"), "w"))
    return row


def summary(rows):
    out = []
    for fam in FAMILIES + ["all"]:
        rs = [r for r in rows if fam == "all" or r["family"] == fam]
        if not rs:
            continue
        found = [r for r in rs if r.get("found")]
        dev = [r["max_translation"] for r in found]
        rot = [r["max_rotation"] for r in found]
        out.append({
            "type": fam, "objects": len(rs), "planned": sum(1 for r in rs if "seconds" in r), "found": len(found),
            "feasible": sum(1 for r in found if r["success"]),
            "success_pct": 100.0 * sum(1 for r in found if r["success"]) / len(rs),
            "median_max_translation": statistics.median(dev) if dev else None,
            "median_max_rotation": statistics.median(rot) if rot else None,
            "min_max_translation": min(dev) if dev else None,
            "min_max_rotation": min(rot) if rot else None,
            "median_seconds": statistics.median([r["seconds"] for r in rs if "seconds" in r]) if found or rs else None,
        })
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dataset", required=True)
    ap.add_argument("--labels", required=True, help="the dataset's labels (`mpao label --dataset`)")
    ap.add_argument("--split", default="test")
    ap.add_argument("--objects", nargs="*", help="only these object ids")
    ap.add_argument("--time", type=float, default=20.0, help="planning time per object (s)")
    ap.add_argument("--tolerance", type=float, default=1e-4, help="constraint tolerance (OMPL's default)")
    ap.add_argument("--delta", type=float, default=0.05, help="manifold step of the projected space (OMPL's default)")
    ap.add_argument("--range", type=float, default=0.3, help="RRT-Connect's extension length")
    ap.add_argument("--goal-threshold", type=float, default=1e-3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--trajectories", help="write each path found as an mpao.trajectory file here")
    ap.add_argument("--out", help="results (`mpao.constrained` v1)")
    a = ap.parse_args()
    ou.RNG.setSeed(a.seed)
    ou.setLogLevel(ou.LOG_WARN)
    ds = mpao.Dataset(a.dataset)
    rows, skipped = [], []
    for _, scene_path, obj_path in ds.objects(a.split):
        oid = obj_path.stem
        if a.objects and oid not in a.objects:
            continue
        try:
            scene, obj = mpao.load(scene_path, obj_path)
            oid = obj.id
            row = {"object": oid, "articulation": obj.articulation, "family": obj.family}
            lf = os.path.join(a.labels, obj.scene, f"{oid}.labels.parquet")
            cand, feasible = pick_candidate(lf)
            if cand is None:
                row["result"] = "no candidate solves every waypoint"
            else:
                row["candidate_success"] = feasible
                row.update(plan_object(scene, obj, cand, {}, a))
            rows.append(row)
            print(json.dumps(row), flush=True)
        except (mpao.MpaoError, OSError) as e:
            print(f"error: {oid}: {e}", file=sys.stderr)
            skipped.append({"object": oid, "error": str(e)})
    types = summary(rows)
    print(f"{'type':<15} {'objects':>7} {'found':>6} {'feasible':>8} {'max dev m / rad (median)':>26} {'min m':>7} {'med s':>6}")
    for t in types:
        med = (f"{t['median_max_translation']:.3f} / {t['median_max_rotation']:.3f}"
               if t["median_max_translation"] is not None else "-")
        mn = f"{t['min_max_translation']:.3f}" if t["min_max_translation"] is not None else "-"
        ms = f"{t['median_seconds']:.1f}" if t["median_seconds"] is not None else "-"
        print(f"{t['type']:<15} {t['objects']:>7} {t['found']:>6} {t['feasible']:>8} {med:>26} {mn:>7} {ms:>6}")
    if a.out:
        json.dump({"format": "mpao.constrained", "version": 1, "split": a.split, "time": a.time,
                   "tolerance": a.tolerance, "delta": a.delta, "range": a.range, "seed": a.seed,
                   "ompl": "ProjectedStateSpace + RRTConnect", "types": types, "objects": rows, "skipped": skipped},
                  open(a.out, "w"), indent=1)
        print(f"-> {a.out}")
    return 0 if not skipped else 1


if __name__ == "__main__":
    sys.exit(main())
