#!/usr/bin/env bash
# Reproduces the imitation baseline's shipped model (assets/models/imitation.onnx + imitation.json)
# and its evaluation (docs/paper.md, "The paper's baselines"), at ArtObjSim's scale: >= 3758
# training objects. On the 2-core dev machine (2026-12-25): labels ~12 min, export ~5 min,
# training ~35 min, each evaluation ~6 min. WORK (default ./work-imitation) holds the data
# (~2 GB); PY picks a Python that has train/requirements.txt (default: a venv made in WORK), MPAO
# a built binary (default: this checkout's, built first).
#   train/reproduce_imitation.sh [WORK]
set -euo pipefail
cd "$(dirname "$0")/.."
WORK=${1:-work-imitation}
source train/tools.sh
# Training data: the first 240 scenes (all train split: a 360-scene dataset's train split is its
# first 241) of `generate --scenes 360 --seed 2027`, 3819 objects; its first 22 scenes are the
# 336-object set the model was first trained on. Val: the val split of the evaluation dataset
# (seed 11, other scenes than its test split).
stage generate
$MPAO generate --out "$WORK/t27" --scenes 360 --seed 2027
$PY -c "
import json, sys
m = json.load(open(sys.argv[1])); m['scenes'] = m['scenes'][:240]
n = sum(len(s['objects']) for s in m['scenes'])
assert n >= 3758 and all(s['split'] == 'train' for s in m['scenes']), (n, 'objects')
json.dump(m, open(sys.argv[2], 'w'), indent=1)
print(n, 'training objects')" "$WORK/t27/dataset.json" "$WORK/t27/dataset.labelled.json"
stage label
$MPAO label --dataset "$WORK/t27/dataset.labelled.json" --out "$WORK/t27/labels" --threads 2
stage export
$MPAO export-training --dataset "$WORK/t27/dataset.labelled.json" --labels "$WORK/t27/labels" --split train \
  --views 2 --size 64 --trajectories 64 --out "$WORK/x27"
$MPAO generate --out "$WORK/g11" --scenes 24 --seed 11
$MPAO label --dataset "$WORK/g11" --split val --out "$WORK/g11/labels" --threads 2
$MPAO export-training --dataset "$WORK/g11" --labels "$WORK/g11/labels" --split val --views 1 --size 64 \
  --trajectories 64 --out "$WORK/x11val"
stage train
$PY train/imitation.py --data "$WORK/x27" --val-data "$WORK/x11val" --onnx assets/models/imitation.onnx \
  --card assets/models/imitation.json --log "$WORK/imitation.log.jsonl" --epochs 16 --threads 2 --seed 0
# The evaluation on the test split, at the method's tolerances and at the paper's looser 0.10.
stage eval
$MPAO label --dataset "$WORK/g11" --split test --out "$WORK/g11/labels" --threads 2
$MPAO eval --dataset "$WORK/g11" --split test --labels "$WORK/g11/labels" --scorer imitation:assets/models/imitation.onnx --scorer random \
  --out "$WORK/eval_imitation"
LOOSE=(--path-tol-m 0.1 --path-tol-rad 0.1 --goal-tol-m 0.1 --goal-tol-rad 0.1)
$MPAO label --dataset "$WORK/g11" --split test --out "$WORK/g11/labels_0.1" --threads 2 "${LOOSE[@]}"
$MPAO eval --dataset "$WORK/g11" --split test --labels "$WORK/g11/labels_0.1" --scorer imitation:assets/models/imitation.onnx --scorer random \
  "${LOOSE[@]}" --out "$WORK/eval_imitation_0.1"
stage done
