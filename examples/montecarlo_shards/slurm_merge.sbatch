#!/bin/sh
#SBATCH --job-name=ldvcal-mc-merge
#SBATCH --cpus-per-task=1
# The merge job slurm_submit.sh submits after the array (--dependency=afterok): joins
# OUT/part-1 .. OUT/part-N into OUT/merged.
#   arguments: N OUT
set -eu
n=$1
out=$2
set --
k=1
while [ "$k" -le "$n" ]; do
  set -- "$@" "$out/part-$k"
  k=$((k + 1))
done
exec "${LDVCAL:-ldvcal}" montecarlo merge --out "$out/merged" "$@"
