# The parallel recipes of examples/ run as a user would (run by CTest with cmake -P):
#   -DLDVCAL=<ldvcal executable> -DSCENARIO=<tiny.yaml> -DEXAMPLES=<examples dir> -DOUT=<scratch>
# 1. examples/montecarlo_shards/xargs_montecarlo.sh on 2 shards: its merge equals the unsharded
#    campaign (runs.csv, summary.csv byte for byte).
# 2. examples/montecarlo_shards/slurm_submit.sh through a stand-in `sbatch` that runs each array
#    task in turn (this checks the scripts' plumbing, not Slurm): the same equality.
# 3. examples/calibrate_drives/xargs_calibrate.sh on two simulated drives: one table row each.
file(REMOVE_RECURSE "${OUT}")
file(MAKE_DIRECTORY "${OUT}")
find_program(SH sh REQUIRED)
set(campaign --scenario "${SCENARIO}" --runs 3 --methods smoother,kf --no-crlb)

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "'${ARGN}' failed (${rc}): ${out} ${err}")
  endif()
endfunction()

function(expect_same_campaign a b)
  foreach(f runs.csv summary.csv)
    file(READ "${a}/${f}" x)
    file(READ "${b}/${f}" y)
    if(NOT x STREQUAL y)
      message(FATAL_ERROR "${b}/${f} differs from ${a}/${f}")
    endif()
  endforeach()
endfunction()

run("${LDVCAL}" montecarlo ${campaign} --out "${OUT}/whole" --quiet)

# 1. xargs -P on two shards.
run(${CMAKE_COMMAND} -E env "LDVCAL=${LDVCAL}" "${SH}" "${EXAMPLES}/montecarlo_shards/xargs_montecarlo.sh" 2
    "${OUT}/xargs" ${campaign})
expect_same_campaign("${OUT}/whole" "${OUT}/xargs/merged")

# 2. The Slurm recipe with a stand-in sbatch on PATH: array tasks one after the other, then the
#    dependent merge (submitted second, so run second).
file(MAKE_DIRECTORY "${OUT}/bin")
file(WRITE "${OUT}/bin/sbatch" [=[#!/bin/sh
# Stand-in for Slurm's sbatch (tests only): runs the job script at once, each array task in turn.
tasks=""
while [ $# -gt 0 ]; do
  case "$1" in
    --array=*) range=${1#--array=}; tasks=$(seq "${range%-*}" "${range#*-}") ;;
    --*) ;;
    *) break ;;
  esac
  shift
done
script=$1
shift
if [ -n "$tasks" ]; then
  for k in $tasks; do SLURM_ARRAY_TASK_ID=$k sh "$script" "$@" || exit 1; done
else
  sh "$script" "$@" || exit 1
fi
echo "4242"
]=])
file(CHMOD "${OUT}/bin/sbatch" PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE)
run(${CMAKE_COMMAND} -E env "LDVCAL=${LDVCAL}" "PATH=${OUT}/bin:$ENV{PATH}"
    "${SH}" "${EXAMPLES}/montecarlo_shards/slurm_submit.sh" 3 "${OUT}/slurm" ${campaign})
expect_same_campaign("${OUT}/whole" "${OUT}/slurm/merged")

# 3. A list of drives calibrated in parallel into one table.
foreach(seed 1 2)
  run("${LDVCAL}" simulate --scenario "${SCENARIO}" --seed ${seed} --out "${OUT}/drives/drive-${seed}" --quiet)
endforeach()
run(${CMAKE_COMMAND} -E env "LDVCAL=${LDVCAL}" METHOD=kf "${SH}" "${EXAMPLES}/calibrate_drives/xargs_calibrate.sh"
    "${OUT}/fleet" "${OUT}/drives/drive-1" "${OUT}/drives/drive-2")
file(STRINGS "${OUT}/fleet/calibrations.csv" rows REGEX "^${OUT}/fleet/drive-[12]\\.json,kf,")
list(LENGTH rows n)
if(NOT n EQUAL 2)
  message(FATAL_ERROR "calibrations.csv has ${n} drive rows, expected 2")
endif()
file(STRINGS "${OUT}/fleet/calibrations.csv" header REGEX "^source,method,runtime_s,heading_misalignment_deg,")
if(header STREQUAL "")
  message(FATAL_ERROR "calibrations.csv has no header row")
endif()
