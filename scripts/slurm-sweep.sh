#!/usr/bin/env bash
# Runs one experiment as a Slurm job array of N shards, then merges them in a dependent job.
#
#   scripts/slurm-sweep.sh OUT N [apprentice experiment options…]
#   scripts/slurm-sweep.sh sweep/paper 16 --conditions paper --agents 1000 --episodes 500
#
# Each array task K runs `apprentice experiment OPTIONS --shard K/N --out OUT/parts` (writing
# OUT/parts/partial-K-of-N.json); the merge job runs after all of them succeeded and writes
# OUT/{curves.csv,summary.json,report.md,…}, the same bytes as one unsharded run.
# APPRENTICE (default: apprentice on PATH) is the binary; SBATCH_OPTS are extra sbatch options
# (partition, time, account…), e.g. SBATCH_OPTS="--partition=short --time=00:30:00".
set -euo pipefail

if [ $# -lt 2 ]; then
    echo "usage: $0 OUT N [apprentice experiment options…]" >&2
    exit 2
fi
out=$1
n=$2
shift 2
case $n in
    '' | *[!0-9]* | 0)
        echo "$0: N must be a positive number of shards, not '$n'" >&2
        exit 2
        ;;
esac
bin=${APPRENTICE:-apprentice}
mkdir -p "$out/parts"
# The options, quoted for the shell that runs the job.
opts=$(printf '%q ' "$@")
# shellcheck disable=SC2086 # SBATCH_OPTS is a list of options
array=$(sbatch --parsable ${SBATCH_OPTS:-} --array=1-"$n" --cpus-per-task=1 \
    --job-name=apprentice-shard --output="$out/parts/shard-%a.log" \
    --wrap "$(printf '%q' "$bin") experiment $opts --threads 1 --shard \${SLURM_ARRAY_TASK_ID}/$n --out $(printf '%q' "$out/parts")")
array=${array%%;*}
# shellcheck disable=SC2086
merge=$(sbatch --parsable ${SBATCH_OPTS:-} --dependency=afterok:"$array" \
    --job-name=apprentice-merge --output="$out/merge.log" \
    --wrap "$(printf '%q' "$bin") experiment merge $(printf '%q' "$out/parts") --out $(printf '%q' "$out")")
echo "submitted shards $array (1-$n) and merge ${merge%%;*}; results in $out"
