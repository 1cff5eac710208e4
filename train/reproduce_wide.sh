#!/usr/bin/env bash
# The learned scorer trained on wide scenes with real objects (docs/learned.md, "Trained on wide
# scenes and real objects"; measured, not shipped): dataset, labels, tensors, training, and its
# held-out evaluations beside the shipped model and this data's prior. REAL names a folder holding
# SAPIEN's PartNet-Mobility objects 40147 and 41083 (`fetch` haosulab/SAPIEN,
# manualtest/partnet-mobility-dataset/), placed under the kitchens' counters for training; APT,
# if given, an `import-urdf` dataset of the IAI apartment (held out: evaluated, never trained on).
# On the 2-core dev machine (2026-12-25): labels 24 min, export 4 min, training 47 min (epochs
# 100-340 s, slowed by builds beside it), evaluations ~5 min. WORK (default ./work-wide) holds
# the data (~5 GB); PY a Python with train/requirements.txt (default: a venv made in WORK), MPAO
# a built binary (default: this checkout's, built first). The model: WORK/model/scorer.onnx.
#   REAL=DIR [APT=DIR] train/reproduce_wide.sh [WORK]
set -euo pipefail
cd "$(dirname "$0")/.."
WORK=${1:-work-wide}
: "${REAL:?REAL=DIR: a folder holding the PartNet-Mobility objects 40147 and 41083}"
source train/tools.sh
mkdir -p "$WORK/model"
# 240 scenes, 3711 objects (480 of them SAPIEN's doors and drawers); `wide` draws sizes, heights,
# handles (bars, knobs, grooves, none), fronts (flush, framed, one colour), clutter and colours.
stage generate
$MPAO generate --out "$WORK/ds" --scenes 240 --seed 3033 --variety wide --objects "$REAL/40147" "$REAL/41083"
stage label
$MPAO label --dataset "$WORK/ds" --out "$WORK/labels" --threads 2
$MPAO prior --dataset "$WORK/ds" --labels "$WORK/labels" --out "$WORK/prior.json"
stage export
$MPAO export-training --dataset "$WORK/ds" --labels "$WORK/labels" --split all --views 4 --size 128 --out "$WORK/tensors"
stage train
$PY train/train.py --data "$WORK/tensors" --onnx "$WORK/model/scorer.onnx" --card "$WORK/model/scorer.json" \
  --log "$WORK/model/scorer.log.jsonl" --epochs 14 --threads 2 --seed 0 --desaturate 0.3 --max-minutes 120
# Held out: fresh seeds of the wide and varied styles (test splits), their views shifted, and the
# apartment. `onnx` alone is the shipped model.
stage eval
sets=(f71 f72)
$MPAO generate --out "$WORK/f71" --scenes 24 --seed 7171 --variety wide
$MPAO generate --out "$WORK/f72" --scenes 24 --seed 7272 --variety varied
for d in "${sets[@]}"; do
  $MPAO label --dataset "$WORK/$d" --split test --out "$WORK/$d/labels" --threads 2
  $MPAO eval --dataset "$WORK/$d" --labels "$WORK/$d/labels" --scorer random --scorer "prior:$WORK/prior.json" \
    --scorer "onnx:$WORK/model/scorer.onnx" --scorer-views 0,1,2,3 --out "$WORK/eval-$d"
  $MPAO eval --dataset "$WORK/$d" --labels "$WORK/$d/labels" --scorer onnx --scorer-views 0,1,2,3 --out "$WORK/eval-$d-shipped"
  for sh in 15,0.3 -15,-0.3 15,-0.3 -15,0.3; do
    for m in "onnx:$WORK/model/scorer.onnx" onnx; do
      $MPAO eval --dataset "$WORK/$d" --labels "$WORK/$d/labels" --scorer "$m" --view-shift="$sh" \
        --out "$WORK/eval-$d-shift$sh-${m##*/}"
    done
  done
done
if [ -n "${APT:-}" ]; then
  $MPAO label --dataset "$APT" --split all --out "$WORK/apt-labels" --threads 2
  $MPAO eval --dataset "$APT" --split all --labels "$WORK/apt-labels" --scorer random --scorer "prior:$WORK/prior.json" \
    --scorer "onnx:$WORK/model/scorer.onnx" --scorer-views 0,1,2,3 --out "$WORK/eval-apt"
  $MPAO eval --dataset "$APT" --split all --labels "$WORK/apt-labels" --scorer onnx --out "$WORK/eval-apt-shipped"
fi
stage done
