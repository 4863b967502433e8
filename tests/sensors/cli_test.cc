// `twip sensors` and `twip delays` from the outside: files, --seed, errors.
#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "../support/shell.h"
#include <nlohmann/json.hpp>

namespace {

using Result = twip::testing::CommandResult;
using twip::testing::RunTwip;

std::string Dir(const std::string& name) { return ::testing::TempDir() + "twip_sensors_" + name; }
std::string Read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}
const std::string kScenario = std::string(TWIP_SOURCE_DIR) + "/tests/sensors/scenarios/ground_drive.json";

TEST(TwipSensorsCli, WritesStreamsAndHonoursTheSeed) {
  const Result a = RunTwip("sensors --scenario " + kScenario + " --csv " + Dir("a"));
  ASSERT_EQ(a.status, 0) << a.output;
  const Result b = RunTwip("sensors --scenario " + kScenario + " --csv " + Dir("b") + " --seed 42");
  ASSERT_EQ(b.status, 0) << b.output;
  const Result c = RunTwip("sensors --scenario " + kScenario + " --csv " + Dir("c") + " --seed 43");
  ASSERT_EQ(c.status, 0) << c.output;
  // The file's seed is 42: --seed 42 gives the same bytes, 43 others.
  EXPECT_EQ(Read(Dir("a") + "/serial.bin"), Read(Dir("b") + "/serial.bin"));
  EXPECT_EQ(Read(Dir("a") + "/sensors.csv"), Read(Dir("b") + "/sensors.csv"));
  EXPECT_NE(Read(Dir("a") + "/sensors.csv"), Read(Dir("c") + "/sensors.csv"));
  const auto j = nlohmann::json::parse(Read(Dir("a") + "/summary.json"));
  EXPECT_EQ(j["seeds"]["master"], 42);
  EXPECT_EQ(j["counts"]["ticks"], 2000);  // 10 s of 5 ms ticks (+25 ppm)
}

TEST(TwipSensorsCli, BadScenarioNamesFileAndField) {
  const std::string bad = Dir("bad.json");
  std::ofstream(bad) << R"({"duration": 1, "link": {"hold_shape": -2}})";
  const Result r = RunTwip("sensors --scenario " + bad + " --csv " + Dir("x"));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find(bad + ": field 'link.hold_shape'"), std::string::npos) << r.output;
}

TEST(TwipDelaysCli, WritesDelaysDistributionAndStatistics) {
  const Result r = RunTwip("delays --duration 300 --csv " + Dir("delays"));
  ASSERT_EQ(r.status, 0) << r.output;
  const auto j = nlohmann::json::parse(Read(Dir("delays") + "/delays.json"));
  EXPECT_LT(j["ljung_box"]["p"].get<double>(), 1e-10);
  EXPECT_GT(j["gamma_fit"]["shape"].get<double>(), 1);
  std::ifstream h(Dir("delays") + "/distribution.csv");
  std::string header;
  std::getline(h, header);
  EXPECT_EQ(header, "delay,pdf,cdf,gamma_pdf,gamma_cdf,lognormal_pdf,lognormal_cdf");
  std::ifstream d(Dir("delays") + "/delays.csv");
  std::getline(d, header);
  EXPECT_EQ(header, "t_image,delay,delay_tick,burst_position,iid_gamma");
}

}  // namespace
