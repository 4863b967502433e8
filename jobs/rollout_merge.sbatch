#!/usr/bin/env bash
# Slurm job that merges the shards of jobs/rollout.sbatch into $OUT/merged
# (submit with --dependency=afterok:<array job id>; docs/rollout.md).
#SBATCH --job-name=twip-rollout-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=00:30:00
#SBATCH --output=twip-rollout-merge-%j.log
set -euo pipefail
: "${OUT:?set OUT (the directory of the shards)}"
TWIP=${TWIP:-$PWD/build/twip}
exec "$TWIP" rollout merge "$OUT"/shard_* --out "$OUT/merged"
