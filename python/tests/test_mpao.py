"""The Python module against the command line built from the same sources: labels, plans,
views, scores, searches and recordings must be the CLI's, errors its messages.

Needs the `mpao` binary (MPAO_BIN, default target/release/mpao) and, for the recording test,
Rerun's CLI (`rerun` from rerun-sdk 0.36.3, on PATH or RERUN_BIN); `.ci/run` installs both.
"""

import json
import os
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from PIL import Image

import mpao

ROOT = Path(__file__).resolve().parents[2]
DATASET = ROOT / "assets" / "dataset"
MPAO = os.environ.get("MPAO_BIN", str(ROOT / "target" / "release" / "mpao"))


def cli(*args, check=True):
    r = subprocess.run([MPAO, *map(str, args)], capture_output=True, text=True)
    if check:
        assert r.returncode == 0, r.stderr
    return r


def embedded(name):
    """(scene, object, scene path, object path) of an embedded object whose id contains name."""
    for _, mesh, obj in mpao.Dataset(DATASET).objects("all"):
        if name in obj.name:
            return mpao.Scene(mesh), mpao.Object(obj), mesh, obj
    raise AssertionError(f"no embedded object {name}")


@pytest.fixture(scope="module")
def drawer():
    # The first prismatic object of the embedded test split.
    for _, mesh, path in mpao.Dataset(DATASET).objects("test"):
        o = mpao.Object(path)
        if o.family == "prismatic":
            return mpao.Scene(mesh), o, mesh, path
    raise AssertionError("no drawer in the test split")


def test_dataset_lists_the_manifest_objects():
    ds = mpao.Dataset(DATASET)
    manifest = json.loads((DATASET / "dataset.json").read_text())
    n = sum(len(s["objects"]) for s in manifest["scenes"])
    assert len(ds.objects("all")) == n
    assert 0 < len(ds.objects("test")) < n
    with pytest.raises(mpao.MpaoError):
        ds.objects("nonsense")


def test_labels_equal_the_cli_candidate_by_candidate(drawer, tmp_path):
    scene, obj, mesh, path = drawer
    table = mpao.label(scene, obj, threads=2)
    out = tmp_path / "d.labels.parquet"
    cli("label", "--scene", mesh, "--object", path, "--out", out)
    ref = pq.read_table(out)
    assert table.num_rows == ref.num_rows == 7040
    assert table.schema.names == ref.schema.names
    for name in ref.schema.names:
        assert table.column(name).equals(ref.column(name)), name
    assert sum(table.column("success").to_pylist()) > 0
    # The file's metadata too, but the measured time.
    meta = {k: v for k, v in (table.schema.metadata or {}).items()}
    refm = {k: v for k, v in (ref.schema.metadata or {}).items()}
    assert meta.keys() == refm.keys()
    for k in meta:
        a, b = json.loads(meta[k]), json.loads(refm[k])
        if isinstance(a, dict):
            a.pop("seconds", None)
            b.pop("seconds", None)
        assert a == b, k


def test_labels_take_the_cli_flags(drawer):
    scene, obj, _, _ = drawer
    dense = mpao.label(scene, obj)
    paper = mpao.label(scene, obj, decoder="paper", heights=[0.5, 1.0])
    assert paper.num_rows * 2 == dense.num_rows  # 2 of the 4 column heights


def test_a_plan_equals_mpao_plan(drawer, tmp_path):
    scene, obj, mesh, path = drawer
    table = mpao.label(scene, obj)
    ok = table.column("success").to_pylist()
    k = len(ok) - 1 - ok[::-1].index(True)  # the last feasible candidate
    p = mpao.plan(scene, obj, k)
    assert p["candidate"]["index"] == k
    out = tmp_path / "plan.json"
    cli("plan", "--scene", mesh, "--object", path, "--candidate", k, "--out", out)
    ref = json.loads(out.read_text())
    assert p["success"] and ref["success"]
    np.testing.assert_array_equal(p["waypoint_q"], np.array(ref["waypoint_q"]))
    np.testing.assert_array_equal(p["base_pose"], np.array(ref["base_pose"]))
    np.testing.assert_array_equal(p["states"]["q"], np.array([s["q"] for s in ref["steps"]]))
    assert p["states"]["q"].shape[1] == 7
    assert p["outcome"] == ref["outcome"]


