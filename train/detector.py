"""Trains mpao's face and handle detector (crates/mpao/src/detect.rs documents the model's output layout)
on `mpao export-detection` data, and exports it to ONNX with its model card.

    python train/detector.py --data DIR --onnx assets/models/detector.onnx --card assets/models/detector.json

A small CenterNet: an encoder to stride 32, a decoder with skips back to stride 4, and one
3 x 3 + 1 x 1 head. Targets per output cell: Gaussian heat maps of face centres (per family) and
of the 6 key points (4 corners in image order, 2 handle ends), the key points' offsets from
each face centre, their sub-cell positions, and whether the face carries the marker. Loss:
CenterNet's focal loss on the heat maps, L1 on the offsets, binary cross-entropy on the marker.
Training augments by mirroring the image left-right (key points re-ordered as the export orders
them). The last epoch's weights are exported; the card records the loss per epoch on a held-out
part of the data (scenes, not views, held out).
"""

import argparse
import hashlib
import json
import math
import os
import time

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

STRIDE = 4
FAMILIES = ["prismatic", "vertical_hinge", "down_hinge", "up_hinge"]
KP = 6
CH_CENTRE, CH_MARKED, CH_REG = 0, 4, 5
CH_KP = CH_REG + 2 * KP
CH_KP_OFF = CH_KP + KP
CHANNELS = CH_KP_OFF + 2 * KP
REG_SCALE = 32.0


def order_quad(q):
    c = q.mean(axis=0)
    ang = np.arctan2(q[:, 1] - c[1], q[:, 0] - c[0])
    return q[np.argsort(ang, kind="stable")]


def order_line(l):
    dx, dy = l[1] - l[0]
    swap = dx < 0 if abs(dx) >= abs(dy) else dy < 0
    return l[::-1] if swap else l


def load(dirs):
    indices, xs, parts, scene_of = [], [], [], []
    for data in dirs:
        index = json.load(open(os.path.join(data, "index.json")))
        indices.append(index)
        for s in index["scenes"]:
            x = np.load(os.path.join(data, s["inputs"]))
            xs.append(x.astype(np.float16))
            key = len(set(scene_of))
            for v in s["views"]:
                parts.append(v["parts"])
                scene_of.append(key)
    return indices, np.concatenate(xs), parts, np.array(scene_of)


def gaussian(heat, cx, cy, sigma):
    """Max-splats a Gaussian (cell units) centred at (cx, cy) into heat (n x n)."""
    n = heat.shape[0]
    r = int(math.ceil(3 * sigma))
    ix, iy = int(math.floor(cx)), int(math.floor(cy))
    x0, x1, y0, y1 = max(0, ix - r), min(n, ix + r + 1), max(0, iy - r), min(n, iy + r + 1)
    if x0 >= x1 or y0 >= y1:
        return
    xs = np.arange(x0, x1)[None, :]
    ys = np.arange(y0, y1)[:, None]
    g = np.exp(-((xs - ix) ** 2 + (ys - iy) ** 2) / (2 * sigma * sigma))
    np.maximum(heat[y0:y1, x0:x1], g, out=heat[y0:y1, x0:x1])


def targets(view_parts, size, flip):
    """Dense targets of one image: heat (10 x n x n), reg (12), kp_off (12), marked (1) and
    their masks."""
    n = size // STRIDE
    heat = np.zeros((len(FAMILIES) + KP, n, n), np.float32)
    reg = np.zeros((2 * KP, n, n), np.float32)
    reg_mask = np.zeros((n, n), np.float32)
    marked = np.zeros((n, n), np.float32)
    off = np.zeros((2 * KP, n, n), np.float32)
    off_mask = np.zeros((KP, n, n), np.float32)
    for p in view_parts:
        face = np.array(p["face"], np.float64)
        handle = np.array(p["handle"], np.float64)
        if flip:
            face[:, 0] = size - face[:, 0]
            handle[:, 0] = size - handle[:, 0]
        face, handle = order_quad(face), order_line(handle)
        kps = np.concatenate([face, handle]) / STRIDE
        c = face.mean(axis=0) / STRIDE
        ix, iy = int(math.floor(c[0])), int(math.floor(c[1]))
        if not (0 <= ix < n and 0 <= iy < n):
            continue
        w = np.linalg.norm(face[1] - face[0]) / STRIDE
        h = np.linalg.norm(face[3] - face[0]) / STRIDE
        gaussian(heat[FAMILIES.index(p["family"])], c[0], c[1], max(0.8, min(w, h) / 6))
        reg[:, iy, ix] = ((kps - [ix + 0.5, iy + 0.5]) * STRIDE / REG_SCALE).reshape(-1)
        reg_mask[iy, ix] = 1
        marked[iy, ix] = p["marked"]
        for k, (kx, ky) in enumerate(kps):
            jx, jy = int(math.floor(kx)), int(math.floor(ky))
            if 0 <= jx < n and 0 <= jy < n:
                gaussian(heat[len(FAMILIES) + k], kx, ky, 1.0)
                off[2 * k:2 * k + 2, jy, jx] = [kx - jx, ky - jy]
                off_mask[k, jy, jx] = 1
    return heat, reg, reg_mask, marked, off, off_mask


