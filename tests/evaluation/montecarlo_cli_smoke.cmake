# Smoke test of `ldvcal montecarlo` (run by CTest with cmake -P):
#   -DLDVCAL=<ldvcal executable> -DSCENARIO=<tiny.yaml> -DOUT=<scratch directory>
# Two runs of a 3.5-minute drive with all four methods must write the four files with the right
# rows; bad options must fail with one line on stderr and a non-zero status.
file(REMOVE_RECURSE "${OUT}")
execute_process(COMMAND "${LDVCAL}" montecarlo --scenario "${SCENARIO}" --runs 2 --threads 2
                        --methods smoother,kf,kf-veldiff,fixed-point --out "${OUT}" --quiet
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "montecarlo failed (${rc}): ${err}")
endif()
if(NOT out STREQUAL "")
  message(FATAL_ERROR "--quiet printed: ${out}")
endif()
foreach(f runs.csv summary.csv summary.json summary.md noise_model.csv)
  if(NOT EXISTS "${OUT}/${f}")
    message(FATAL_ERROR "missing ${OUT}/${f}")
  endif()
endforeach()
# runs.csv: 2 seeds x (smoother: heading, pitch, tilt + 3 methods x heading, tilt) = 18 rows.
file(STRINGS "${OUT}/runs.csv" rows REGEX "^[0-9]+,")
list(LENGTH rows n)
if(NOT n EQUAL 18)
  message(FATAL_ERROR "runs.csv has ${n} data rows, expected 18")
endif()
file(STRINGS "${OUT}/summary.csv" rows REGEX "^(smoother|kf|kf-veldiff|fixed-point),")
list(LENGTH rows n)
if(NOT n EQUAL 9)
  message(FATAL_ERROR "summary.csv has ${n} rows, expected 9")
endif()
file(READ "${OUT}/summary.md" md)
if(NOT md MATCHES "CRLB")
  message(FATAL_ERROR "summary.md has no CRLB columns")
endif()
file(READ "${OUT}/summary.json" json)
string(JSON method GET "${json}" methods 3 method)
if(NOT method STREQUAL "fixed-point")
  message(FATAL_ERROR "summary.json methods[3] is ${method}")
endif()

# --config: calibrate's options. Estimating the LDV time offset adds its row to runs.csv; the
# smoother starts from the filter (calibrate's default) unless the file says otherwise.
file(REMOVE_RECURSE "${OUT}-config")
file(WRITE "${OUT}-config.yaml" "estimate:\n  ldv_time_offset: true\nsmoother:\n  initialization: dgps\n")
execute_process(COMMAND "${LDVCAL}" montecarlo --scenario "${SCENARIO}" --runs 1 --methods smoother --no-crlb
                        --config "${OUT}-config.yaml" --out "${OUT}-config" --quiet
                RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "montecarlo --config failed (${rc}): ${err}")
endif()
file(STRINGS "${OUT}-config/runs.csv" rows REGEX "ldv_time_offset_s")
list(LENGTH rows n)
if(NOT n EQUAL 1)
  message(FATAL_ERROR "runs.csv has ${n} ldv_time_offset_s rows with --config, expected 1")
endif()
file(READ "${OUT}-config/summary.md" md)
if(NOT md MATCHES "--config")
  message(FATAL_ERROR "summary.md does not give the --config of its command line")
endif()
file(WRITE "${OUT}-badconfig.yaml" "estimate:\n  ldv_time_ofset: true\n")

# Bad options: one line on stderr, non-zero exit, nothing written.
foreach(bad "--methods;smoother,ekf" "--runs;0" "--threads;0" "--scenario;no-such-scenario"
            "--config;${OUT}-badconfig.yaml" "--config;${OUT}-no-such-file.yaml")
  set(args --scenario "${SCENARIO}" --out "${OUT}-bad" ${bad})
  execute_process(COMMAND "${LDVCAL}" montecarlo ${args} RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
  string(STRIP "${err}" err)
  string(FIND "${err}" "\n" newline)
  if(rc EQUAL 0 OR err STREQUAL "" OR NOT newline EQUAL -1)
    message(FATAL_ERROR "'${bad}': status ${rc}, stderr '${err}' (want one line and a failure)")
  endif()
  if(EXISTS "${OUT}-bad/summary.md")
    message(FATAL_ERROR "'${bad}' wrote a summary")
  endif()
endforeach()
