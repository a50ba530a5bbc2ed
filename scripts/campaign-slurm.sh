#!/usr/bin/env bash
# The campaign as a Slurm array: each task runs one shard (its SLURM_ARRAY_TASK_ID of
# SLURM_ARRAY_TASK_COUNT, read by cservo), then one job merges them. Example, 8 shards:
#   sbatch --array=0-7 scripts/campaign-slurm.sh out/campaign-shards --law all --poses 100
#   (when all are done)  cservo campaign merge out/campaign-shards/shard-* --out out/campaign
# Every task writes DIR/shard-ID; the merge gives the same runs.csv and summary.json as one run.
#SBATCH --job-name=cservo-campaign
#SBATCH --cpus-per-task=2
#SBATCH --output=cservo-campaign-%A_%a.log
set -euo pipefail
dir=${1:?usage: campaign-slurm.sh OUT_DIR [campaign options...]}
shift
: "${SLURM_ARRAY_TASK_ID:?run this script as a Slurm array job (sbatch --array=0-N)}"
mkdir -p "$dir"
exec "${CSERVO:-cservo}" campaign "$@" --threads "${SLURM_CPUS_PER_TASK:-2}" --out "$dir/shard-$SLURM_ARRAY_TASK_ID"
