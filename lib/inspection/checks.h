#pragma once
// Internal to lib/inspection: the data of a dataset as the checks see them (the IMU, LDV and
// DGPS averaged onto one time grid, the DGPS in a local ENU frame, the rest window), and the
// checks themselves, one function per group (one .cpp each). inspect.cpp runs them in order.

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "ldvcal/inspection/check_result.h"
#include "ldvcal/inspection/inspect.h"
#include "ldvcal/io/dataset.h"

namespace ldvcal::inspection {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Context {
  const Dataset* dataset = nullptr;
  InspectionFiles files;  // gnss resolved from Dataset::gnss_path

  // Median sample intervals, s (NaN for a sensor with fewer than two samples).
  double imu_period_s = kNaN;
  double ldv_period_s = kNaN;
  double gnss_period_s = kNaN;

  // DGPS in the local ENU frame at the first fix, m; latitude and height for the Earth model
  // (median of the fixes in the rest window, else of all fixes).
  std::vector<Eigen::Vector3d> gnss_enu_m;
  double lat_rad = 0.0;
  double height_m = 0.0;

  // The rest window: dataset.yaml's alignment window, clipped to the IMU data and cut before
  // the first LDV Doppler signal in it (a window that holds motion is reported by the static
  // window check; the at-rest checks look only at its still part).
  bool has_rest = false;
  double rest_start_s = 0.0;
  double rest_end_s = 0.0;
  Eigen::Vector3d rest_omega_b_radps = Eigen::Vector3d::Zero();  // mean rotation rate
  Eigen::Vector3d rest_f_b_mps2 = Eigen::Vector3d::Zero();       // mean specific force
  double first_ldv_signal_in_window_s = kNaN;                    // NaN: none
  double window_ldv_signal_fraction = 0.0;                       // of the LDV rows in the window

  // The grid: bin k covers [t0 + k dt, t0 + (k+1) dt).
  double grid_t0_s = 0.0;
  double grid_dt_s = 0.05;
  int grid_size = 0;
  std::vector<Eigen::Vector3d> omega_b_radps;  // mean IMU rate in the bin (NaN: no IMU)
  std::vector<Eigen::Vector3d> f_b_mps2;       // mean specific force in the bin
  std::vector<double> ldv_speed_mps;           // mean LDV speed of the usable samples (NaN: none)
  std::vector<double> ldv_pitch_rad;           // mean Janus pitch term, eq. 10 (NaN: none)
  std::vector<int> ldv_rows;                   // LDV rows in the bin
  std::vector<int> ldv_usable;                 // ... of which both beams have a signal
  std::vector<Eigen::Vector3d> gnss_v_enu_mps; // DGPS velocity interpolated (NaN: none)
  // The DGPS horizontal speed over a longer window, for telling motion from standing.
  std::vector<double> gnss_moving_speed_mps;
  double moving_threshold_mps = 1.0;

  double GridTime(int k) const { return grid_t0_s + (k + 0.5) * grid_dt_s; }
  int GridIndex(double t) const;  // may be outside [0, grid_size)
  double GnssSpeed(int k) const { return gnss_v_enu_mps[k].norm(); }  // NaN propagates
  bool Moving(int k) const;  // the long-window DGPS speed above moving_threshold_mps
};

Context BuildContext(const Dataset& dataset, const InspectionFiles& files);

// Helpers shared by the checks.
std::string Format(const char* format, ...) __attribute__((format(printf, 1, 2)));
double Median(std::vector<double> values);  // NaN for none
double RobustSigma(std::vector<double> values);  // 1.4826 * median absolute deviation
std::string LatitudeText(double lat_rad);  // "28.2 N"
std::string Times(double ratio);            // "58x", "1.002x"
CheckResult Make(const std::string& name, CheckStatus status, const std::string& file, const std::string& message,
                 std::vector<CheckValue> values = {});
// Centred moving average of width `bins` over the finite values (NaN where none).
std::vector<double> MovingAverage(const std::vector<double>& x, int bins);

// The checks, in the order they run.
void CheckCoverage(const Context& c, std::vector<CheckResult>* out);
void CheckStaticWindowMotion(const Context& c, std::vector<CheckResult>* out);
void CheckAtRest(const Context& c, std::vector<CheckResult>* out);
void CheckImuInMotion(const Context& c, std::vector<CheckResult>* out);
void CheckLdv(const Context& c, std::vector<CheckResult>* out);
void CheckTimeOffsets(const Context& c, std::vector<CheckResult>* out);
void CheckGnss(const Context& c, std::vector<CheckResult>* out);
void CheckStopsAgainstWindow(const Context& c, std::vector<CheckResult>* out);

}  // namespace ldvcal::inspection
