#!/usr/bin/env bash
# The learned scorer's evaluations in docs/learned.md, each an `mpao eval` folder
# under WORK (eval.json, tables, curves): the shipped model (or MODEL) beside random, the prior
# (from the training dataset's train split) and ik-init, from views 0-3:
#   WORK/eval-test     the held-out test split of the training dataset (train/reproduce.sh)
#   WORK/eval-shifted  the test split of `generate --scenes 24 --seed 91 --variety shifted`:
#                      counters, wall cabinets, seats and clutter outside the training ranges
#   WORK/eval-classic  the test split of `generate --scenes 24 --seed 31` (the classic style)
# On the 2-core dev machine 5 min with the labels there (2026-12-17), plus ~2 min per test split to label.
#   train/evaluate.sh [WORK] [MODEL]
set -euo pipefail
cd "$(dirname "$0")/.."
WORK=${1:-work-train}
ONNX=onnx${2:+:$2}
MPAO=target/release/mpao
cargo build --release --bin mpao
[ -f "$WORK/prior.json" ] || $MPAO prior --dataset "$WORK/ds" --labels "$WORK/labels" --split train --out "$WORK/prior.json"
evaluate() { # dataset labels out
  $MPAO eval --dataset "$1" --labels "$2" --split test --scorer random --scorer "prior:$WORK/prior.json" \
    --scorer ik-init --scorer "$ONNX" --scorer-views 0,1,2,3 --out "$3"
}
evaluate "$WORK/ds" "$WORK/labels" "$WORK/eval-test"
for name in shifted classic; do
  if [ $name = shifted ]; then args=(--seed 91 --variety shifted); else args=(--seed 31); fi
  [ -f "$WORK/$name/dataset.json" ] || $MPAO generate --out "$WORK/$name" --scenes 24 "${args[@]}"
  $MPAO label --dataset "$WORK/$name" --split test --out "$WORK/$name-labels" --threads 2
  evaluate "$WORK/$name" "$WORK/$name-labels" "$WORK/eval-$name"
done
