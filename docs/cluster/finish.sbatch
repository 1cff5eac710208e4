#!/usr/bin/env bash
# After the label array (docs/cluster.md): check every object has labels, build the prior on
# the training split and evaluate the scorers on the test split.
#SBATCH --job-name=mpao-finish
#SBATCH --cpus-per-task=8
#SBATCH --mem=8G
#SBATCH --time=02:00:00
#SBATCH --output=mpao-finish-%j.out
set -euo pipefail
MPAO=${MPAO:-mpao}
DATASET=${DATASET:?set DATASET to the dataset folder}
LABELS=${LABELS:?set LABELS to the labels folder}
SPLIT=${SPLIT:-all}
PRIOR_SPLIT=${PRIOR_SPLIT:-train}
EVAL_SPLIT=${EVAL_SPLIT:-test}
EVAL=${EVAL:-$LABELS/eval}
SCORERS=${SCORERS:-random prior ik-init}

"$MPAO" merge "$LABELS" --dataset "$DATASET" --split "$SPLIT"
"$MPAO" prior --labels "$LABELS" --dataset "$DATASET" --split "$PRIOR_SPLIT" --out "$LABELS/prior.json"
args=()
for s in $SCORERS; do
  if [[ $s == prior ]]; then s="prior:$LABELS/prior.json"; fi
  args+=(--scorer "$s")
done
"$MPAO" eval --dataset "$DATASET" --split "$EVAL_SPLIT" --labels "$LABELS" "${args[@]}" --out "$EVAL"
