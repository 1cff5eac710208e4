#!/usr/bin/env bash
# Reproduces the shipped learned scorer (assets/models/scorer.onnx + scorer.json) from scratch:
# dataset, labels, training tensors, training, and the check of the written model. On the 2-core
# dev machine: labels 93 min, export 1 min, training 26 min (2026-12-17). WORK (default ./work-train)
# holds the data (~4 GB). The evaluations docs/learned.md reports: train/evaluate.sh WORK.
#   train/reproduce.sh [WORK]
set -euo pipefail
cd "$(dirname "$0")/.."
WORK=${1:-work-train}
MPAO=target/release/mpao
cargo build --release --bin mpao
[ -d "$WORK/venv" ] || { python3 -m venv "$WORK/venv" && "$WORK/venv/bin/pip" install -r train/requirements.txt; }
# 186 scenes, 3035 objects; `varied` draws sizes, heights, handles, clutter and colours per scene.
$MPAO generate --out "$WORK/ds" --scenes 186 --seed 2027 --variety varied
$MPAO label --dataset "$WORK/ds" --out "$WORK/labels" --threads 2
$MPAO export-training --dataset "$WORK/ds" --labels "$WORK/labels" --split all --views 4 --size 128 --out "$WORK/tensors"
"$WORK/venv/bin/python" train/train.py --data "$WORK/tensors" --onnx assets/models/scorer.onnx \
  --card assets/models/scorer.json --log "$WORK/scorer.log.jsonl" --epochs 16 --threads 2 --seed 0
# The exported model as mpao runs it (tract, through the Python module) against onnxruntime on
# the held-out split.
"$WORK/venv/bin/pip" install . onnxruntime==1.23.2
"$WORK/venv/bin/python" train/check_scorer.py --data "$WORK/tensors" --onnx assets/models/scorer.onnx \
  --split test --out "$WORK/check_scorer.json"
