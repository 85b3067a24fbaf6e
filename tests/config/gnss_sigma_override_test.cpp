// The DGPS sigma keys of `calibrate --config` say the truth (issue #14 item 5): where each
// applies on a dataset's fixes, what it does to them, and the echo and warning that say so.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <map>
#include <string>

#include "ldvcal/config/calibrate_config.h"
#include "ldvcal/core/error.h"

namespace ldvcal {
namespace {

using ::testing::HasSubstr;

Dataset Fixes(bool per_fix) {
  Dataset d;
  d.gnss_path = "drive/gnss.csv";
  d.gnss_sigma_per_fix = per_fix;
  d.gnss.resize(4);
  d.gnss[0].sigma_enu_m = Eigen::Vector3d(0.01, 0.01, 0.02);  // an optimistic receiver
  d.gnss[1].sigma_enu_m = Eigen::Vector3d(0.5, 0.5, 0.8);
  d.gnss[2].sigma_enu_m = Eigen::Vector3d(0.04, 0.2, 0.3);
  d.gnss[3].sigma_enu_m = Eigen::Vector3d(1.0, 1.0, 1.0);
  return d;
}

std::map<std::string, ConfigEntry> ByKey(const std::vector<ConfigEntry>& entries) {
  std::map<std::string, ConfigEntry> map;
  for (const ConfigEntry& e : entries) map[e.key] = e;
  return map;
}

TEST(GnssSigmaOverrides, FloorRaisesEachAxisAfterTheScale) {
  const CalibrateConfig c =
      ParseCalibrateConfig("noise:\n  gnss_sigma_scale: 2\n  gnss_sigma_floor_enu_m: [0.05, 0.1, 0.1]\n", "c.yaml");
  ASSERT_TRUE(c.overrides.gnss_sigma_floor_enu_m.has_value());
  Dataset d = Fixes(true);
  EXPECT_EQ(GnssSigmaOverrideEffectOn(c.overrides, d).raised_by_floor, 1u);  // fix 0 only
  ApplyDataOverrides(c.overrides, &d);
  EXPECT_EQ(d.gnss[0].sigma_enu_m, Eigen::Vector3d(0.05, 0.1, 0.1));   // 0.02/0.02/0.04 raised
  EXPECT_EQ(d.gnss[1].sigma_enu_m, Eigen::Vector3d(1.0, 1.0, 1.6));    // scaled only
  EXPECT_EQ(d.gnss[2].sigma_enu_m, Eigen::Vector3d(0.08, 0.4, 0.6));   // scaled only (0.08 > 0.05)
}

TEST(GnssSigmaOverrides, TotalSigmaAppliesOnlyWhereTheFileHasNoSigmaColumns) {
  const CalibrateConfig c = ParseCalibrateConfig("noise:\n  gnss_sigma_enu_m: [10, 10, 16]\n", "c.yaml");
  Dataset with = Fixes(true), without = Fixes(false);
  const Dataset before = with;
  ApplyDataOverrides(c.overrides, &with);
  for (size_t i = 0; i < with.gnss.size(); ++i) EXPECT_EQ(with.gnss[i].sigma_enu_m, before.gnss[i].sigma_enu_m);
  ApplyDataOverrides(c.overrides, &without);
  for (const GnssSample& g : without.gnss) EXPECT_EQ(g.sigma_enu_m, Eigen::Vector3d(10, 10, 16));

  const auto echo_with = ByKey(DescribeCalibrateConfig(c, Fixes(true)));
  EXPECT_EQ(echo_with.at("noise.gnss_sigma_enu_m").value, "[10, 10, 16]");
  EXPECT_THAT(echo_with.at("noise.gnss_sigma_enu_m").origin,
              HasSubstr("config, NOT APPLIED: drive/gnss.csv has per-fix sigma columns"));
  const std::vector<std::string> warnings = NotAppliedConfigKeys(c, Fixes(true));
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_THAT(warnings[0], HasSubstr("c.yaml: noise.gnss_sigma_enu_m not applied: drive/gnss.csv"));

  const auto echo_without = ByKey(DescribeCalibrateConfig(c, Fixes(false)));
  EXPECT_EQ(echo_without.at("noise.gnss_sigma_enu_m").origin,
            "config, applied to all 4 fixes (drive/gnss.csv has no sigma columns)");
  EXPECT_TRUE(NotAppliedConfigKeys(c, Fixes(false)).empty());
}

TEST(GnssSigmaOverrides, EchoSaysWhereScaleAndFloorApplied) {
  const CalibrateConfig none = ParseCalibrateConfig("", "c.yaml");
  const auto defaults = ByKey(DescribeCalibrateConfig(none, Fixes(true)));
  EXPECT_EQ(defaults.at("noise.gnss_sigma_floor_enu_m").value, "none");
  EXPECT_EQ(defaults.at("noise.gnss_sigma_floor_enu_m").origin, "default");
  EXPECT_EQ(defaults.at("noise.gnss_sigma_floor_enu_m").unit, "m");
  const CalibrateConfig c =
      ParseCalibrateConfig("noise:\n  gnss_sigma_scale: 3\n  gnss_sigma_floor_enu_m: [0.05, 0.05, 0.1]\n", "c.yaml");
  const auto map = ByKey(DescribeCalibrateConfig(c, Fixes(true)));
  EXPECT_EQ(map.at("noise.gnss_sigma_scale").origin, "config, applied to all 4 fixes");
  EXPECT_EQ(map.at("noise.gnss_sigma_floor_enu_m").value, "[0.05, 0.05, 0.1]");
  EXPECT_EQ(map.at("noise.gnss_sigma_floor_enu_m").origin, "config, raised 1 of 4 fixes");  // 0.03/0.03/0.06
}

TEST(GnssSigmaOverrides, FloorMustBePositive) {
  try {
    ParseCalibrateConfig("noise:\n  gnss_sigma_floor_enu_m: [0.05, 0, 0.1]\n", "c.yaml");
    FAIL() << "accepted a zero floor";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "c.yaml:2: noise.gnss_sigma_floor_enu_m[1] must be in (0, inf), found 0");
  }
}

}  // namespace
}  // namespace ldvcal
