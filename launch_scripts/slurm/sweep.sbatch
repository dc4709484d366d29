#!/usr/bin/env bash
# One shard of an evoswarm sweep per task of a Slurm job array: task I of an array 1-N runs
# `evoswarm sweep ARGS --shard I/N --out OUT-I` with as many workers as the task has CPUs.
# Submit the array and the merge after it (launch_scripts/slurm/merge.sbatch), from a folder
# on the file system that every node shares:
#
#   jid=$(sbatch --parsable --array=1-16 --cpus-per-task=2 launch_scripts/slurm/sweep.sbatch \
#         sweeps/paper --preset paper --runs 10)
#   sbatch --dependency=afterok:$jid launch_scripts/slurm/merge.sbatch \
#         sweeps/paper --preset paper --runs 10
#
# The same sweep arguments in both; the array counts from 1 (--array=1-N). A shard that failed
# is submitted again alone with the number of shards in SHARDS (SHARDS=16 sbatch --array=7 …);
# it skips the runs it finished. EVOSWARM names
# the binary when `evoswarm` is not on the nodes' PATH (sbatch passes the environment on).
#SBATCH --job-name=evoswarm-sweep
#SBATCH --cpus-per-task=2
#SBATCH --output=slurm-%x-%A_%a.out
set -euo pipefail
if [ $# -lt 1 ] || [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
    echo "usage: sbatch --array=1-N sweep.sbatch OUT [SWEEP ARGS...] (one shard per array task)" >&2
    exit 2
fi
# The number of shards: the array's size, or SHARDS when only some of them are submitted again.
shards=${SHARDS:-}
if [ -z "$shards" ]; then
    if [ "${SLURM_ARRAY_TASK_MIN}" != 1 ] || [ "${SLURM_ARRAY_TASK_MAX}" != "${SLURM_ARRAY_TASK_COUNT}" ]; then
        echo "sweep.sbatch: the array is ${SLURM_ARRAY_TASK_MIN}-${SLURM_ARRAY_TASK_MAX} with ${SLURM_ARRAY_TASK_COUNT} tasks; submit it as --array=1-N, or name the number of shards in SHARDS" >&2
        exit 2
    fi
    shards=${SLURM_ARRAY_TASK_COUNT}
fi
out=$1
shift
exec "${EVOSWARM:-evoswarm}" sweep "$@" --jobs "${SLURM_CPUS_PER_TASK:-1}" \
    --shard "${SLURM_ARRAY_TASK_ID}/${shards}" --out "${out}-${SLURM_ARRAY_TASK_ID}"
