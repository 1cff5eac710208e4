#!/usr/bin/env python3
"""Trains the paper's pure-learning baseline (mpao's `imitation` scorer).

A network looks at the rendered view with the marker (4 x S x S, as the learned scorer) and the
10 waypoints in that view's camera frame (10 x 9: position, two rotation columns) and outputs
K = 100 trajectories — base grid row and column, column height, 10 configurations of 7 joints —
and a predicted loss per trajectory, by which mpao ranks them. Trained with Hungarian matching
(train/matching.py): each prediction is paired with a unique feasible plan of the object's labels
(L2 on the pairs, in units of each quantity's spread over the training plans), and the loss head
regresses, jointly, the log of the cost it was charged.

Input: the folder of `mpao export-training --trajectories N` (manifest `mpao.training` v1 with
`waypoints` and `trajectories` per entry). Trains on the train split (every exported view),
selects the epoch by the val split's matched cost on view 0 (the view mpao renders), never looks
at the test split. Writes the ONNX model (inputs image 1x4xSxS and waypoints 1x10x9; outputs
trajectories 1xKx73 in physical units and losses 1xK), its card (JSON) and a per-epoch log.
Seeded; CPU only.

    python train/imitation.py --data DIR --onnx assets/models/imitation.onnx --card assets/models/imitation.json
"""

import argparse
import hashlib
import json
import os
import sys
import time

import numpy as np
import torch
from torch import nn

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from matching import loss_targets, match, pair_costs  # noqa: E402


