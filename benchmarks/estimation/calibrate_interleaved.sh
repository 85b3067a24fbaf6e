#!/bin/bash
# CPU and wall time of `ldvcal calibrate --method smoother` for several binaries, interleaved:
# one run of each drive per binary in turn, N times, so that a changing machine load falls on all
# binaries alike (docs/results.md "Speed, session 8"). On a shared machine compare the CPU times
# (user + sys); the wall time is the goal's measure only on an idle one.
#
#   benchmarks/estimation/calibrate_interleaved.sh OUT.txt N DRIVES_DIR BINARY...
#
# DRIVES_DIR holds `realistic` and `paper-sim` from `ldvcal simulate --scenario S --seed 1 --out
# DRIVES_DIR/S`; the datasheet config (docs/results.md "Speed, session 7") is written there as
# imu-datasheet.yaml if missing. Each line of OUT.txt: binary, case (r: realistic with the
# datasheet config, rn: realistic without config, p: paper-sim), wall s, user s, sys s,
# max RSS kB, 1-min load average before the run, and the smoother's wait for the filter's start
# (calibration.json summary.time_initialization_s, s; docs/results.md "Speed, session 9").
set -euo pipefail
out=$1
n=$2
drives=$3
shift 3
config="$drives/imu-datasheet.yaml"
if [ ! -f "$config" ]; then
  cat > "$config" <<'YAML'
noise:
  gyro_bias_instability_dph: 0.002
  accel_bias_instability_ug: 10
  bias_correlation_s: 3600
  gyro_scale_factor_ppm: 7
  accel_scale_factor_ppm: 45
  ldv_velocity_noise_rel: 0.0005
YAML
fi
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
: > "$out"
for _ in $(seq "$n"); do
  for binary in "$@"; do
    for case in r rn p; do
      case $case in
        r) args=("$drives/realistic" --config "$config") ;;
        rn) args=("$drives/realistic") ;;
        p) args=("$drives/paper-sim") ;;
      esac
      load=$(cut -d' ' -f1 /proc/loadavg)
      /usr/bin/time -o "$scratch/time.txt" -f "%e %U %S %M" \
        "$binary" calibrate "${args[@]}" --method smoother --out "$scratch/calibration.json" --quiet >/dev/null 2>&1
      wait_s=$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["summary"]["time_initialization_s"])' \
        "$scratch/calibration.json")
      echo "$(basename "$binary") $case $(tail -1 "$scratch/time.txt") $load $wait_s" >> "$out"
    done
  done
done
