#!/usr/bin/env bash
# Reproduces the shipped face and handle detector (assets/models/detector.onnx + detector.json)
# from scratch: two generated datasets (train splits only), their rendered views with the true
# faces and handles, training, and the evaluation docs/partial.md reports (lift-eval --detector on test
# splits the detector never saw). WORK (default ./work-detector) holds the data (~4 GB).
#   train/reproduce_detector.sh [WORK]
set -euo pipefail
cd "$(dirname "$0")/.."
WORK=${1:-work-detector}
MPAO=target/release/mpao
cargo build --release --bin mpao
[ -d "$WORK/venv" ] || { python3 -m venv "$WORK/venv" && "$WORK/venv/bin/pip" install -r train/requirements.txt; }
# Varied scenes (sizes, heights, handles, clutter, colours drawn per scene) and default ones.
$MPAO generate --out "$WORK/varied" --scenes 96 --seed 2027 --variety varied
$MPAO generate --out "$WORK/plain" --scenes 48 --seed 4242
$MPAO export-detection --dataset "$WORK/varied" --split train --views 2 --size 256 --render 512 --out "$WORK/det-varied"
$MPAO export-detection --dataset "$WORK/plain" --split train --views 2 --size 256 --render 512 --out "$WORK/det-plain"
"$WORK/venv/bin/python" train/detector.py --data "$WORK/det-varied" --data "$WORK/det-plain" \
  --onnx assets/models/detector.onnx --card assets/models/detector.json --log "$WORK/detector.log.jsonl" \
  --epochs 8 --threads 2 --seed 0 --oversample up_hinge=6 --oversample down_hinge=2
cargo build --release --bin mpao   # embeds the new model
# Test splits never seen in training: the varied dataset's own, and two other seeds'.
for s in 31 58; do
  [ -d "$WORK/test$s" ] || $MPAO generate --out "$WORK/test$s" --scenes 24 --seed $s
  $MPAO lift-eval --dataset "$WORK/test$s" --detector onnx --decode --out "$WORK/lift_eval_detector_$s.json"
done
$MPAO lift-eval --dataset "$WORK/varied" --detector onnx --decode --out "$WORK/lift_eval_detector_varied.json"
