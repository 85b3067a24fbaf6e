#!/usr/bin/env bash
# Builds the whole project with AddressSanitizer and UndefinedBehaviorSanitizer
# (-DLDVCAL_SANITIZE=ON, GCC, -O1: instrumented -O3 takes 2.3x as long to compile, e.g. 147 s
# against 65 s for lib/estimation/smoother.cpp, and -O1 keeps the statistical tests fast) into
# build-sanitize/ (or $LDVCAL_SANITIZE_BUILD_DIR) and runs the whole CTest suite there. Every
# sanitizer report aborts the test that triggers it (-fno-sanitize-recover=all), so a report is
# a failing test. Benchmarks are not built (they are not tests).
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir="${LDVCAL_SANITIZE_BUILD_DIR:-build-sanitize}"
LDVCAL_BUILD_DIR="$build_dir" bash scripts/build.sh -DLDVCAL_SANITIZE=ON -DLDVCAL_BUILD_BENCHMARKS=OFF \
  "-DCMAKE_CXX_FLAGS_RELEASE=-O1 -DNDEBUG"
# detect_leaks: a leak is a finding too; halt_on_error stops a test at its first report.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:halt_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
# Three kinds of test run no code path under the sanitizers that a cheaper test does not, only
# more of it, and by default run in the Release suite only (scripts/test.sh runs it before this):
#  - repetitions: a method's sigma against its spread over many simulated drives (the seed
#    sweeps), the later seeds of a seeded test, a Monte Carlo campaign run again in shards and
#    through the examples/ recipes (the same CLI runs as the smoke tests);
#  - long drives: hour-long mechanization and preintegration checks, whose length is their point
#    in accuracy, not in code (EndToEnd.MechanizationReproducesAShortJoltingDrive... and the
#    short ImuPreintegration tests run the same code);
#  - same path: the robustness suite's calibrations of a simulated fault against the clean drive,
#    whose smoother paths a cheaper test runs on its own (outlier rejection:
#    Smoother.RejectsDgpsOutliersAndKeepsTheEstimate; lost and missing LDV samples:
#    Smoother.SkipsLostAndMissingLdvSamples; a DGPS outage: FaultyData.PerfectDataWithAnOutage...
#    and Smoother.RebuildsTheGravityAfterAnOutage...) and whose fault injection the sim tests
#    (Faults.*) run; and three comparisons of whole Gauss-Markov runs whose every path a cheaper
#    test runs (traced with temporary probes in session 10): the auto model's decision both ways
#    (SmootherGnssModel.AutoKeeps..., 82 s here: the switch also in SmootherIdentifiability.
#    AssumptionsFollowTheOptions and Smoother.LeavingTheTimeOffsetOut..., the white model kept in
#    most smoother tests), the rounds against tighter rounds and unknown against declared scale
#    factors (SmootherBiasWander.TheRoundsStop..., SmootherScaleFactors.UnknownOnesUnder..., 62 and
#    56 s: the wander's SQUAREM step and the last round's covariance kept also in
#    SmootherBiasWander.AnUndeclaredWander... and SmootherGnssModel.EstimatedOnPerfectData...).
# Under the sanitizers they took ~1120 s of the suite's ~3400 s of test time (sessions 6-9), the
# three of session 10 200 s of the 1966 s that the rest and they ran in its CI-equivalent run; the CI
# budget is 45 min (docs/results.md "Sanitizers (ASan + UBSan) and fuzzing, in CI").
# LDVCAL_SANITIZE_ALL=1 runs them here too (they passed there in sessions 5-7);
# LDVCAL_SANITIZE_SEED_SWEEPS=1, the older name, does the same.
repetitions='SpreadOverSeeds|OverAMonteCarlo|SpreadOnAShortDrive|^Seeds/SmootherNoisy\..*/[23]$|ShardsMergeToTheWholeCampaign|^evaluation\.Examples\.ParallelRecipes$'
long_drives='OverAnHour$|ForAnHour$|^EndToEnd\.MechanizationReproducesPerfectPaper(Drive|Sim)$'
same_path='^FaultyData\.(SmootherRejectsTwoPercentGnssOutliersAndStaysWithinOneSigma|LdvDropoutsAreSkippedNotReadAsZeroSpeed|SmootherBridgesAFiveMinuteGnssOutage)$|^SmootherGnssModel\.AutoKeepsWhiteDrivesWhiteAndModelsCorrelatedOnes$|^SmootherBiasWander\.TheRoundsStopWhereTighterRoundsConverge$|^SmootherScaleFactors\.UnknownOnesUnderTheGaussMarkovRoundsAreDeclaredOnesAtTheLoosePrior$'
exclude=()
if [ "${LDVCAL_SANITIZE_ALL:-${LDVCAL_SANITIZE_SEED_SWEEPS:-0}}" != 1 ]; then exclude=(-E "$repetitions|$long_drives|$same_path"); fi
ctest --test-dir "$build_dir" --output-on-failure --parallel "$(nproc)" --timeout 1500 --no-tests=error "${exclude[@]}"
