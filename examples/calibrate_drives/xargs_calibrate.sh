#!/bin/sh
# Calibrate a list of drives in parallel with xargs -P and put the results in one table
# (`ldvcal tabulate`, docs/evaluation.md §8).
#
#   sh xargs_calibrate.sh OUT DRIVE_DIR ...
#   e.g. sh xargs_calibrate.sh fleet drives/*        (or: ls -d drives/* | xargs sh xargs_calibrate.sh fleet)
#
# Writes OUT/NAME.json per drive (NAME = the drive directory's base name; names must differ)
# and OUT/calibrations.csv, one row per drive. Environment: LDVCAL (the executable, default
# `ldvcal`), METHOD (default smoother), JOBS (drives at a time, default 2). On a Slurm cluster
# the same is an array over the drive list: task K calibrates the K-th line of a list file,
# and a job with --dependency=afterok runs the `ldvcal tabulate` line below.
set -eu
if [ $# -lt 2 ]; then
  echo "usage: $0 OUT DRIVE_DIR ..." >&2
  exit 2
fi
out=$1
shift
ldvcal=${LDVCAL:-ldvcal}
method=${METHOD:-smoother}
mkdir -p "$out"

# One drive per line to xargs; each calibration is its own process (sh -c gets the drive as $1).
# shellcheck disable=SC2016  # the single-quoted script is expanded by the inner sh
printf '%s\n' "$@" | xargs -P "${JOBS:-2}" -I {} sh -c \
  'exec "$0" calibrate "$1" --method "$2" --out "$3/$(basename "$1").json" --quiet' \
  "$ldvcal" {} "$method" "$out"

# The table, rows in the order the drives were given.
count=$#
for drive in "$@"; do
  set -- "$@" "$out/$(basename "$drive").json"
done
shift "$count"
"$ldvcal" tabulate --out "$out/calibrations.csv" --quiet "$@"
echo "calibrated $count drives; table $out/calibrations.csv"
