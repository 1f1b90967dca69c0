#!/bin/bash
# Merges the shard directories of scripts/slurm/sweep.sbatch into $RUNS/all/ (submit it with
# --dependency=afterok:<array job id>); the result equals a single run byte for byte.
#SBATCH --cpus-per-task=1
#SBATCH --time=00:10:00
set -euo pipefail
SWARMFIELD=${SWARMFIELD:-swarmfield}
RUNS=${RUNS:-runs}
"$SWARMFIELD" merge "$RUNS"/s*/ --out "$RUNS/all/" --top "${TOP:-20}"
