#!/usr/bin/env bash
# Joins the shards OUT-1 … OUT-N of launch_scripts/slurm/sweep.sbatch into OUT: the aggregate,
# points and figure that the sweep run on one machine writes, byte for byte. Submit it after
# the array (--dependency=afterok:ARRAY_JOB_ID) with the same OUT and sweep arguments.
#SBATCH --job-name=evoswarm-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=slurm-%x-%j.out
set -euo pipefail
if [ $# -lt 1 ]; then
    echo "usage: sbatch merge.sbatch OUT [SWEEP ARGS...]" >&2
    exit 2
fi
out=$1
shift
shopt -s nullglob
shards=("${out}"-[0-9]*)
if [ ${#shards[@]} = 0 ]; then
    echo "merge.sbatch: no shard folders ${out}-1 … found (run sweep.sbatch first)" >&2
    exit 1
fi
exec "${EVOSWARM:-evoswarm}" sweep "$@" --out "$out" --merge "${shards[@]}"
