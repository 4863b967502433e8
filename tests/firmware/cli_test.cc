// `twip demo` and `twip bench-loop` from the outside (issue 7).
#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "../support/shell.h"
#include <nlohmann/json.hpp>

namespace {

using Result = twip::testing::CommandResult;
using twip::testing::RunTwip;

// The default maneuver: the 2 m square of set points through the firmware.
TEST(FirmwareCli, DemoDrivesTheSquareAndWritesItsRun) {
  const std::string dir = ::testing::TempDir() + "twip_demo";
  const Result r = RunTwip("demo --no-report --out " + dir);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("no fall"), std::string::npos) << r.output;
  std::ifstream in(dir + "/summary.json");
  ASSERT_TRUE(in) << "no summary.json";
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_FALSE(j["fell"].get<bool>());
  // Back at (2, 0): inside the guidance's near radius R = 0.1 m (5.3), where
  // a sideways offset is not driven out (e_d = cos(phi) Delta_d, (5.13)).
  constexpr double kNearRadius = 0.1;  // [m]
  EXPECT_LT(j["setpoint_final_error_m"].get<double>(), kNearRadius);
  // The hold metrics start settle_time (3 s) after the last set point (27 s)
  // and measure the distance from it: at most the 2 m of the last leg.
  EXPECT_EQ(j["hold_from_s"].get<double>(), 30.0);
  EXPECT_LT(j["hold"]["max_m"].get<double>(), 2.0);
  EXPECT_GT(j["estimator"]["cqlkf_counters"]["applied"].get<int>(), 1500);  // 40 s at 20 ms
  EXPECT_TRUE(std::ifstream(dir + "/run.csv").good());
  EXPECT_TRUE(std::ifstream(dir + "/telemetry.csv").good());
}

TEST(FirmwareCli, BenchLoopReportsAMedianAndRejectsBadRepeats) {
  const Result r = RunTwip("bench-loop --repeats 1");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("median"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("x real time"), std::string::npos);
  const Result bad = RunTwip("bench-loop --repeats 0");
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.output.find("--repeats"), std::string::npos) << bad.output;
}

}  // namespace
