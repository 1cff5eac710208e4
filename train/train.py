#!/usr/bin/env python3
"""Trains mpao's learned scorer: rendered RGB-D view of an object -> 7040 candidate logits.

Input: the folder written by `mpao export-training --split all` (manifest `mpao.training` v1):
float32 4 x S x S views (RGB 0-1, depth / 5 m) and float32 40 x 11 x 16 labels (1 = feasible).
Trains on the dataset's train split (every exported view), selects the epoch by the val split's
average precision on view 0 (the view the Rust scorer renders), never looks at the test split.
Each epoch draws its views with weights that lift the rare types (a type's share grows from
n_t / N to about sqrt(n_t) / sum sqrt(n): toilet lids are 2 % of the objects), and varies the
lighting of every RGB image it trains on (a brightness gain 0.7-1.3 and a colour cast 0.9-1.1
per channel, seeded) — the renderer's shading is a fixed headlight.
Writes the ONNX model (fixed input 1 x 4 x S x S, output 1 x 40 x 11 x 16 logits), its model
card (JSON) and a per-epoch log (JSON lines). Seeded; CPU only.

    python train/train.py --data DIR --onnx assets/models/scorer.onnx --card assets/models/scorer.json
"""

import argparse
import hashlib
import json
import math
import os
import sys
import time

import numpy as np
import torch
from torch import nn


