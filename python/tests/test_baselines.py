"""The per-state checks a planner outside mpao calls (`mpao.StateChecker`) against the decoder's
own plans, and the OMPL constrained-planner baseline (baselines/constrained_planner.py) run on
an embedded drawer, its path re-checked through the module."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

import mpao

ROOT = Path(__file__).resolve().parents[2]
DATASET = ROOT / "assets" / "dataset"


@pytest.fixture(scope="module")
def drawer():
    for _, mesh, path in mpao.Dataset(DATASET).objects("test"):
        o = mpao.Object(path)
        if o.family == "prismatic":
            scene = mpao.Scene(mesh)
            return scene, o, mpao.label(scene, o)
    raise AssertionError("no drawer in the test split")


def first(table, reason):
    t = table.to_pydict()
    return next(i for i, r in zip(t["index"], t["reason"]) if r == reason)


def test_state_checker_agrees_with_the_decoders_plans(drawer):
    scene, obj, labels = drawer
    p = mpao.plan(scene, obj, first(labels, "success"))
    sc = mpao.StateChecker(scene, obj, p["candidate"]["height"], p["base_pose"])
    fractions = np.linspace(0, 1, len(p["waypoints"]))
    for q, w, s in zip(p["waypoint_q"], p["waypoints"], fractions):
        # The path at the waypoint's opening is the waypoint; the plan's IK put the tip on it.
        np.testing.assert_allclose(sc.path(s), w, atol=1e-9)
        np.testing.assert_allclose(sc.tip(q), w, atol=2e-3)
        ts, dt, dr = sc.tracking(q)
        assert abs(ts - s) < 0.02 and dt < 0.01 and dr < 0.01
        assert sc.free(q) and sc.free(q, s)
    # The constraint vanishes on the plan's waypoints; its Jacobian is F's derivative (central
    # differences), joints and opening.
    for q, s in zip(p["waypoint_q"], fractions):
        f, _ = sc.constraint([*q, s])
        assert np.abs(f).max() < 2e-3
    check_jacobian(sc, np.array([*p["waypoint_q"][4], 0.5]))
    lo, hi = mpao.Robot().limits
    outside = np.array(p["waypoint_q"][0], dtype=float)
    outside[3] = hi[3] + 0.1
    assert not sc.free(outside)
    # A state the decoder found in contact with the scene is not free here either.
    c = mpao.plan(scene, obj, first(labels, "scene_collision"))
    sc2 = mpao.StateChecker(scene, obj, c["candidate"]["height"], c["base_pose"])
    hit = next(st for st in c["steps"] if any(x["kind"] == "scene" for x in st.get("collisions", [])))
    assert not sc2.free(hit["q"], hit["opening"])
    with pytest.raises(mpao.MpaoError, match="expected 7 finite joint values"):
        sc.free([0.0] * 6)
    with pytest.raises(mpao.MpaoError, match="height 9"):
        mpao.StateChecker(scene, obj, 9, p["base_pose"])


def check_jacobian(sc, x):
    f, j = sc.constraint(x)
    assert j.shape == (6, 8)
    num = np.stack([(sc.constraint(x + e)[0] - sc.constraint(x - e)[0]) / 2e-6 for e in np.eye(8) * 1e-6], axis=1)
    np.testing.assert_allclose(j, num, atol=1e-4)


def test_the_constraints_jacobian_on_a_turning_door():
    # A door turns the hand as it opens: the opening's column has a rotation part.
    for _, mesh, path in mpao.Dataset(DATASET).objects("test"):
        o = mpao.Object(path)
        if o.family == "vertical_hinge":
            break
    scene = mpao.Scene(mesh)
    # Any configuration will do for a derivative: candidate 0's base and θ₀.
    p = mpao.plan(scene, o, 0)
    sc = mpao.StateChecker(scene, o, p["candidate"]["height"], p["base_pose"])
    x = np.array([*p["theta0"], 0.45])
    assert np.abs(sc.constraint(x)[1][3:, 7]).max() > 0.1
    check_jacobian(sc, x)


def test_constrained_planner_paths_are_checked_by_mpao(drawer, tmp_path):
    scene, obj, labels = drawer
    lab = tmp_path / "labels" / obj.scene
    lab.mkdir(parents=True)
    pq.write_table(labels, lab / f"{obj.id}.labels.parquet")
    out, traj = tmp_path / "r.json", tmp_path / "traj"
    r = subprocess.run([sys.executable, str(ROOT / "baselines" / "constrained_planner.py"), "--dataset", str(DATASET),
                        "--labels", str(tmp_path / "labels"), "--split", "test", "--objects", obj.id, "--time", "10",
                        "--trajectories", str(traj), "--out", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    doc = json.loads(out.read_text())
    assert doc["format"] == "mpao.constrained"
    (row,) = doc["objects"]
    assert row["object"] == obj.id and row["candidate_success"]
    assert row["found"], row
    # The path is what the report says it is: re-checked here, the same deviation; every state
    # of it holds the handle (the constraint) to well within the interpolation's error.
    t = json.loads((traj / f"{obj.id}.trajectory.json").read_text())
    again = mpao.check_trajectory(scene, obj, t["q"], t["base_pose"], t["column_height"])
    assert again["deviation"]["max_translation"] == pytest.approx(row["max_translation"])
    assert again["success"] == row["success"]
    height = mpao.plan(scene, obj, row["candidate"])["candidate"]["height"]
    sc = mpao.StateChecker(scene, obj, height, t["base_pose"])
    assert max(sc.tracking(q)[1] for q in t["q"]) < 2e-3
    summary = {x["type"]: x for x in doc["types"]}
    assert summary["prismatic"]["found"] == 1