def block(cin, cout, stride=1):
    return nn.Sequential(nn.Conv2d(cin, cout, 3, stride, 1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


class Net(nn.Module):
    def __init__(self, w=(24, 32, 64, 96, 128), head=32):
        super().__init__()
        self.s2 = block(4, w[0], 2)
        self.s4 = nn.Sequential(block(w[0], w[1], 2), block(w[1], w[1]))
        self.s8 = nn.Sequential(block(w[1], w[2], 2), block(w[2], w[2]))
        self.s16 = nn.Sequential(block(w[2], w[3], 2), block(w[3], w[3]))
        self.s32 = nn.Sequential(block(w[3], w[4], 2), block(w[4], w[4]))
        self.l16, self.l8, self.l4 = nn.Conv2d(w[3], w[4], 1), nn.Conv2d(w[2], w[3], 1), nn.Conv2d(w[1], head, 1)
        self.d16, self.d8 = block(w[4], w[3]), block(w[3], head)
        self.d4 = nn.Sequential(block(head, head), nn.Conv2d(head, CHANNELS, 1))
        self.d4[-1].bias.data[:] = 0
        # Heat maps start near their (rare) positives' prior, as CenterNet does.
        self.d4[-1].bias.data[CH_CENTRE:CH_CENTRE + 4] = -4.0
        self.d4[-1].bias.data[CH_KP:CH_KP + KP] = -4.0

    def forward(self, x):
        up = lambda t: F.interpolate(t, scale_factor=2.0, mode="nearest")
        f4 = self.s4(self.s2(x))
        f8 = self.s8(f4)
        f16 = self.s16(f8)
        f32 = self.s32(f16)
        y = self.d16(up(f32) + self.l16(f16))
        y = self.d8(up(y) + self.l8(f8))
        return self.d4(up(y) + self.l4(f4))


def focal(logits, heat):
    p = torch.sigmoid(logits).clamp(1e-4, 1 - 1e-4)
    pos = heat.eq(1).float()
    neg = 1 - pos
    pos_loss = torch.log(p) * (1 - p) ** 2 * pos
    neg_loss = torch.log(1 - p) * p ** 2 * (1 - heat) ** 4 * neg
    npos = pos.sum().clamp(min=1)
    return -(pos_loss.sum() + neg_loss.sum()) / npos


def loss_of(out, t):
    heat, reg, reg_mask, marked, off, off_mask = t
    l_heat = focal(torch.cat([out[:, CH_CENTRE:CH_CENTRE + 4], out[:, CH_KP:CH_KP + KP]], 1), heat)
    m = reg_mask.unsqueeze(1)
    nm = m.sum().clamp(min=1)
    l_reg = (F.l1_loss(out[:, CH_REG:CH_REG + 2 * KP], reg, reduction="none") * m).sum() / nm / (2 * KP)
    l_mark = (F.binary_cross_entropy_with_logits(out[:, CH_MARKED], marked, reduction="none") * reg_mask).sum() / nm
    om = off_mask.repeat_interleave(2, dim=1)
    l_off = (F.l1_loss(out[:, CH_KP_OFF:CH_KP_OFF + 2 * KP], off, reduction="none") * om).sum() / om.sum().clamp(min=1)
    return l_heat + 10 * l_reg + l_mark + l_off, [l_heat.item(), l_reg.item(), l_mark.item(), l_off.item()]


def batch(x, parts, idx, size, rng, augment):
    flips = rng.random(len(idx)) < 0.5 if augment else np.zeros(len(idx), bool)
    xb = torch.from_numpy(x[idx].astype(np.float32))
    for i, f in enumerate(flips):
        if f:
            xb[i] = torch.flip(xb[i], dims=[2])
    ts = [targets(parts[j], size, f) for j, f in zip(idx, flips)]
    return xb, [torch.from_numpy(np.stack(z)) for z in zip(*ts)]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--data", required=True, action="append", help="mpao export-detection folder (repeatable)")
    p.add_argument("--onnx", required=True)
    p.add_argument("--card", required=True)
    p.add_argument("--epochs", type=int, default=12)
    p.add_argument("--batch", type=int, default=16)
    p.add_argument("--lr", type=float, default=2e-3)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--holdout", type=float, default=0.1, help="share of the scenes held out")
    p.add_argument("--oversample", action="append", default=[], metavar="FAMILY=K",
                   help="views whose marked part is of FAMILY are seen K times per epoch (rare families: lids)")
    p.add_argument("--log")
    a = p.parse_args()
    torch.manual_seed(a.seed)
    torch.set_num_threads(a.threads)
    rng = np.random.default_rng(a.seed)
    indices, x, parts, scene_of = load(a.data)
    size = x.shape[-1]
    scenes = np.unique(scene_of)
    held = set(rng.choice(scenes, max(1, int(len(scenes) * a.holdout)), replace=False).tolist())
    val = np.array([i for i in range(len(x)) if scene_of[i] in held])
    train = np.array([i for i in range(len(x)) if scene_of[i] not in held])
    repeat = {f: int(k) for f, k in (o.split("=") for o in a.oversample)}
    marked_family = [next((q["family"] for q in v if q["marked"]), None) for v in parts]
    train = np.concatenate([np.repeat(i, repeat.get(marked_family[i], 1)) for i in train])
    print(f"{len(train)} training views (with repeats {repeat}), {len(val)} held out ({len(held)} scenes), {size} px")
    model = Net()
    params = sum(q.numel() for q in model.parameters())
    opt = torch.optim.AdamW(model.parameters(), lr=a.lr, weight_decay=1e-4)
    steps = a.epochs * math.ceil(len(train) / a.batch)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=a.lr, total_steps=steps, pct_start=0.1)
    history = []
    log = open(a.log, "w") if a.log else None
    t0 = time.time()
    for epoch in range(a.epochs):
        model.train()
        perm = rng.permutation(train)
        tot, nb = np.zeros(4), 0
        for b in range(0, len(perm), a.batch):
            xb, tb = batch(x, parts, perm[b:b + a.batch], size, rng, True)
            loss, parts_l = loss_of(model(xb), tb)
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
            tot += parts_l
            nb += 1
        model.eval()
        vt, vn = np.zeros(4), 0
        with torch.no_grad():
            for b in range(0, len(val), 32):
                xb, tb = batch(x, parts, val[b:b + 32], size, rng, False)
                vt += loss_of(model(xb), tb)[1]
                vn += 1
        row = {"epoch": epoch + 1, "train": (tot / nb).round(4).tolist(), "val": (vt / max(vn, 1)).round(4).tolist(),
               "seconds": round(time.time() - t0, 1)}
        history.append(row)
        print(json.dumps(row), flush=True)
        if log:
            log.write(json.dumps(row) + "\n")
            log.flush()
    model.eval()
    dummy = torch.zeros(1, 4, size, size)
    os.makedirs(os.path.dirname(os.path.abspath(a.onnx)), exist_ok=True)
    torch.onnx.export(model, (dummy,), a.onnx, input_names=["image"], output_names=["maps"], opset_version=18,
                      dynamo=True, external_data=False)
    blob = open(a.onnx, "rb").read()
    n = size // STRIDE
    card = {
        "format": "mpao.model_card", "version": 1,
        "model": os.path.basename(a.onnx), "sha256": hashlib.sha256(blob).hexdigest(), "bytes": len(blob),
        "input": {"name": "image", "shape": [1, 4, size, size], "dtype": "float32", "channels": ["r", "g", "b", "depth"],
                  "normalisation": "rgb / 255; depth_m / 5 clipped to [0, 1], 0 = no surface",
                  "view": f"a view with the paper's red marker on one handle, its centred square fitted to {size} px"},
        "output": {"name": "maps", "shape": [1, CHANNELS, n, n], "stride": STRIDE,
                   "meaning": "per cell: 4 face-centre logits (prismatic, vertical_hinge, down_hinge, up_hinge), 1 marked logit, "
                              f"12 key-point offsets from the cell centre (input px / {REG_SCALE:g}), 6 key-point logits, "
                              "12 key-point sub-cell positions; key points: face corners in image order, handle ends (crates/mpao/src/detect.rs)"},
        "architecture": f"CenterNet-style: conv encoder to stride 32 (widths 24-128), nearest-upsampling decoder with skips to stride 4, 3x3+1x1 head; {params} parameters",
        "training": {
            "data": {"exports": [{"dataset": i.get("dataset"), "split": i.get("split"), "views_per_object": i.get("views_per_object"),
                                  "render_px": i.get("render")} for i in indices],
                     "views": int(len(x)), "training_views": int(len(train)),
                     "held_out_views": int(len(val)), "held_out_scenes": len(held)},
            "loss": "focal (heat maps) + 10 L1 (offsets from centre) + BCE (marked) + L1 (sub-cell); train/val columns in that order",
            "augmentation": "left-right mirror (p = 0.5)",
            "oversampling": {f: k for f, k in repeat.items()},
            "optimiser": f"AdamW lr {a.lr} one-cycle, weight decay 1e-4, batch {a.batch}, {a.epochs} epochs",
            "torch": torch.__version__, "seed": a.seed, "threads": a.threads, "seconds": round(time.time() - t0, 1),
            "history": history,
        },
    }
    json.dump(card, open(a.card, "w"), indent=1)
    print(f"wrote {a.onnx} ({len(blob) / 1e6:.1f} MB) and {a.card}")


if __name__ == "__main__":
    main()