def test_render_equals_mpao_render(drawer, tmp_path):
    scene, obj, mesh, path = drawer
    cli("render", "--scene", mesh, "--object", path, "--out", tmp_path, "--views", 2, "--seed", 3)
    views = json.loads((tmp_path / f"{obj.id}.views.json").read_text())["views"]
    for k in range(2):
        v = mpao.render(scene, obj, view=k, seed=3)
        rgb = np.asarray(Image.open(tmp_path / views[k]["rgb"]).convert("RGB"))
        depth = np.load(tmp_path / views[k]["depth"])
        np.testing.assert_array_equal(v["rgb"], rgb)
        np.testing.assert_array_equal(v["depth"], depth)
        assert v["view"] == views[k]
        assert v["camera_to_world"].shape == (4, 4) and v["K"][0, 0] == views[k]["fx"]
    assert (v["depth"] > 0).sum() == views[1]["pixels_with_depth"]


def test_scores_equal_mpao_score(drawer, tmp_path):
    scene, obj, mesh, path = drawer
    for scorer in ["random:5", "onnx", "blend"]:
        out = tmp_path / "s.json"
        cli("score", "--scene", mesh, "--object", path, "--scorer", scorer, "--out", out)
        ref = json.loads(out.read_text())["scores"]
        np.testing.assert_array_equal(mpao.score(scene, obj, scorer), np.array(ref))


def test_a_search_equals_mpao_search(drawer, tmp_path):
    scene, obj, mesh, path = drawer
    out = tmp_path / "plan.json"
    r = cli("search", "--scene", mesh, "--object", path, "--scorer", "random:3", "--out", out)
    ref = json.loads(out.read_text())
    s = mpao.search(scene, obj, "random:3")
    assert s["tries_to_success"] == ref["search"]["try"]
    assert f"after {s['tries_to_success']} tries" in r.stdout
    np.testing.assert_array_equal(s["plan"]["waypoint_q"], np.array(ref["waypoint_q"]))


def test_a_python_scorer_drives_a_search(drawer):
    scene, obj, _, _ = drawer
    labels = mpao.label(scene, obj)
    ok = np.array(labels.column("success").to_pylist())
    target = int(np.flatnonzero(ok)[-1])  # the last feasible candidate
    seen = {}

    def last_feasible_first(sc, o, cands):
        seen["n"] = len(cands["index"])
        seen["columns"] = sorted(cands)
        s = np.zeros(len(cands["index"]))
        s[target] = 1.0
        # Then the farthest rows first: a deterministic order of the rest.
        return s + cands["row"] * 1e-3

    r = mpao.search(scene, obj, last_feasible_first)
    assert seen["n"] == 7040 and "base_x" in seen["columns"]
    assert r["success"] is True and r["found_at"] == 0 and r["tries"][0]["index"] == target
    with pytest.warns(DeprecationWarning, match="found_at"):
        assert r["found"] == 0 and r.get("found") == 0
    assert r["plan"]["candidate"]["index"] == target and r["plan"]["success"]
    # An array of scores is a scorer too; an infeasible-first order takes more tries.
    worst = np.where(ok, 0.0, 1.0)
    r = mpao.search(scene, obj, worst, max_tries=50)
    assert r["success"] is False and r["found_at"] is None and len(r["tries"]) == 50
    assert not any(t["success"] for t in r["tries"])
    with pytest.raises(mpao.MpaoError, match="scores given"):
        mpao.search(scene, obj, np.zeros(5))
    with pytest.raises(mpao.MpaoError, match="NaN"):
        mpao.search(scene, obj, np.full(7040, np.nan))


