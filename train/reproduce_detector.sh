#!/usr/bin/env bash
# Reproduces the shipped face and handle detector (assets/models/detector.onnx + detector.json)
# from scratch: two generated datasets (train splits only; no real object; WIDE=1 adds a third, of
# `--variety wide` scenes: an experiment, not the shipped model, docs/partial.md), their rendered views
# with the true faces and handles, training, and the evaluation docs/partial.md reports (lift-eval
# --detector on test splits the detector never saw, and on real objects: SAPIEN's two
# PartNet-Mobility objects in generated kitchens and the IAI apartment, with REAL=DIR holding
# `40147`, `41083` and `iai_maps/`). WORK (default ./work-detector) holds the data (~4 GB; WIDE=1 ~6).
#   train/reproduce_detector.sh [WORK]
set -euo pipefail
cd "$(dirname "$0")/.."
WORK=${1:-work-detector}
source train/tools.sh
# Varied scenes (sizes, heights, handles, clutter, colours drawn per scene), default ones, and with
# WIDE=1 wide ones (grooves, no handles, thin bars, shaker and one-colour fronts, a wider palette).
$MPAO generate --out "$WORK/varied" --scenes 96 --seed 2027 --variety varied
$MPAO generate --out "$WORK/plain" --scenes 48 --seed 4242
SETS=(varied plain)
if [ -n "${WIDE:-}" ]; then
  $MPAO generate --out "$WORK/wide" --scenes 72 --seed 6161 --variety wide
  SETS+=(wide)
fi
DATA=()
for d in "${SETS[@]}"; do
  $MPAO export-detection --dataset "$WORK/$d" --split train --views 2 --size 256 --render 512 --out "$WORK/det-$d"
  DATA+=(--data "$WORK/det-$d")
done
"$PY" train/detector.py "${DATA[@]}" \
  --onnx assets/models/detector.onnx --card assets/models/detector.json --log "$WORK/detector.log.jsonl" \
  --epochs 8 --threads 2 --seed 0 --oversample up_hinge=6 --oversample down_hinge=2
[ "$MPAO" != "$PWD/target/release/mpao" ] || cargo build --release --bin mpao   # embeds the new model
# Test splits never seen in training: the varied dataset's own, and two other seeds'.
for s in 31 58; do
  [ -d "$WORK/test$s" ] || $MPAO generate --out "$WORK/test$s" --scenes 24 --seed $s
  $MPAO lift-eval --dataset "$WORK/test$s" --detector onnx:assets/models/detector.onnx --decode --out "$WORK/lift_eval_detector_$s.json"
done
$MPAO lift-eval --dataset "$WORK/varied" --detector onnx:assets/models/detector.onnx --decode --out "$WORK/lift_eval_detector_varied.json"
# Real objects no model was trained on.
if [ -n "${REAL:-}" ]; then
  $MPAO generate --out "$WORK/real" --scenes 6 --seed 5151 --objects "$REAL/40147" "$REAL/41083"
  "$PY" -c "
import json, os, sys
m = json.load(open(sys.argv[1]))
for s in m['scenes']:
    real = {r['object'] for r in s.get('real', [])}
    s['objects'] = [o for o in s['objects'] if os.path.basename(o)[:-5] in real]
    s['split'] = 'test'
m['scenes'] = [s for s in m['scenes'] if s['objects']]
json.dump(m, open(sys.argv[2], 'w'), indent=1)" "$WORK/real/dataset.json" "$WORK/real/real_only.json"
  $MPAO lift-eval --dataset "$WORK/real/real_only.json" --detector onnx:assets/models/detector.onnx --out "$WORK/lift_eval_detector_sapien.json"
  $MPAO import-urdf "$REAL/iai_maps/iai_apartment/urdf/apartment.urdf" --package-path "$REAL/iai_maps" --out "$WORK/apartment"
  $MPAO lift-eval --dataset "$WORK/apartment" --split all --detector onnx:assets/models/detector.onnx --out "$WORK/lift_eval_detector_apartment.json"
fi
