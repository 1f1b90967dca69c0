#!/bin/bash
# A sharded RSHO sweep as a Slurm job array: task i of N evaluates shard i/N into $RUNS/s<i>/.
# Submit it, then the merge job after it (scripts/slurm/merge.sbatch):
#   jid=$(sbatch --parsable scripts/slurm/sweep.sbatch)
#   sbatch --dependency=afterok:$jid scripts/slurm/merge.sbatch
# Sizes come from the environment (sbatch --export=ALL,CANDIDATES=...,FIELDS=...); the
# defaults below are a full-size sweep. A task that hit its time limit is continued by
# resubmitting that index with RESUME=--resume.
#SBATCH --array=1-16
#SBATCH --cpus-per-task=8
#SBATCH --time=02:00:00
set -euo pipefail
SWARMFIELD=${SWARMFIELD:-swarmfield}
"$SWARMFIELD" sweep --candidates "${CANDIDATES:-65536}" --fields "${FIELDS:-256}" \
  --seed "${SEED:-7}" --backend "${BACKEND:-auto}" \
  --shard "${SLURM_ARRAY_TASK_ID}/${SLURM_ARRAY_TASK_COUNT}" \
  --threads "${SLURM_CPUS_PER_TASK:-1}" -q ${RESUME:-} \
  --out "${RUNS:-runs}/s${SLURM_ARRAY_TASK_ID}/"