def _rerun():
    beside = Path(sys.executable).parent / "rerun"  # installed into this venv
    return os.environ.get("RERUN_BIN") or (str(beside) if beside.exists() else shutil.which("rerun"))


@pytest.mark.skipif(_rerun() is None, reason="Rerun's CLI (rerun-sdk 0.36.3) is not installed")
def test_record_writes_the_recording_of_mpao_inspect(drawer, tmp_path):
    scene, obj, mesh, path = drawer
    a, b = tmp_path / "py.rrd", tmp_path / "cli.rrd"
    # A search recorded first in this process (its `try` timeline) must leave nothing behind.
    mpao.record(scene, obj, tmp_path / "searched.rrd", scorer="random:1")
    info = mpao.record(scene, obj, a, candidate=12, tiles=(1, 2))
    cli("inspect", "--scene", mesh, "--object", path, "--candidate", 12, "--tiles", "1,2", "-o", b)
    assert info["candidate"] == 12 and info["bytes"] == a.stat().st_size
    rr = _rerun()
    v = subprocess.run([rr, "rrd", "verify", str(a)], capture_output=True, text=True)
    assert v.returncode == 0, v.stderr
    c = subprocess.run([rr, "rrd", "compare", "--unordered", str(a), str(b)], capture_output=True, text=True)
    assert c.returncode == 0, c.stdout + c.stderr
    # A recording of another plan differs (the comparison can fail).
    other = tmp_path / "other.rrd"
    mpao.record(scene, obj, other, candidate=13, tiles=(1, 2))
    c = subprocess.run([rr, "rrd", "compare", "--unordered", str(other), str(b)], capture_output=True, text=True)
    assert c.returncode != 0


def test_bad_input_raises_the_cli_message(drawer, tmp_path):
    scene, obj, mesh, path = drawer
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "mpao.object", "version": 1, "id": 3')
    with pytest.raises(mpao.MpaoError) as e:
        mpao.Object(bad)
    r = cli("plan", "--scene", mesh, "--object", bad, "--candidate", 0, "--out", tmp_path / "p.json", check=False)
    assert r.returncode == e.value.exit_code == 1
    assert r.stderr.strip() == f"error: {e.value}"
    with pytest.raises(mpao.MpaoError) as e:
        mpao.Scene(tmp_path / "missing.obj")
    assert "missing.obj" in str(e.value)
    # Flags: the same checks, exit code 2.
    with pytest.raises(mpao.MpaoError, match="--heights 0.01") as e:
        mpao.label(scene, obj, heights=[0.01])
    assert e.value.exit_code == 2
    r = cli("label", "--scene", mesh, "--object", path, "--out", tmp_path / "l.parquet", "--heights", "0.01", check=False)
    assert r.returncode == 2 and f"error: {e.value}" in r.stderr
    with pytest.raises(mpao.MpaoError, match="invalid value 'bogus'"):
        mpao.plan(scene, obj, 0, decoder="bogus")
    # A negative number is a value, refused as the command line refuses it.
    with pytest.raises(mpao.MpaoError, match="invalid value '-1' for 'goal_tol_m'") as e:
        mpao.label(scene, obj, goal_tol_m=-1)
    assert e.value.exit_code == 2
    with pytest.raises(mpao.MpaoError, match="there are 7040 candidates"):
        mpao.plan(scene, obj, 7040)
    with pytest.raises(mpao.MpaoError, match="unexpected keyword argument 'no_such_flag'"):
        mpao.label(scene, obj, no_such_flag=1)
    # A value that looks like a flag is still the keyword's value.
    with pytest.raises(mpao.MpaoError, match="invalid value '--x' for 'decoder'"):
        mpao.plan(scene, obj, 0, decoder="--x")


