#pragma once
// The plausibility corpus of issue #14: faults a user makes in a dataset that the readers accept
// (units, axes, signs, time bases), each as a transformation of a good dataset, with the check
// that must catch it and a fragment of its one-line message. Shared by the library test
// (tests/inspection) and the command-line test (tests/apps/plausibility_corpus_test.cpp).

#include <Eigen/Core>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "ldvcal/core/units.h"
#include "ldvcal/inspection/check_result.h"
#include "ldvcal/io/dataset.h"

namespace ldvcal::test {

struct PlausibilityCase {
  std::string name;                        // also a directory name
  std::function<void(Dataset*)> transform;  // the fault, on a good dataset
  std::string check;                        // the check that catches it
  CheckStatus status;                       // as what
  std::string fragment;                     // in its message
};

// imu.csv written in the axes `actual` while dataset.yaml still says RFU: the samples the
// reader then holds are C_b_a^T v_b (the RFU vector's components in the other axes).
inline void ImuInOtherAxes(Dataset* d, ImuAxes actual) {
  const Eigen::Matrix3d C_a_b = RfuFromImuAxes(actual).transpose();
  for (ImuSample& s : d->imu) {
    s.dtheta_b_rad = (C_a_b * s.dtheta_b_rad.cast<double>()).cast<SampleScalar>();
    s.dvel_b_mps = (C_a_b * s.dvel_b_mps.cast<double>()).cast<SampleScalar>();
  }
}

inline std::vector<PlausibilityCase> PlausibilityCorpus() {
  return {
      {"dtheta_in_degrees",
       [](Dataset* d) {
         for (ImuSample& s : d->imu) s.dtheta_b_rad = (s.dtheta_b_rad.cast<double>() * kRadToDeg).cast<SampleScalar>();
       },
       "imu_rotation_rate_at_rest", CheckStatus::kError, "dtheta in degrees, not radians?"},
      {"dvel_in_g",
       [](Dataset* d) {
         for (ImuSample& s : d->imu) s.dvel_b_mps = (s.dvel_b_mps.cast<double>() / kStandardGravity_mps2).cast<SampleScalar>();
       },
       "imu_specific_force_at_rest", CheckStatus::kError, "dvel in units of g"},
      {"frd_declared_rfu", [](Dataset* d) { ImuInOtherAxes(d, ImuAxes::kFRD); }, "imu_axes_at_rest", CheckStatus::kError,
       "forward-right-down (FRD) data declared RFU"},
      {"flu_declared_rfu", [](Dataset* d) { ImuInOtherAxes(d, ImuAxes::kFLU); }, "imu_axes_in_motion",
       CheckStatus::kError, "FLU or FRD data declared RFU"},
      {"swapped_beams",
       [](Dataset* d) {
         for (LdvSample& s : d->ldv.samples) std::swap(s.f1_hz, s.f2_hz);
       },
       "ldv_beam_order", CheckStatus::kError, "f1 and f2 swapped?"},
      {"ldv_in_khz",
       [](Dataset* d) {
         for (LdvSample& s : d->ldv.samples) {
           s.f1_hz = static_cast<SampleScalar>(static_cast<double>(s.f1_hz) / 1000.0);
           s.f2_hz = static_cast<SampleScalar>(static_cast<double>(s.f2_hz) / 1000.0);
         }
       },
       "ldv_speed_against_gnss", CheckStatus::kError, "in kHz, not Hz?"},
      {"wrong_wavelength", [](Dataset* d) { d->config.ldv.wavelength_m = 1064e-9; }, "ldv_speed_against_gnss",
       CheckStatus::kError, "532.0 nm would fit"},
      {"wrong_design_tilt", [](Dataset* d) { d->config.ldv.design_tilt_rad = 60.0 * kDegToRad; },
       "ldv_speed_against_gnss", CheckStatus::kError, "design_tilt_deg"},
      {"latitude_wrong_sign",
       [](Dataset* d) {
         for (GnssSample& g : d->gnss) g.lat_rad = -g.lat_rad;
       },
       "earth_rate_direction_at_rest", CheckStatus::kError, "latitude sign wrong"},
      {"heights_in_feet",
       [](Dataset* d) {
         for (GnssSample& g : d->gnss) g.height_m /= 0.3048;
       },
       "gnss_height_units", CheckStatus::kError, "height_m in feet"},
      {"ldv_one_second_late",
       [](Dataset* d) {
         for (LdvSample& s : d->ldv.samples) s.time_s += 1.0;
       },
       "ldv_imu_time_offset", CheckStatus::kError, "time bases are not aligned"},
      {"gnss_one_second_late",
       [](Dataset* d) {
         for (GnssSample& g : d->gnss) g.time_s += 1.0;
       },
       "gnss_ldv_time_offset", CheckStatus::kError, "time bases are not aligned"},
      {"static_window_into_the_drive", [](Dataset* d) { d->config.alignment.static_end_s += 60.0; },
       "static_window_motion", CheckStatus::kError, "the vehicle moves"},
      {"dgps_sigma_optimistic",
       [](Dataset* d) {
         for (GnssSample& g : d->gnss) g.sigma_enu_m /= 5.0;
       },
       "gnss_sigma_at_rest", CheckStatus::kWarning, "sigma optimistic"},
  };
}

}  // namespace ldvcal::test
