#!/bin/bash
# A study of TRIALS trials split into SHARDS Slurm array tasks, then one
# merge job that starts when every task has ended (see docs/cluster.md).
#
#   sbatch --export=ALL,SCENARIO=scenarios/paper-table1.toml,TRIALS=100000 \
#          docs/cluster/slurm-array.sh
#
# Each array task runs `pnf trials … --shard env/SHARDS`: pnf reads the shard
# index from SLURM_ARRAY_TASK_ID (0 … SHARDS−1). The shard outputs go to
# $OUT (a directory every node sees); the merge writes study.json and
# study.csv there and exits 1 if a shard is missing or was interrupted.
#SBATCH --job-name=pnf-shard
#SBATCH --array=0-7
#SBATCH --cpus-per-task=2
#SBATCH --time=02:00:00
#SBATCH --output=pnf-shard-%A_%a.out
set -euo pipefail

: "${SCENARIO:?set SCENARIO to the scenario file}"
: "${TRIALS:?set TRIALS to the trial count of the study}"
SEED=${SEED:-0}
PNF=${PNF:-pnf}
OUT=${OUT:-$PWD/pnf-study-${SLURM_ARRAY_JOB_ID}}
# Must match --array: 0-7 is 8 shards.
SHARDS=${SHARDS:-8}

mkdir -p "$OUT"
if [ "${SLURM_ARRAY_TASK_ID}" = "${SLURM_ARRAY_TASK_MIN:-0}" ]; then
    # One merge job, after every task of this array has ended (afterany: a
    # failed shard still lets the merge report the study as incomplete).
    sbatch --dependency="afterany:${SLURM_ARRAY_JOB_ID}" \
        --job-name=pnf-merge --cpus-per-task=1 --time=00:30:00 \
        --output="$OUT/merge.out" \
        --wrap="$PNF trials merge $OUT/shard-*.json --json --csv $OUT/study.csv > $OUT/study.json"
fi

# Shards are independent: same scenario, seed and trial count everywhere;
# --jobs uses the task's CPUs; results do not depend on it.
"$PNF" trials "$SCENARIO" --trials "$TRIALS" --seed "$SEED" \
    --shard "env/$SHARDS" --jobs "${SLURM_CPUS_PER_TASK:-1}" --quiet --json \
    > "$OUT/shard-${SLURM_ARRAY_TASK_ID}.json"
