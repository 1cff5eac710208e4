#!/usr/bin/env bash
# Reproduces the imitation baseline's shipped model (assets/models/imitation.onnx + imitation.json)
# and its evaluation (docs/paper.md, "The paper's baselines"). On the 2-core dev machine: labels ~25 min,
# export ~2 min, training ~7 min, each evaluation ~6 min. WORK (default ./work-imitation) holds
# the data (~1 GB).
#   train/reproduce_imitation.sh [WORK]
set -euo pipefail
cd "$(dirname "$0")/.."
WORK=${1:-work-imitation}
MPAO=$PWD/target/release/mpao
cargo build --release --bin mpao
[ -d "$WORK/venv" ] || { python3 -m venv "$WORK/venv" && "$WORK/venv/bin/pip" install -r train/requirements.txt; }
PY=$WORK/venv/bin/python
# Training data: the first 22 scenes (all train split) of a 60-scene dataset; val: the val split
# of the evaluation dataset (other scenes than its test split).
$MPAO generate --out "$WORK/t27" --scenes 60 --seed 2027
$PY -c "import json,sys; m=json.load(open(sys.argv[1])); m['scenes']=m['scenes'][:22]; json.dump(m, open(sys.argv[2],'w'), indent=1)" \
  "$WORK/t27/dataset.json" "$WORK/t27/dataset.labelled.json"
$MPAO label --dataset "$WORK/t27/dataset.labelled.json" --out "$WORK/t27/labels" --threads 2
$MPAO export-training --dataset "$WORK/t27/dataset.labelled.json" --labels "$WORK/t27/labels" --split train \
  --views 3 --size 64 --trajectories 64 --out "$WORK/x27"
$MPAO generate --out "$WORK/g11" --scenes 24 --seed 11
$MPAO label --dataset "$WORK/g11" --split val --out "$WORK/g11/labels" --threads 2
$MPAO export-training --dataset "$WORK/g11" --labels "$WORK/g11/labels" --split val --views 1 --size 64 \
  --trajectories 64 --out "$WORK/x11val"
$PY train/imitation.py --data "$WORK/x27" --val-data "$WORK/x11val" --onnx assets/models/imitation.onnx \
  --card assets/models/imitation.json --log "$WORK/imitation.log.jsonl" --epochs 40 --threads 2 --seed 0
# The evaluation on the test split, at the method's tolerances and at the paper's looser 0.10.
$MPAO label --dataset "$WORK/g11" --split test --out "$WORK/g11/labels" --threads 2
$MPAO eval --dataset "$WORK/g11" --split test --labels "$WORK/g11/labels" --scorer imitation --scorer random \
  --out "$WORK/eval_imitation"
LOOSE=(--path-tol-m 0.1 --path-tol-rad 0.1 --goal-tol-m 0.1 --goal-tol-rad 0.1)
$MPAO label --dataset "$WORK/g11" --split test --out "$WORK/g11/labels_0.1" --threads 2 "${LOOSE[@]}"
$MPAO eval --dataset "$WORK/g11" --split test --labels "$WORK/g11/labels_0.1" --scorer imitation --scorer random \
  "${LOOSE[@]}" --out "$WORK/eval_imitation_0.1"