def conv(cin, cout, stride):
    return nn.Sequential(nn.Conv2d(cin, cout, 3, stride, 1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


class Scorer(nn.Module):
    """A small CNN (the paper used ResNet-34 with ImageNet weights, which cannot be had here).

    Five stride-2 stages bring S x S to S/32 x S/32; the map is flattened, not pooled, because
    where the part and its marker sit in the image says where the robot can stand. Two dense
    layers give one logit per candidate.
    """

    def __init__(self, size, out_shape, width=32, hidden=256):
        super().__init__()
        w = width
        self.features = nn.Sequential(
            nn.Sequential(nn.Conv2d(4, w, 5, 2, 2, bias=False), nn.BatchNorm2d(w), nn.ReLU(inplace=True)),
            conv(w, 2 * w, 2),
            conv(2 * w, 4 * w, 2),
            conv(4 * w, 4 * w, 1),
            conv(4 * w, 6 * w, 2),
            conv(6 * w, 6 * w, 1),
            conv(6 * w, 8 * w, 2),
        )
        cells = (size // 32) ** 2
        self.out_shape = tuple(out_shape)
        self.head = nn.Sequential(
            nn.Flatten(),
            nn.Linear(8 * w * cells, hidden),
            nn.ReLU(inplace=True),
            nn.Dropout(0.3),
            nn.Linear(hidden, int(np.prod(out_shape))),
        )

    def forward(self, x):
        return self.head(self.features(x)).reshape((-1,) + self.out_shape)


def desaturate(x, rng, share):
    """Pulls the colours of a random `share` of the batch's images towards their grey by U(0.5, 1),
    in place, leaving the marker (pure red as `render` draws it, scaled by the gain) as it is."""
    pick = rng.random(len(x)) < share
    if not pick.any():
        return
    rgb = x[pick, :3]
    grey = rgb.mean(1, keepdims=True)
    marker = (rgb[:, 0:1] > 0.3) & (rgb[:, 1:2] < 0.01) & (rgb[:, 2:3] < 0.01)
    t = rng.uniform(0.5, 1.0, (len(rgb), 1, 1, 1))
    x[pick, :3] = np.where(marker, rgb, rgb + t * (grey - rgb))


def average_precision(scores, labels):
    """Average precision of one ranking (all candidates of all objects pooled)."""
    order = np.argsort(-scores, kind="stable")
    y = labels[order]
    npos = y.sum()
    if npos == 0:
        return float("nan")
    hits = np.cumsum(y)
    return float((hits[y > 0] / (np.nonzero(y > 0)[0] + 1)).sum() / npos)


def first_hit(scores, labels):
    """Tries until the first feasible candidate when trying in score order (ties by index)."""
    order = np.lexsort((np.arange(len(scores)), -scores))
    return int(np.argmax(labels[order] > 0)) + 1


def load(data, split, views):
    man = json.load(open(os.path.join(data, "manifest.json")))
    if man.get("format") != "mpao.training" or man.get("version") != 1:
        sys.exit(f"{data}/manifest.json: not an mpao.training v1 manifest")
    entries = [e for e in man["entries"] if e["split"] == split and e["view"] in views]
    if not entries:
        sys.exit(f"{data}: no {split} entries with views {sorted(views)}")
    objects = sorted({e["object"] for e in entries})
    index = {o: i for i, o in enumerate(objects)}
    labels = np.stack([np.load(os.path.join(data, "labels", o + ".npy")) for o in objects]).astype(np.float32)
    x = np.stack([np.load(os.path.join(data, e["input"])).astype(np.float16) for e in entries])
    obj = np.array([index[e["object"]] for e in entries])
    types = {e["object"]: e["family"] for e in entries}
    return man, x, obj, labels, [types[o] for o in objects]


def evaluate(model, x, obj, labels, batch, families=None):
    model.eval()
    out = []
    with torch.no_grad():
        for i in range(0, len(x), batch):
            out.append(model(torch.from_numpy(x[i : i + batch].astype(np.float32))).reshape(-1, labels[0].size))
    logits = torch.cat(out)
    y = torch.from_numpy(labels[obj].reshape(len(obj), -1))
    loss = float(nn.functional.binary_cross_entropy_with_logits(logits, y))
    s = logits.numpy()
    yy = y.numpy()
    ap = average_precision(s.reshape(-1), yy.reshape(-1))
    solvable = [i for i in range(len(s)) if yy[i].any()]
    hits = {i: first_hit(s[i], yy[i]) for i in solvable}
    tries = list(hits.values())
    per_type = {}
    for f in sorted(set(families or [])):
        t = [hits[i] for i in solvable if families[obj[i]] == f]
        per_type[f] = float(np.mean(t)) if t else None
    return {"loss": loss, "ap": ap, "median_tries": float(np.median(tries)) if tries else None,
            "mean_tries_per_type": per_type}, s


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--data", required=True, help="export-training folder (--split all)")
    p.add_argument("--onnx", required=True, help="ONNX file to write")
    p.add_argument("--card", required=True, help="model card (JSON) to write")
    p.add_argument("--log", help="per-epoch log, JSON lines (default: next to the card)")
    p.add_argument("--epochs", type=int, default=12)
    p.add_argument("--batch", type=int, default=64)
    p.add_argument("--lr", type=float, default=2e-3)
    p.add_argument("--width", type=int, default=32)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--max-minutes", type=float, default=55.0, help="stop starting epochs after this")
    p.add_argument("--desaturate", type=float, default=0.0,
                   help="share of training images whose colours are pulled towards grey by U(0.5, 1), the marker's "
                        "red pixels kept (colour-independence for fronts of other colours)")
    a = p.parse_args()

    torch.manual_seed(a.seed)
    np.random.seed(a.seed)
    torch.set_num_threads(a.threads)
    torch.use_deterministic_algorithms(True, warn_only=True)
    t0 = time.time()

    man, xt, ot, yt, ft = load(a.data, "train", set(range(man_views(a.data))))
    _, xv, ov, yv, fv = load(a.data, "val", {0})
    size = man["size"]
    out_shape = man["label"]["shape"]
    print(f"train: {len(xt)} views of {len(yt)} objects; val: {len(xv)} views (view 0); "
          f"loaded in {time.time() - t0:.0f} s", flush=True)

    model = Scorer(size, out_shape, a.width)
    # Start from the train split's per-candidate success rate: the net then learns how an object
    # differs from the average one instead of first learning that almost everything fails.
    rate = yt.reshape(len(yt), -1).mean(0).clip(1e-4, 1 - 1e-4)
    with torch.no_grad():
        model.head[-1].bias.copy_(torch.from_numpy(np.log(rate / (1 - rate))))
    params = sum(p.numel() for p in model.parameters())
    # What the net must beat: every val object ranked by the train split's success rates alone.
    flat_v = yv[ov].reshape(len(ov), -1)
    solvable = [i for i in range(len(flat_v)) if flat_v[i].any()]
    baseline = {"val_ap": average_precision(np.tile(rate, len(flat_v)), flat_v.reshape(-1)),
                "val_median_tries": float(np.median([first_hit(rate, flat_v[i]) for i in solvable])) if solvable else None}
    print(f"baseline (train success rate per candidate): {json.dumps(baseline)}", flush=True)
    opt = torch.optim.AdamW(model.parameters(), lr=a.lr, weight_decay=1e-4)
    steps = a.epochs * math.ceil(len(xt) / a.batch)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=a.lr, total_steps=steps, pct_start=0.15)
    log_path = a.log or os.path.join(os.path.dirname(os.path.abspath(a.card)), "scorer.log.jsonl")
    os.makedirs(os.path.dirname(os.path.abspath(log_path)), exist_ok=True)
    log = open(log_path, "w")
    rng = np.random.default_rng(a.seed)
    # Per-view draw weights: each type's total weight proportional to sqrt(its object count).
    fam = np.array([ft[o] for o in ot])
    counts = {f: int((fam == f).sum()) for f in set(fam)}
    w = np.array([math.sqrt(counts[f]) / counts[f] for f in fam])
    w /= w.sum()
    print("draw share per type: " + json.dumps({f: round(float(w[fam == f].sum()), 3) for f in sorted(counts)}),
          flush=True)
    best = None
    history = []
    for epoch in range(1, a.epochs + 1):
        te = time.time()
        model.train()
        perm = rng.choice(len(xt), size=len(xt), replace=True, p=w)
        total, n = 0.0, 0
        for i in range(0, len(perm), a.batch):
            b = perm[i : i + a.batch]
            x = xt[b].astype(np.float32)
            gain = rng.uniform(0.7, 1.3, (len(b), 1, 1, 1)) * rng.uniform(0.9, 1.1, (len(b), 3, 1, 1))
            x[:, :3] = np.clip(x[:, :3] * gain, 0.0, 1.0)
            if a.desaturate > 0:
                desaturate(x, rng, a.desaturate)
            x = torch.from_numpy(x)
            y = torch.from_numpy(yt[ot[b]])
            loss = nn.functional.binary_cross_entropy_with_logits(model(x), y)
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
            total += loss.item() * len(b)
            n += len(b)
        val, _ = evaluate(model, xv, ov, yv, 128, fv)
        row = {"epoch": epoch, "train_loss": total / n, "val_loss": val["loss"], "val_ap": val["ap"],
               "val_median_tries": val["median_tries"], "val_mean_tries_per_type": val["mean_tries_per_type"],
               "seconds": time.time() - te}
        history.append(row)
        print(json.dumps(row), flush=True)
        log.write(json.dumps(row) + "\n")
        log.flush()
        if best is None or val["ap"] > best[0]["val_ap"]:
            best = (row, {k: v.clone() for k, v in model.state_dict().items()})
        elapsed = (time.time() - t0) / 60
        if epoch < a.epochs and elapsed + row["seconds"] / 60 > a.max_minutes:
            print(f"stopping after epoch {epoch}: {elapsed:.1f} min of {a.max_minutes}", flush=True)
            break

    row, state = best
    model.load_state_dict(state)
    model.eval()
    dummy = torch.zeros(1, 4, size, size)
    os.makedirs(os.path.dirname(os.path.abspath(a.onnx)), exist_ok=True)
    torch.onnx.export(model, (dummy,), a.onnx, input_names=["image"], output_names=["scores"], opset_version=18,
                      dynamo=True, external_data=False)
    blob = open(a.onnx, "rb").read()
    card = {
        "format": "mpao.model_card", "version": 1,
        "model": os.path.basename(a.onnx), "sha256": hashlib.sha256(blob).hexdigest(), "bytes": len(blob),
        "input": {"name": "image", "shape": [1, 4, size, size], "dtype": "float32",
                  "channels": man["input"]["channels"], "normalisation": man["input"]["normalisation"],
                  "view": "render view 0 (seed 0) of the object, closed part in place, red marker on the handle; trained on views "
                          f"0-{man['views'] - 1}"},
        "output": {"name": "scores", "shape": [1] + list(out_shape),
                   "meaning": "logit of feasibility per candidate, candidate index order (channel = height * arms + arm)"},
        "architecture": f"CNN, 7 conv layers (width {a.width}), flatten, dense 256, dense 7040; {params} parameters",
        "training": {
            "data": {"export": os.path.abspath(a.data), "dataset": man["dataset"], "labels": man["labels"],
                     "views_per_object": man["views"], "train_views": int(len(xt)), "train_objects": int(len(yt)),
                     "val_objects": int(len(yv))},
            "command": " ".join(["python"] + sys.argv),
            "reproduce": "train/reproduce.sh (dataset, labels, export, this training)",
            "torch": torch.__version__, "seed": a.seed, "threads": a.threads, "epochs_run": len(history),
            "epoch_chosen": row["epoch"], "selection": "best val average precision (view 0)",
            "loss": "binary cross-entropy with logits", "optimizer": f"AdamW lr {a.lr} one-cycle, batch {a.batch}",
            "sampling": "views drawn with replacement, each type's share proportional to sqrt(its object count)",
            "augmentation": "RGB brightness gain U(0.7, 1.3) times per-channel U(0.9, 1.1), clipped to [0, 1]"
                            + (f"; {a.desaturate:.0%} of the images pulled towards grey by U(0.5, 1), marker kept"
                               if a.desaturate > 0 else ""),
            "minutes": round((time.time() - t0) / 60, 1),
        },
        "final": {k: row[k] for k in ("train_loss", "val_loss", "val_ap", "val_median_tries")},
        "baseline": dict(baseline, ranking="train split's success rate per candidate, the same for every object"),
        "history": history,
    }
    json.dump(card, open(a.card, "w"), indent=1)
    print(f"wrote {a.onnx} ({len(blob) / 1e6:.1f} MB) and {a.card}: epoch {row['epoch']}, val AP {row['val_ap']:.3f}")


def man_views(data):
    return json.load(open(os.path.join(data, "manifest.json")))["views"]


if __name__ == "__main__":
    main()
