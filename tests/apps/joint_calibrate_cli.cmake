# `ldvcal calibrate DIR1 DIR2 --method smoother` end to end (run by CTest with cmake -P):
#   -DLDVCAL=<ldvcal executable> -DSCENARIO=<tiny.yaml> -DOUT=<scratch directory>
# Two simulated drives of one vehicle in one problem: calibration.json with the joint section and
# a trajectory per drive, the shared sigma below either drive's alone; a per-drive block from
# --config; several drives with another method, or a bad second drive, end with one line on
# stderr, status 1 and nothing written.
file(REMOVE_RECURSE "${OUT}")
file(MAKE_DIRECTORY "${OUT}")

include("${CMAKE_CURRENT_LIST_DIR}/../cli_run.cmake")

ldvcal_run(simulate --scenario "${SCENARIO}" --seed 1 --out "${OUT}/drive-1" --quiet)
ldvcal_run(simulate --scenario "${SCENARIO}" --seed 2 --out "${OUT}/drive-2" --quiet)
ldvcal_run(calibrate "${OUT}/drive-1" --method smoother --out "${OUT}/alone-1.json" --quiet)
ldvcal_run(calibrate "${OUT}/drive-1" "${OUT}/drive-2" --method smoother --out "${OUT}/joint.json" --quiet)
foreach(f joint.json joint_trajectory_1.csv joint_trajectory_2.csv)
  if(NOT EXISTS "${OUT}/${f}")
    message(FATAL_ERROR "missing ${OUT}/${f}")
  endif()
endforeach()
file(READ "${OUT}/joint.json" json)
file(READ "${OUT}/alone-1.json" alone)
string(JSON n LENGTH "${json}" joint drives)
if(NOT n EQUAL 2)
  message(FATAL_ERROR "joint.drives has ${n} entries")
endif()
string(JSON label GET "${json}" joint drives 1 label)
if(NOT label STREQUAL "${OUT}/drive-2")
  message(FATAL_ERROR "joint.drives[1].label = '${label}'")
endif()
string(JSON dof GET "${json}" joint agreement dof)
string(JSON consistent GET "${json}" joint agreement consistent)
if(NOT dof EQUAL 3 OR NOT consistent STREQUAL "ON")
  message(FATAL_ERROR "agreement: dof ${dof}, consistent ${consistent}")
endif()
# The shared heading's sigma is below the drive's alone (two alike drives: ~1/sqrt(2) of it).
string(JSON sigma_joint GET "${json}" parameters heading_misalignment_deg sigma)
string(JSON sigma_alone GET "${alone}" parameters heading_misalignment_deg sigma)
if(NOT sigma_joint LESS sigma_alone)
  message(FATAL_ERROR "joint sigma ${sigma_joint} not below the alone ${sigma_alone}")
endif()
# Per drive: the misalignment each its own, the test then over the tilt alone.
file(WRITE "${OUT}/per_drive.yaml" "joint:\n  per_drive: [misalignment]\n")
ldvcal_run(calibrate "${OUT}/drive-1" "${OUT}/drive-2" --method smoother --config "${OUT}/per_drive.yaml"
    --out "${OUT}/per_drive.json" --quiet)
file(READ "${OUT}/per_drive.json" json)
string(JSON block GET "${json}" joint per_drive 0)
string(JSON tested GET "${json}" joint agreement parameters 0)
if(NOT block STREQUAL "misalignment" OR NOT tested STREQUAL "tilt_error_deg")
  message(FATAL_ERROR "per_drive '${block}', tested '${tested}'")
endif()

# The report: the last drive's, with the joint section (figures need gnuplot).
find_program(GNUPLOT gnuplot)
if(GNUPLOT)
  ldvcal_run(calibrate "${OUT}/drive-1" "${OUT}/drive-2" --method smoother --out "${OUT}/r.json" --report "${OUT}/report" --quiet)
  file(READ "${OUT}/report/report.md" md)
  foreach(needle "### 3.1 Joint calibration of 2 drives" "Agreement test" "(the last of 2 drives calibrated jointly)")
    string(FIND "${md}" "${needle}" at)
    if(at EQUAL -1)
      message(FATAL_ERROR "report.md lacks '${needle}'")
    endif()
  endforeach()
endif()

ldvcal_run_bad(calibrate "${OUT}/drive-1" "${OUT}/drive-2" --method kf --out "${OUT}/kf.json")
file(MAKE_DIRECTORY "${OUT}/broken")
file(COPY "${OUT}/drive-2/dataset.yaml" "${OUT}/drive-2/ldv.csv" "${OUT}/drive-2/gnss.csv" DESTINATION "${OUT}/broken")
ldvcal_run_bad(calibrate "${OUT}/drive-1" "${OUT}/broken" --method smoother --out "${OUT}/broken.json")
foreach(f kf.json broken.json broken_trajectory_1.csv)
  if(EXISTS "${OUT}/${f}")
    message(FATAL_ERROR "a failed run left ${OUT}/${f}")
  endif()
endforeach()