def test_the_module_shows_its_api_and_the_embedded_dataset(tmp_path, monkeypatch):
    assert dir(mpao) == sorted(mpao.__all__)
    for imported in ("np", "pa", "pq", "os", "json"):
        assert not hasattr(mpao, imported), imported
    # Dataset() is the embedded dataset: the clone's assets/dataset, written once.
    monkeypatch.setenv("MPAO_CACHE_DIR", str(tmp_path / "cache"))
    ds = mpao.Dataset()
    assert ds.root.parent == tmp_path / "cache"
    ref = mpao.Dataset(DATASET)
    assert [o[0] for o in ds.objects()] == [o[0] for o in ref.objects()]
    for (_, mesh, path), (_, ref_mesh, ref_path) in list(zip(ds.objects(), ref.objects()))[::40]:
        assert path.read_bytes() == ref_path.read_bytes() and mesh.read_bytes() == ref_mesh.read_bytes()
    assert mpao.Dataset().root == ds.root and len(list((tmp_path / "cache").iterdir())) == 1


def test_long_calls_release_the_gil(drawer):
    scene, obj, _, _ = drawer
    ticks = []
    t = threading.Thread(target=lambda: mpao.label(scene, obj, threads=1))
    start = time.perf_counter()
    t.start()
    while t.is_alive():
        ticks.append(time.perf_counter())
        time.sleep(0.005)
    t.join()
    took = time.perf_counter() - start
    # The main thread kept running while the labels were computed (with the GIL held it
    # would tick once or twice).
    assert took > 0.2 and len(ticks) > 0.5 * took / 0.005 * 0.5, (took, len(ticks))


def test_robot_and_generate(tmp_path):
    panda = mpao.Robot()
    assert panda.dof == 7 and panda.tip_link
    lo, hi = panda.limits
    q = (lo + hi) / 2
    assert panda.fk(q).shape == (4, 4)
    with pytest.raises(mpao.MpaoError):
        panda.fk([0.0])
    with pytest.raises(mpao.MpaoError):
        mpao.Robot(urdf=tmp_path / "none.urdf")
    ds = mpao.generate(tmp_path / "ds", scenes=1, seed=5)
    cli("generate", "--out", tmp_path / "ref", "--scenes", 1, "--seed", 5)
    assert [o[0] for o in ds.objects()] == [o[0] for o in mpao.Dataset(tmp_path / "ref").objects()]
    first = ds.objects()[0][2]
    ref = tmp_path / "ref" / first.relative_to(ds.root)
    assert first.read_text() == ref.read_text()
    # The same with --variety: the module's scene equals the binary's, and differs from classic.
    mpao.generate(tmp_path / "vds", scenes=1, seed=5, variety="shifted")
    cli("generate", "--out", tmp_path / "vref", "--scenes", 1, "--seed", 5, "--variety", "shifted")
    mesh = lambda d: (d / first.relative_to(ds.root).parts[0] / "scene.obj").read_text()
    assert mesh(tmp_path / "vds") == mesh(tmp_path / "vref") != mesh(tmp_path / "ref")
    with pytest.raises(mpao.MpaoError, match="variety"):
        mpao.generate(tmp_path / "bad", scenes=1, variety="wild")


def test_the_type_stubs_name_what_the_extension_module_has():
    import ast

    from mpao import _mpao

    tree = ast.parse((Path(mpao.__file__).parent / "_mpao.pyi").read_text())
    stub = {}
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            stub[node.name] = None
        elif isinstance(node, ast.ClassDef):
            stub[node.name] = {n.name for n in node.body if isinstance(n, ast.FunctionDef) and not n.name.startswith("_")}
        elif isinstance(node, ast.AnnAssign):
            stub[node.target.id] = None
    public = {n for n in dir(_mpao) if not n.startswith("_")}
    assert set(stub) == public
    for name, members in stub.items():
        if isinstance(members, set) and name != "MpaoError":
            have = {m for m in dir(getattr(_mpao, name)) if not m.startswith("_")}
            assert members == have, name
    assert (Path(mpao.__file__).parent / "py.typed").exists()


