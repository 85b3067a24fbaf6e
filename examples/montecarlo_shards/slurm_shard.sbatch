#!/bin/sh
#SBATCH --job-name=ldvcal-mc
# One task of the job array slurm_submit.sh submits: shard $SLURM_ARRAY_TASK_ID of N.
#   arguments: N OUT [ldvcal montecarlo options ...]
set -eu
n=$1
out=$2
shift 2
k=${SLURM_ARRAY_TASK_ID:?run as a Slurm array task (sbatch --array=1-N)}
exec "${LDVCAL:-ldvcal}" montecarlo "$@" --shard "$k/$n" --out "$out/part-$k" --quiet
