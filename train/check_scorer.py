#!/usr/bin/env python3
"""Checks an exported scorer as mpao runs it, through the mpao Python module.

For every object of a split of an `mpao export-training` folder (its view-0 inputs), the
object and its scene are read through `mpao` (the dataset the manifest names) and scored by
the model with tract, as `mpao score --scorer onnx:MODEL` does; the same model is run by
onnxruntime on the exported input tensor. Reports the largest difference between the two,
and per type the median number of tries to the first feasible candidate (the exported
labels) in each order. Exits 1 when they disagree beyond --tolerance.

    python train/check_scorer.py --data TENSORS --onnx assets/models/scorer.onnx --split test
"""

import argparse
import json
import os
import sys

import numpy as np


def first_hit(scores, feasible):
    """Tries to the first feasible candidate in descending-score order (None: none feasible)."""
    if not feasible.any():
        return None
    order = np.argsort(-scores, kind="stable")
    return int(np.flatnonzero(feasible[order])[0]) + 1


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--data", required=True, help="export-training folder")
    p.add_argument("--onnx", required=True, help="the model (ONNX)")
    p.add_argument("--split", default="test")
    p.add_argument("--dataset", help="the dataset (default: the one the manifest names)")
    p.add_argument("--tolerance", type=float, default=1e-3, help="largest accepted |tract - onnxruntime| per score")
    p.add_argument("--out", help="report (JSON)")
    a = p.parse_args()

    import mpao
    import onnxruntime as ort

    man = json.load(open(os.path.join(a.data, "manifest.json")))
    if man.get("format") != "mpao.training" or man.get("version") != 1:
        sys.exit(f"{a.data}/manifest.json: not an mpao.training v1 manifest")
    entries = [e for e in man["entries"] if e["split"] == a.split and e["view"] == 0]
    if not entries:
        sys.exit(f"{a.data}: no view-0 entries of split {a.split}")
    ds = mpao.Dataset(a.dataset or man["dataset"])
    files = {}
    for _, mesh, path in ds.objects(a.split):
        files[mpao.Object(path).id] = (mesh, path)
    sess = ort.InferenceSession(a.onnx, providers=["CPUExecutionProvider"])
    name = sess.get_inputs()[0].name
    scenes = {}
    rows, worst = [], 0.0
    for e in entries:
        mesh, path = files[e["object"]]
        if mesh not in scenes:
            scenes = {mesh: mpao.Scene(mesh)}  # objects of a scene are listed together
        obj = mpao.Object(path)
        tract = mpao.score(scenes[mesh], obj, f"onnx:{a.onnx}")
        x = np.load(os.path.join(a.data, e["input"])).astype(np.float32)[None]
        ref = sess.run(None, {name: x})[0].reshape(-1).astype(np.float64)
        feasible = np.load(os.path.join(a.data, e["label"])).reshape(-1) > 0.5
        diff = float(np.max(np.abs(tract - ref)))
        worst = max(worst, diff)
        rows.append({"object": e["object"], "family": e["family"], "max_abs_diff": diff,
                     "tries_tract": first_hit(tract, feasible), "tries_onnxruntime": first_hit(ref, feasible)})
    per = {}
    for fam in sorted({r["family"] for r in rows}):
        rs = [r for r in rows if r["family"] == fam]
        med = lambda k: float(np.median([r[k] for r in rs if r[k] is not None])) if any(r[k] for r in rs) else None
        per[fam] = {"objects": len(rs), "median_tries_tract": med("tries_tract"),
                    "median_tries_onnxruntime": med("tries_onnxruntime")}
    same_order = all(r["tries_tract"] == r["tries_onnxruntime"] for r in rows)
    report = {"model": a.onnx, "split": a.split, "objects": len(rows), "max_abs_diff": worst,
              "same_first_hits": same_order, "per_type": per, "per_object": rows}
    if a.out:
        with open(a.out, "w") as f:
            json.dump(report, f, indent=1)
    for fam, v in per.items():
        print(f"{fam:<16} {v['objects']:>4} objects  median tries: tract {v['median_tries_tract']}, onnxruntime {v['median_tries_onnxruntime']}")
    print(f"{len(rows)} objects: largest |tract - onnxruntime| {worst:.2e}; same first hits: {same_order}")
    if worst > a.tolerance:
        print(f"error: tract and onnxruntime differ by {worst:.2e} > {a.tolerance}", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
