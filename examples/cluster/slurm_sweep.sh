#!/usr/bin/env bash
# A sweep as a Slurm array job: task K of N runs shard K/N; a dependent job merges the shards.
#
#   sbatch --array=1-16 examples/cluster/slurm_sweep.sh examples/scenarios/sweep_w4_10000.toml
#
# Each task writes results/part-K.csv; when all are done, `merge` (submitted with
# --dependency=afterok) writes results/sweep.csv, byte for byte the file one run would write.
#SBATCH --job-name=surge-sweep
#SBATCH --cpus-per-task=2
#SBATCH --time=01:00:00
#SBATCH --output=results/slurm-%A_%a.out
set -euo pipefail
sweep=${1:?usage: sbatch --array=1-N slurm_sweep.sh SWEEP.toml}
n=${SLURM_ARRAY_TASK_COUNT:?run as an array job (sbatch --array=1-N)}
k=${SLURM_ARRAY_TASK_ID:?}
mkdir -p results
surge sweep "$sweep" --shard "$k/$n" --threads "${SLURM_CPUS_PER_TASK:-0}" --csv "results/part-$k.csv"
if [ "$k" = "$n" ]; then
  # The last task queues the merge after every task of this array has succeeded.
  sbatch --dependency="afterok:${SLURM_ARRAY_JOB_ID}" --job-name=surge-merge --wrap \
    "surge sweep merge results/sweep.csv results/part-*.csv"
fi
