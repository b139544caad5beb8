#!/bin/bash
# A Slurm job array over a manifest: each array task maps its share of the objects
# (graspmap batch --shard auto reads SLURM_ARRAY_TASK_ID, _MIN and _COUNT) into one
# shared folder, and writes maps/batch.K-of-N.json. Resubmitting skips finished objects.
#
#   sbatch --array=0-31 examples/slurm/batch.sbatch objects.csv maps/
#
# objects.csv: a `path` column (relative to the manifest), optional com, peduncle, sample.
#SBATCH --job-name=graspmap
#SBATCH --cpus-per-task=8
#SBATCH --mem=8G
#SBATCH --time=02:00:00
#SBATCH --output=graspmap-%A_%a.log
set -euo pipefail
MANIFEST=${1:?usage: sbatch --array=0-N batch.sbatch MANIFEST.csv OUT_DIR}
OUT=${2:?usage: sbatch --array=0-N batch.sbatch MANIFEST.csv OUT_DIR}
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
# Add --backend gpu (and #SBATCH --gres=gpu:1) on GPU nodes.
graspmap batch "$MANIFEST" --out "$OUT" --shard auto --format parquet --quiet
