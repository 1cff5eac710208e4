#!/usr/bin/env bash
# Labels one shard of a dataset split per Slurm array task (docs/cluster.md).
#   jid=$(sbatch --parsable --array=0-31 docs/cluster/label.sbatch)
#   sbatch --dependency=afterok:$jid docs/cluster/finish.sbatch
# Without Slurm (no SLURM_ARRAY_TASK_ID) it runs the same shards one after another, which is
# what the test (tests/it/cluster.rs) does.
#SBATCH --job-name=mpao-label
#SBATCH --cpus-per-task=8
#SBATCH --mem=8G
#SBATCH --time=04:00:00
#SBATCH --output=mpao-label-%A_%a.out
set -euo pipefail
MPAO=${MPAO:-mpao}
DATASET=${DATASET:?set DATASET to the dataset folder}
LABELS=${LABELS:?set LABELS to the labels folder}
SPLIT=${SPLIT:-all}
# One shard per array task: the array's size, unless SHARDS says otherwise.
SHARDS=${SHARDS:-${SLURM_ARRAY_TASK_COUNT:-1}}
THREADS=${SLURM_CPUS_PER_TASK:-2}
EXTRA=${MPAO_LABEL_ARGS:-}

label_shard() {
  # --shard is 1-based; array task ids are 0-based. Finished objects are skipped, so a
  # requeued task resumes.
  # shellcheck disable=SC2086
  "$MPAO" label --dataset "$DATASET" --split "$SPLIT" --shard "$(($1 + 1))/$SHARDS" \
    --out "$LABELS" --threads "$THREADS" $EXTRA
}

if [[ -n "${SLURM_ARRAY_TASK_ID:-}" ]]; then
  label_shard "$((SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-0}))"
else
  for ((i = 0; i < SHARDS; i++)); do
    label_shard "$i"
  done
fi
