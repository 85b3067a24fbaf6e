#!/usr/bin/env bash
# Installs the dependencies, builds everything, runs the whole test suite with CTest, installs
# the library and builds and runs examples/ against the installed package only; then runs the
# suite again (but for its seed sweeps, which the Release run above covers) under
# AddressSanitizer + UndefinedBehaviorSanitizer (scripts/test-sanitize.sh)
# and every libFuzzer target for LDVCAL_FUZZ_SECONDS (default 20, two at a time: the CI budget is
# 45 minutes on 2 cores, docs/results.md "Sanitizers ... in CI") seconds (scripts/fuzz.sh).
# A failing build, test, sanitizer report or fuzzer finding makes this script fail; nothing here
# hides a failure. LDVCAL_SKIP_SANITIZE=1 / LDVCAL_SKIP_FUZZ=1 skip those stages for a quick
# local run (CI runs them all).
set -euo pipefail
cd "$(dirname "$0")/.."
stage() { echo "== test.sh: $1 ($(date -u +%H:%M:%S))"; }
stage "dependencies"
bash scripts/install-deps.sh
stage "Release build"
# Tests and benchmarks on explicitly: the README's demo command configures the same build/ without
# them, and CMake keeps a cached option, so after it a bare build.sh would build no test.
bash scripts/build.sh -DLDVCAL_BUILD_TESTS=ON -DLDVCAL_BUILD_BENCHMARKS=ON
stage "tests"
# --no-tests=error: an empty suite is a failure, not a pass.
ctest --test-dir build --output-on-failure --parallel "$(nproc)" --timeout 900 --no-tests=error
stage "install and examples/ against the installed package"
LDVCAL_BUILD_DIR=build bash scripts/test-install.sh
if [ "${LDVCAL_SKIP_SANITIZE:-0}" != 1 ]; then
  stage "ASan + UBSan build and tests"
  bash scripts/test-sanitize.sh
fi
if [ "${LDVCAL_SKIP_FUZZ:-0}" != 1 ]; then
  stage "fuzzing"
  bash scripts/fuzz.sh "${LDVCAL_FUZZ_SECONDS:-20}"
fi
stage "all passed"
