# io tests: the dataset files, RTKLIB .pos, calibration.json and atomic writes.
ldvcal_add_test(io
  atomic_file_test.cpp
  calibration_json_test.cpp
  dataset_csv_test.cpp
  csv_pieces_test.cpp
  dataset_parallel_test.cpp
  dataset_test.cpp
  dataset_yaml_test.cpp
  fuzz_findings_test.cpp
  peer_formats_test.cpp
  rtklib_pos_test.cpp)
# The JSON test parses our output with nlohmann::json independently of the reader.
target_link_libraries(ldvcal_test_io PRIVATE nlohmann_json::nlohmann_json)
