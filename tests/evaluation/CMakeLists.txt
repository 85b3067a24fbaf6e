# evaluation tests: chi-square and consistency statistics, the Monte Carlo driver, the CRLB, and
# the `ldvcal montecarlo` command line (smoke test through the built executable).
ldvcal_add_test(evaluation consistency_test.cpp monte_carlo_test.cpp crlb_test.cpp)
target_link_libraries(ldvcal_test_evaluation PRIVATE nlohmann_json::nlohmann_json)
# `ldvcal montecarlo` end to end through the built executable (2 runs of a 3.5-minute drive).
if(TARGET ldvcal_cli)
  add_test(NAME evaluation.MonteCarloCli.SmokeTest
    COMMAND ${CMAKE_COMMAND} -DLDVCAL=$<TARGET_FILE:ldvcal_cli>
      -DSCENARIO=${PROJECT_SOURCE_DIR}/tests/data/evaluation/tiny.yaml
      -DOUT=${CMAKE_CURRENT_BINARY_DIR}/montecarlo_smoke
      -P ${CMAKE_CURRENT_SOURCE_DIR}/montecarlo_cli_smoke.cmake)
  set_tests_properties(evaluation.MonteCarloCli.SmokeTest PROPERTIES LABELS evaluation TIMEOUT 120)
endif()