def block(cin, cout, k, stride):
    return nn.Sequential(nn.Conv2d(cin, cout, k, stride, k // 2, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


class Imitation(nn.Module):
    """A small CNN on the image and an MLP on the waypoints, joined by two dense layers that
    give K normalised trajectories and K log-losses. The normalisation (each output's mean and
    spread over the training plans) is part of the model, so ONNX gives physical units."""

    def __init__(self, size, k, width, mean, std, hidden=512, w=24):
        super().__init__()
        self.k, self.width = k, width
        self.features = nn.Sequential(
            block(4, w, 5, 2), block(w, 2 * w, 3, 2), block(2 * w, 4 * w, 3, 2), block(4 * w, 4 * w, 3, 2),
            block(4 * w, 6 * w, 3, 2),
        )
        cells = (size // 32) ** 2
        self.image = nn.Sequential(nn.Flatten(), nn.Linear(6 * w * cells, hidden), nn.ReLU(inplace=True))
        self.wp = nn.Sequential(nn.Flatten(), nn.Linear(90, 256), nn.ReLU(inplace=True), nn.Linear(256, 256), nn.ReLU(inplace=True))
        self.trunk = nn.Sequential(nn.Linear(hidden + 256, hidden), nn.ReLU(inplace=True))
        self.traj = nn.Linear(hidden, k * width)
        self.loss = nn.Linear(hidden, k)
        self.register_buffer("mean", torch.as_tensor(mean, dtype=torch.float32))
        self.register_buffer("std", torch.as_tensor(std, dtype=torch.float32))

    def normalised(self, image, waypoints):
        h = self.trunk(torch.cat([self.image(self.features(image)), self.wp(waypoints)], dim=1))
        return self.traj(h).view(-1, self.k, self.width), self.loss(h)

    def forward(self, image, waypoints):
        z, log_loss = self.normalised(image, waypoints)
        return z * self.std + self.mean, torch.exp(log_loss)


def load(data, split, views):
    man = json.load(open(os.path.join(data, "manifest.json")))
    if man.get("format") != "mpao.training" or "trajectories" not in man or not man["trajectories"]:
        sys.exit(f"{data}: not an `mpao export-training --trajectories N` folder")
    xs, ws, ts, ids = [], [], [], []
    for e in man["entries"]:
        if e["split"] != split or e["view"] not in views or not e.get("trajectories"):
            continue
        t = np.load(os.path.join(data, e["trajectories"]))
        if len(t) == 0:
            continue  # no feasible plan to imitate
        xs.append(np.load(os.path.join(data, e["input"])))
        ws.append(np.load(os.path.join(data, e["waypoints"])))
        ts.append(t.astype(np.float32))
        ids.append((e["object"], e["family"], e["view"]))
    return np.stack(xs) if xs else None, np.stack(ws) if ws else None, ts, ids, man


def matched_cost(model, x, w, ts, batch=64):
    """Mean over samples of the matched pairs' cost (normalised units), and of the cost of the
    trajectory the loss head ranks first to its nearest plan."""
    model.eval()
    pair, first = [], []
    with torch.no_grad():
        for i in range(0, len(x), batch):
            z, ll = model.normalised(torch.from_numpy(x[i:i + batch]), torch.from_numpy(w[i:i + batch]))
            for j in range(z.shape[0]):
                tn = ((torch.from_numpy(ts[i + j]) - model.mean) / model.std).numpy()
                cost = pair_costs(z[j].numpy(), tn)
                r, c = match(cost)
                pair.append(cost[r, c].mean())
                first.append(cost[int(ll[j].argmin())].min())
    return float(np.mean(pair)), float(np.mean(first))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", required=True)
    ap.add_argument("--val-data", help="the val split's export, when it is another folder (default: --data)")
    ap.add_argument("--onnx", required=True)
    ap.add_argument("--card", required=True)
    ap.add_argument("--log")
    ap.add_argument("--k", type=int, default=100)
    ap.add_argument("--epochs", type=int, default=40)
    ap.add_argument("--batch", type=int, default=32)
    ap.add_argument("--lr", type=float, default=1e-3)
    ap.add_argument("--loss-weight", type=float, default=0.1, help="weight of the loss head's term")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    torch.manual_seed(a.seed)
    np.random.seed(a.seed)
    torch.set_num_threads(a.threads)
    t0 = time.time()
    x, w, ts, ids, man = load(a.data, "train", range(man_views(a.data)))
    vx, vw, vts, vids, _ = load(a.val_data or a.data, "val", [0])
    if x is None or vx is None:
        sys.exit(f"{a.data}: no train or val entries with feasible plans")
    size, width = x.shape[-1], ts[0].shape[1]
    allt = np.concatenate(ts)
    mean, std = allt.mean(0), allt.std(0) + 1e-3
    print(f"train {len(x)} views of {len(set(i[0] for i in ids))} objects ({len(allt)} plans), val {len(vx)} objects; "
          f"size {size}, {width} numbers per trajectory", flush=True)
    model = Imitation(size, a.k, width, mean, std)
    opt = torch.optim.Adam(model.parameters(), lr=a.lr)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, a.epochs)
    tsn = [torch.from_numpy((t - mean) / std) for t in ts]
    best, best_state, log = None, None, []
    logf = open(a.log, "w") if a.log else None
    for epoch in range(a.epochs):
        model.train()
        perm = np.random.permutation(len(x))
        tot, n = 0.0, 0
        for i in range(0, len(perm), a.batch):
            idx = perm[i:i + a.batch]
            z, ll = model.normalised(torch.from_numpy(x[idx]), torch.from_numpy(w[idx]))
            losses = []
            for j, s in enumerate(idx):
                # The cost of every (prediction, plan) pair, differentiable; the matching and the
                # loss head's targets from its detached values.
                cost = ((z[j][:, None, :] - tsn[s][None, :, :]) ** 2).mean(2)
                c = cost.detach().numpy()
                r, col = match(c)
                imit = cost[r, col].mean()
                target = torch.from_numpy(np.log(loss_targets(c, r, col) + 1e-3)).float()
                head = ((ll[j] - target) ** 2).mean()
                losses.append(imit + a.loss_weight * head)
            loss = torch.stack(losses).mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
            tot += float(loss) * len(idx)
            n += len(idx)
        sched.step()
        vpair, vfirst = matched_cost(model, vx, vw, vts)
        row = {"epoch": epoch, "train_loss": tot / n, "val_matched_cost": vpair, "val_first_cost": vfirst,
               "seconds": time.time() - t0}
        log.append(row)
        print(json.dumps(row), flush=True)
        if logf:
            logf.write(json.dumps(row) + "\n")
            logf.flush()
        if best is None or vpair < best["val_matched_cost"]:
            best = row
            best_state = {k: v.clone() for k, v in model.state_dict().items()}
    model.load_state_dict(best_state)
    model.eval()
    export(model, size, a.onnx)
    digest = hashlib.sha256(open(a.onnx, "rb").read()).hexdigest()
    card = {
        "format": "mpao.model_card", "version": 1, "model": os.path.basename(a.onnx), "sha256": digest,
        "task": "the paper's pure-learning baseline: view 0 with the marker and the 10 waypoints in the camera frame "
                "-> K joint trajectories (base grid row, column, column height, 10 x 7 joints) and a predicted loss each",
        "inputs": {"image": [1, 4, size, size], "waypoints": [1, 10, 9]},
        "outputs": {"trajectories": [1, a.k, width], "losses": [1, a.k]},
        "training": {
            "data": man.get("dataset"), "labels": man.get("labels"), "views": man.get("views"),
            "val_data": json.load(open(os.path.join(a.val_data or a.data, "manifest.json"))).get("dataset"),
            "trajectories_per_object": man.get("trajectories"), "train_views": len(x),
            "train_objects": len(set(i[0] for i in ids)), "train_plans": int(len(allt)), "val_objects": len(vx),
            "epochs": a.epochs, "batch": a.batch, "lr": a.lr, "loss_weight": a.loss_weight, "seed": a.seed,
            "threads": a.threads, "seconds": round(time.time() - t0, 1), "torch": torch.__version__,
            "matching": "Hungarian (scipy linear_sum_assignment) on the mean squared difference in units of each output's spread",
        },
        "selected_epoch": best["epoch"],
        "metrics": {"val_matched_cost": best["val_matched_cost"], "val_first_cost": best["val_first_cost"]},
        "log": log,
    }
    json.dump(card, open(a.card, "w"), indent=1)
    print(f"-> {a.onnx} ({os.path.getsize(a.onnx) / 1e6:.1f} MB), {a.card}; epoch {best['epoch']}")


def man_views(data):
    return json.load(open(os.path.join(data, "manifest.json")))["views"]


def export(model, size, path):
    image = torch.zeros(1, 4, size, size)
    wp = torch.zeros(1, 10, 9)
    torch.onnx.export(model, (image, wp), path, input_names=["image", "waypoints"],
                      output_names=["trajectories", "losses"], opset_version=18, dynamo=False)


if __name__ == "__main__":
    main()
