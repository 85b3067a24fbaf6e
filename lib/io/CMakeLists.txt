# io: the dataset directory (SPEC §3), calibration.json (SPEC §5) and atomic file writing.
# Threads: ReadDataset parses the big files concurrently (DatasetReadOptions::num_threads).
ldvcal_add_module(io
  SOURCES
    atomic_file.cpp
    calibration_json.cpp
    csv_table.cpp
    dataset.cpp
    dataset_csv.cpp
    dataset_yaml.cpp
    peer_formats.cpp
    rtklib_pos.cpp
    text_io.cpp
  PUBLIC_DEPS ldvcal::sensors
  PRIVATE_DEPS yaml-cpp nlohmann_json::nlohmann_json Threads::Threads)
