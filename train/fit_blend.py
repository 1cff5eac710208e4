#!/usr/bin/env python3
"""Chooses the weight W of `--scorer blend:PRIOR.json,W[,MODEL.onnx]` on a tuning split.

For each W of a sweep, `mpao eval` counts the tries of the blend on the split (from the labels,
view 0); the prior and the model alone are evaluated beside it. Each family's ratio r_f = blend
mean tries / prior mean tries says how the blend does against the prior; the W kept is the one
with the smallest geometric mean of r_f over the families (each type counts the same, however
many tries it needs), among the W with every r_f <= 1 when there are such W. Writes OUT/fit.json
(every W's table and the choice). Standard library only; the tuning split must not be one any
figure is reported on.

  train/fit_blend.py --mpao target/release/mpao --dataset D --split all --labels L \
      --prior P.json [--model M.onnx] --out DIR
"""

import argparse
import json
import math
import subprocess
import sys
from pathlib import Path

SWEEP = [0.0, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0]


def evaluate(a, scorer, out):
    """The eval table of one scorer: {family: mean tries} over families with solvable objects."""
    cmd = [a.mpao, "eval", "--dataset", a.dataset, "--split", a.split, "--labels", a.labels,
           "--scorer", scorer, "--out", str(out)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"fit_blend: {' '.join(cmd)} failed ({r.returncode}):\n{r.stderr}")
    table = json.loads((out / "eval.json").read_text())["table"]
    return {row["family"]: row["mean_tries"] for row in table
            if row["solvable"] > 0 and row["mean_tries"] is not None}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    for f in ["mpao", "dataset", "split", "labels", "prior", "out"]:
        p.add_argument("--" + f, required=True)
    p.add_argument("--model", default="", help="the model (default: the shipped one)")
    p.add_argument("--sweep", default=",".join(map(str, SWEEP)), help="the weights tried")
    a = p.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    prior = evaluate(a, f"prior:{a.prior}", out / "prior")
    model = evaluate(a, f"onnx:{a.model}" if a.model else "onnx", out / "model")
    rows = []
    for w in [float(x) for x in a.sweep.split(",")]:
        spec = f"blend:{a.prior},{w}" + (f",{a.model}" if a.model else "")
        t = evaluate(a, spec, out / f"w{w}")
        ratios = [t[f] / prior[f] for f in prior if f != "all" and f in t]
        gmean = math.exp(sum(map(math.log, ratios)) / len(ratios))
        rows.append({"weight": w, "mean_tries": t, "worst_ratio_to_prior": max(ratios),
                     "geometric_mean_ratio_to_prior": gmean})
        print(f"W {w:6.2f}: vs prior worst {max(ratios):.3f} geometric mean {gmean:.3f}  " +
              "  ".join(f"{f} {v:.2f}" for f, v in sorted(t.items())), flush=True)
    ok = [r for r in rows if r["worst_ratio_to_prior"] <= 1.0] or rows
    best = min(ok, key=lambda r: r["geometric_mean_ratio_to_prior"])
    fit = {"dataset": a.dataset, "split": a.split, "labels": a.labels, "prior": a.prior,
           "model": a.model or "shipped", "criterion": "min over W of the geometric mean over families of blend "
           "mean tries / prior mean tries (view 0), among W with every ratio <= 1 if any",
           "prior_mean_tries": prior, "model_mean_tries": model, "sweep": rows,
           "weight": best["weight"]}
    (out / "fit.json").write_text(json.dumps(fit, indent=1))
    print(f"prior: {prior}\nmodel: {model}\nchosen W = {best['weight']}")


if __name__ == "__main__":
    main()
