#!/bin/sh
# A Monte Carlo campaign in N shards run in parallel on one machine by xargs -P (POSIX, found
# everywhere), then merged: the merged directory holds the files the unsharded campaign writes
# (docs/evaluation.md §7).
#
#   sh xargs_montecarlo.sh N OUT [ldvcal montecarlo options ...]
#   e.g. sh xargs_montecarlo.sh 4 mc --scenario paper-sim --runs 100 --methods smoother,kf
#
# Writes OUT/part-1 .. OUT/part-N (one per shard) and OUT/merged. Environment: LDVCAL (the
# executable, default `ldvcal`), JOBS (shards at a time, default N). With GNU parallel instead:
#   parallel -j N ldvcal montecarlo ARGS --shard {}/N --out OUT/part-{} --quiet ::: $(seq 1 N)
set -eu
if [ $# -lt 2 ]; then
  echo "usage: $0 N OUT [ldvcal montecarlo options ...]" >&2
  exit 2
fi
n=$1
out=$2
shift 2
ldvcal=${LDVCAL:-ldvcal}
jobs=${JOBS:-$n}
mkdir -p "$out"

# One ldvcal process per shard; xargs exits non-zero if any of them fails.
seq 1 "$n" | xargs -P "$jobs" -I {} "$ldvcal" montecarlo "$@" --shard "{}/$n" --out "$out/part-{}" --quiet

# The parts, as arguments (paths with spaces survive).
set --
k=1
while [ "$k" -le "$n" ]; do
  set -- "$@" "$out/part-$k"
  k=$((k + 1))
done
"$ldvcal" montecarlo merge --out "$out/merged" "$@" --quiet
echo "merged $n shards into $out/merged"
