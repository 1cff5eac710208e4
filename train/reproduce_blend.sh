#!/usr/bin/env bash
# `--scorer blend` (docs/learned.md, "Anchored to the prior"): the shipped model's training prior
# (assets/models/scorer.prior.json), the weight W chosen on a tuning set, and the held-out
# evaluations. REAL names a folder holding SAPIEN's PartNet-Mobility objects 40147 and 41083
# (`fetch` haosulab/SAPIEN, manualtest/partnet-mobility-dataset/), placed in the tuning kitchens;
# APT, if given, an `import-urdf` dataset of the IAI apartment (held out: evaluated, never tuned
# on). On the 2-core dev machine (2026-12-25, beside builds): prior 12 min, tuning set and sweep
# 8 min, evaluations 1 min; every figure came out as in docs/learned.md. WORK (default
# ./work-blend) holds the data (~0.5 GB); MPAO a built binary (default: this checkout's, built
# first); Python 3 (standard library) runs the sweep.
#   REAL=DIR [APT=DIR] [PAIRS=1] train/reproduce_blend.sh [WORK]
set -euo pipefail
cd "$(dirname "$0")/.."
WORK=${1:-work-blend}
: "${REAL:?REAL=DIR: a folder holding the PartNet-Mobility objects 40147 and 41083}"
PY=${PY:-python3}
source train/tools.sh
# The prior of the split the shipped model was trained on (train/reproduce.sh's dataset): its
# rates must equal the shipped file's.
stage prior
$MPAO generate --out "$WORK/ds" --scenes 186 --seed 2027 --variety varied
$MPAO label --dataset "$WORK/ds" --split train --out "$WORK/labels" --threads 2
$MPAO prior --dataset "$WORK/ds" --labels "$WORK/labels" --out "$WORK/prior.json"
$PY - "$WORK/prior.json" assets/models/scorer.prior.json <<'EOF'
import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:])
same = all(a[k] == b[k] for k in ("grid", "arm_configs", "types"))
print("the prior equals assets/models/scorer.prior.json" if same else "the prior DIFFERS from the shipped one")
sys.exit(0 if same else 1)
EOF
# The tuning set: wide kitchens with SAPIEN's objects, every split; W is chosen here and nowhere
# else.
stage tune
$MPAO generate --out "$WORK/tune" --scenes 40 --seed 4041 --variety wide --objects "$REAL/40147" "$REAL/41083"
$MPAO label --dataset "$WORK/tune" --split all --out "$WORK/tune/labels" --threads 2
$PY train/fit_blend.py --mpao "$MPAO" --dataset "$WORK/tune" --split all --labels "$WORK/tune/labels" \
  --prior "$WORK/prior.json" --out "$WORK/fit"
W=$($PY -c 'import json, sys; print(json.load(open(sys.argv[1]))["weight"])' "$WORK/fit/fit.json")
# Held out: fresh seeds (test splits) from views 0-3 and shifted, and the apartment.
stage eval
B="blend:$WORK/prior.json,$W"
for d in "f71 7171 wide" "f72 7272 varied"; do
  set -- $d
  $MPAO generate --out "$WORK/$1" --scenes 24 --seed "$2" --variety "$3"
  $MPAO label --dataset "$WORK/$1" --split test --out "$WORK/$1/labels" --threads 2
  $MPAO eval --dataset "$WORK/$1" --labels "$WORK/$1/labels" --scorer random --scorer "prior:$WORK/prior.json" \
    --scorer onnx --scorer "$B" --scorer-views 0,1,2,3 --out "$WORK/eval-$1"
  for sh in 15,0.3 -15,-0.3 15,-0.3 -15,0.3; do
    $MPAO eval --dataset "$WORK/$1" --labels "$WORK/$1/labels" --scorer onnx --scorer "$B" --view-shift="$sh" \
      --out "$WORK/eval-$1-shift$sh"
  done
done
if [ -n "${APT:-}" ]; then
  $MPAO label --dataset "$APT" --split all --out "$WORK/apt-labels" --threads 2
  $MPAO eval --dataset "$APT" --split all --labels "$WORK/apt-labels" --scorer random --scorer "prior:$WORK/prior.json" \
    --scorer onnx --scorer "$B" --scorer-views 0,1,2,3 --out "$WORK/eval-apt"
fi
# PAIRS=1: the blend on (candidate, grasp) pairs (docs/grasps.md, "The learned model on pairs"):
# a prior of 3 grasps from the same training split (22 min), seed 7272 and the apartment.
if [ -n "${PAIRS:-}" ]; then
  stage pairs
  $MPAO label --dataset "$WORK/ds" --split train --grasps 3 --out "$WORK/labels3" --threads 2
  $MPAO prior --dataset "$WORK/ds" --labels "$WORK/labels3" --out "$WORK/prior3.json"
  sets=("$WORK/f72 test")
  [ -n "${APT:-}" ] && sets+=("$APT all")
  for d in "${sets[@]}"; do
    set -- $d
    n=$(basename "$1")
    $MPAO label --dataset "$1" --split "$2" --grasps 3 --out "$WORK/$n-labels3" --threads 2
    $MPAO eval --dataset "$1" --split "$2" --labels "$WORK/$n-labels3" --grasps 3 --scorer "prior:$WORK/prior3.json" \
      --scorer "blend:$WORK/prior3.json,$W" --scorer onnx --out "$WORK/eval3-$n-pairs"
    $MPAO eval --dataset "$1" --split "$2" --labels "$WORK/$n-labels3" --grasps 3 --scorer "prior:$WORK/prior.json" \
      --scorer "$B" --out "$WORK/eval3-$n-rule"
  done
fi
stage done
