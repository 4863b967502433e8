#!/usr/bin/env bash
# Slurm array job: one shard of a `twip rollout` batch per array task
# (docs/rollout.md). Submit from the project folder, on a shared filesystem:
#
#   export SCENARIO=scenarios/setpoint_0p3m.json COUNT=1000 OUT=$PWD/out/mc1000
#   jid=$(sbatch --parsable --array=0-15 jobs/rollout.sbatch)
#   sbatch --dependency=afterok:$jid --export=ALL jobs/rollout_merge.sbatch
#
# Task I of an array of N runs the runs i with i % N == I into $OUT/shard_I,
# with --threads = the CPUs Slurm gave it. A task that is preempted or put
# back with `scontrol requeue JOB_I` (after a failure or an scancel too) runs
# again: it resumes from $OUT/shard_I and redoes only the runs that were in
# flight. After an scancel or a failure, afterok on the whole array never
# holds: make the merge depend on the tasks (docs/rollout.md).
#SBATCH --job-name=twip-rollout
#SBATCH --cpus-per-task=4
#SBATCH --mem-per-cpu=500M
#SBATCH --time=04:00:00
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=twip-rollout-%A_%a.log
set -euo pipefail
: "${SCENARIO:?set SCENARIO (the scenario file)}"
: "${COUNT:?set COUNT (runs of the whole batch)}"
: "${OUT:?set OUT (a directory on the shared filesystem)}"
: "${SLURM_ARRAY_TASK_ID:?submit with sbatch --array=0-(N-1)}"
TWIP=${TWIP:-$PWD/build/twip}
# The array must be 0..N-1 (N = the number of tasks): the shard index is the task id.
shards=${SLURM_ARRAY_TASK_COUNT:-1}
if [ "${SLURM_ARRAY_TASK_MIN:-0}" != 0 ] || [ "${SLURM_ARRAY_TASK_MAX:-$((shards - 1))}" != $((shards - 1)) ]; then
  echo "rollout.sbatch: submit with --array=0-$((shards - 1)) (contiguous, from 0)" >&2
  exit 2
fi
mkdir -p "$OUT"
exec "$TWIP" rollout --scenario "$SCENARIO" --count "$COUNT" \
  --threads "${SLURM_CPUS_PER_TASK:-1}" --shard "$SLURM_ARRAY_TASK_ID/$shards" \
  ${KEEP_LOGS:+--keep-logs "$KEEP_LOGS"} --out "$OUT/shard_$SLURM_ARRAY_TASK_ID"
