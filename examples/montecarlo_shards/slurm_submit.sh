#!/bin/sh
# A Monte Carlo campaign as a Slurm job array: task K of 1..N runs `ldvcal montecarlo ...
# --shard K/N` (slurm_shard.sbatch), and a merge job that starts when every task has succeeded
# (--dependency=afterok) joins them (slurm_merge.sbatch; docs/evaluation.md §7).
#
#   sh slurm_submit.sh N OUT [ldvcal montecarlo options ...]
#   e.g. sh slurm_submit.sh 50 /scratch/$USER/mc --scenario paper-sim --runs 1000 --methods smoother,kf
#
# OUT must be on a file system every node sees. Environment: LDVCAL (the executable, default
# `ldvcal`; exported to the jobs), CPUS (cores per task, default 2; pass the same number as
# --threads to use them), SBATCH_ARGS (more sbatch options, e.g. "--partition=short --time=2:00:00").
set -eu
if [ $# -lt 2 ]; then
  echo "usage: $0 N OUT [ldvcal montecarlo options ...]" >&2
  exit 2
fi
n=$1
out=$2
shift 2
here=$(cd "$(dirname "$0")" && pwd)
export LDVCAL="${LDVCAL:-ldvcal}"
mkdir -p "$out/logs"
# shellcheck disable=SC2086  # SBATCH_ARGS is a list of options
array=$(sbatch --parsable ${SBATCH_ARGS:-} --array="1-$n" --cpus-per-task="${CPUS:-2}" \
  --output="$out/logs/shard-%a.log" "$here/slurm_shard.sbatch" "$n" "$out" "$@")
array=${array%%;*}  # "jobid;cluster" on multi-cluster sites
# shellcheck disable=SC2086
merge=$(sbatch --parsable ${SBATCH_ARGS:-} --dependency="afterok:$array" --output="$out/logs/merge.log" \
  "$here/slurm_merge.sbatch" "$n" "$out")
echo "submitted shards as job array $array (1-$n) and the merge as job ${merge%%;*}; result in $out/merged"
