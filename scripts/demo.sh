#!/usr/bin/env bash
# Installs the dependencies, builds, and runs the main job: `ldvcal demo`, which also writes the
# calibration report (report.md with its PNG figures, docs/report.md) to demo-report/ (or
# $LDVCAL_DEMO_REPORT).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh -DLDVCAL_BUILD_TESTS=OFF -DLDVCAL_BUILD_BENCHMARKS=OFF
./build/apps/ldvcal demo --report "${LDVCAL_DEMO_REPORT:-demo-report}"
