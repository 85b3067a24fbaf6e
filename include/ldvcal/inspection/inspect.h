#pragma once
/// \file
/// The plausibility checks of a dataset before any calibration (`ldvcal inspect`, SPEC §4;
/// docs/inspect.md): coverage and gaps, the static window against the stops found in the data,
/// the rotation rate and specific force at rest against the Earth's rate and normal gravity
/// (units, axes, signs, the latitude), the IMU's axes in motion, the LDV speed against the DGPS
/// speed (wavelength, design tilt, units), the beam order, LDV dropouts, the DGPS sigma against
/// its scatter and the track's smoothness, heights in feet, the time offsets between the
/// sensors, the DGPS lever arm. IMU data are in the body frame b (RFU, SPEC §2) as the reader
/// mapped them; positions in a local ENU frame at the first fix. The library prints nothing.

#include <string>

#include "ldvcal/core/progress.h"
#include "ldvcal/inspection/check_result.h"
#include "ldvcal/io/dataset.h"

namespace ldvcal {

/// How the messages name the files (e.g. "drive/imu.csv"); defaults are the bare SPEC names.
/// Dataset::gnss_path, where set, names the GNSS file instead of `gnss`.
struct InspectionFiles {
  std::string imu = "imu.csv";
  std::string ldv = "ldv.csv";
  std::string gnss = "gnss.csv";
  std::string dataset_yaml = "dataset.yaml";
};

struct InspectionOptions {
  InspectionFiles files;
  /// Run the stop detector (ins/stop_detection.h) and compare its stops with dataset.yaml's
  /// alignment window. It is the slowest check (about a third of the time on paper-sim);
  /// `calibrate`'s pre-check keeps it.
  bool detect_stops = true;
};

/// The files named for the dataset directory `directory`: imu.csv (or imu.txt where only it
/// exists), ldv.csv, dataset.yaml under it.
InspectionFiles FilesOf(const std::string& directory);

/// Runs every check on a dataset as ReadDataset returns it (before any configuration override).
/// Never throws for implausible data: each finding is a CheckResult (fewer than two IMU rows
/// give one error and nothing else). `progress` gets the fraction done.
InspectionReport InspectDataset(const Dataset& dataset, const InspectionOptions& options = {},
                                const ProgressCallback& progress = {});

}  // namespace ldvcal
