# evaluation tests: chi-square and consistency statistics, the Monte Carlo driver, the CRLB, shards
# and merge, validation on another drive, and the command lines of montecarlo (with shards and the
# examples/ recipes), validate and tabulate through the built executable.
ldvcal_add_test(evaluation consistency_test.cpp monte_carlo_test.cpp crlb_test.cpp campaign_parts_test.cpp
  validation_test.cpp)
target_link_libraries(ldvcal_test_evaluation PRIVATE nlohmann_json::nlohmann_json)
# `ldvcal montecarlo` end to end through the built executable (2 runs of a 3.5-minute drive).
if(TARGET ldvcal_cli)
  add_test(NAME evaluation.MonteCarloCli.SmokeTest
    COMMAND ${CMAKE_COMMAND} -DLDVCAL=$<TARGET_FILE:ldvcal_cli>
      -DSCENARIO=${PROJECT_SOURCE_DIR}/tests/data/evaluation/tiny.yaml
      -DOUT=${CMAKE_CURRENT_BINARY_DIR}/montecarlo_smoke
      -P ${CMAKE_CURRENT_SOURCE_DIR}/montecarlo_cli_smoke.cmake)
  set_tests_properties(evaluation.MonteCarloCli.SmokeTest PROPERTIES LABELS evaluation TIMEOUT 120)
  # --shard K/N and merge: 4 shards merged equal the unsharded campaign; bad parts rejected.
  add_test(NAME evaluation.MonteCarloCli.ShardsMergeToTheWholeCampaign
    COMMAND ${CMAKE_COMMAND} -DLDVCAL=$<TARGET_FILE:ldvcal_cli>
      -DSCENARIO=${PROJECT_SOURCE_DIR}/tests/data/evaluation/tiny.yaml
      -DOUT=${CMAKE_CURRENT_BINARY_DIR}/montecarlo_shards
      -P ${CMAKE_CURRENT_SOURCE_DIR}/montecarlo_shards_cli.cmake)
  set_tests_properties(evaluation.MonteCarloCli.ShardsMergeToTheWholeCampaign PROPERTIES LABELS evaluation TIMEOUT 300)
  # examples/: the xargs recipe on two shards, the Slurm scripts through a stand-in sbatch, and
  # a list of drives calibrated in parallel into one table.
  add_test(NAME evaluation.Examples.ParallelRecipes
    COMMAND ${CMAKE_COMMAND} -DLDVCAL=$<TARGET_FILE:ldvcal_cli>
      -DSCENARIO=${PROJECT_SOURCE_DIR}/tests/data/evaluation/tiny.yaml
      -DEXAMPLES=${PROJECT_SOURCE_DIR}/examples
      -DOUT=${CMAKE_CURRENT_BINARY_DIR}/examples_parallel
      -P ${CMAKE_CURRENT_SOURCE_DIR}/examples_parallel.cmake)
  set_tests_properties(evaluation.Examples.ParallelRecipes PROPERTIES LABELS evaluation TIMEOUT 300)
  # `ldvcal validate` (files, keys, figure, missing gnuplot, bad input) and `ldvcal tabulate`.
  add_test(NAME evaluation.ValidateCli.SmokeTest
    COMMAND ${CMAKE_COMMAND} -DLDVCAL=$<TARGET_FILE:ldvcal_cli>
      -DSCENARIO=${PROJECT_SOURCE_DIR}/tests/data/evaluation/tiny.yaml
      -DOUT=${CMAKE_CURRENT_BINARY_DIR}/validate_cli
      -P ${CMAKE_CURRENT_SOURCE_DIR}/validate_cli.cmake)
  set_tests_properties(evaluation.ValidateCli.SmokeTest PROPERTIES LABELS evaluation TIMEOUT 300)
endif()