def test_train_check_scorer_runs_the_shipped_model_through_the_module(tmp_path):
    # train/check_scorer.py: tract (mpao.score) against onnxruntime on export-training's inputs.
    pytest.importorskip("onnxruntime")
    labels, tensors = tmp_path / "labels", tmp_path / "t"
    cli("label", "--dataset", DATASET, "--split", "test", "--out", labels)
    cli("export-training", "--dataset", DATASET, "--labels", labels, "--split", "test", "--views", "1",
        "--size", "128", "--out", tensors)
    model = ROOT / "assets" / "models" / "scorer.onnx"
    report = tmp_path / "check.json"
    script = ROOT / "train" / "check_scorer.py"
    r = subprocess.run([sys.executable, str(script), "--data", str(tensors), "--onnx", str(model),
                        "--out", str(report)], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    rep = json.loads(report.read_text())
    assert rep["objects"] == len(mpao.Dataset(DATASET).objects("test"))
    assert rep["max_abs_diff"] < 1e-3 and rep["same_first_hits"]
    # A tolerance below what float32 inference can give fails it.
    r = subprocess.run([sys.executable, str(script), "--data", str(tensors), "--onnx", str(model),
                        "--tolerance", "0"], capture_output=True, text=True)
    assert r.returncode == 1 and "differ" in r.stderr


def test_check_trajectory_judges_a_plan_as_the_cli_does(drawer, tmp_path):
    scene, obj, mesh, path = drawer
    p = mpao.plan(scene, obj, 0)
    assert p["success"]
    ok = mpao.check_trajectory(scene, obj, p["target_q"], p["base_pose"], p["column_height"])
    assert ok["success"] and ok["outcome"] == p["outcome"]
    # 2 cm aside: off the path at every state, as mpao check-trajectory says.
    moved = p["base_pose"].copy()
    moved[0, 3] += 0.02
    off = mpao.check_trajectory(scene, obj, p["target_q"], moved, p["column_height"])
    traj = tmp_path / "t.json"
    traj.write_text(json.dumps({"format": "mpao.trajectory", "version": 1, "base_pose": moved.tolist(),
                                "column_height": p["column_height"], "q": p["target_q"].tolist()}))
    r = cli("check-trajectory", "--scene", mesh, "--object", path, "--trajectory", traj,
            "--out", tmp_path / "r.json", check=False)
    assert r.returncode == 3 and not off["success"]
    ref = json.loads((tmp_path / "r.json").read_text())
    for k in ("outcome", "goal", "deviation", "collisions", "outside_limits"):
        assert off[k] == ref[k], k
    np.testing.assert_array_equal(off["states"]["translation"], [s["translation"] for s in ref["steps"]])
    with pytest.raises(mpao.MpaoError, match="configuration 0 has 2 values"):
        mpao.check_trajectory(scene, obj, [[0.0, 1.0]], p["base_pose"], p["column_height"])
    with pytest.raises(mpao.MpaoError, match="not one of the column heights"):
        mpao.check_trajectory(scene, obj, p["target_q"], p["base_pose"], 0.7)


def test_grasps_label_plan_and_search_as_the_cli(drawer, tmp_path):
    scene, obj, mesh, path = drawer
    table = mpao.label(scene, obj, grasps=2)
    out = tmp_path / "g.labels.parquet"
    cli("label", "--scene", mesh, "--object", path, "--grasps", "2", "--out", out)
    ref = pq.read_table(out)
    assert table.num_rows == ref.num_rows == 2 * 7040
    for name in ref.schema.names:
        assert table.column(name).equals(ref.column(name)), name
    assert table.column("grasp").to_pylist() == [0] * 7040 + [1] * 7040
    ok = table.column("success").to_pylist()
    k = 7040 + ok[7040:].index(True)  # a feasible candidate held by the fingertips
    p = mpao.plan(scene, obj, k, grasps=2)
    assert p["candidate"]["index"] == k and p["candidate"]["grasp"] == 1 and p["success"]
    r = mpao.search(scene, obj, "random:5", grasps=2)
    t = r["tries"][r["found_at"]]
    assert r["success"] and ok[t["index"]] and t["grasp"] == t["index"] // 7040
    with pytest.raises(mpao.MpaoError, match="grasps"):
        mpao.label(scene, obj, grasps=7)
