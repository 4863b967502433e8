// Scenario files (docs/scenarios.md) and the `twip sensors` run: validation
// errors name the file and the field; a run writes the documented streams;
// same seed, same bytes; different seed, different errors.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "sim/scenario.h"
#include "sim/sensor_run.h"

namespace twip::sim {
namespace {

const std::string kMjcf = TWIP_MJCF_DIR;
const std::string kScene = kMjcf + "/scene.xml";

Scenario Parse(const std::string& text) { return ParseScenario(text, "s.json", kScene, kMjcf); }

std::string ErrorOf(const std::string& text) {
  try {
    Parse(text);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

TEST(Scenario, DefaultsAndFields) {
  const Scenario s = Parse(R"({"duration": 2, "seed": 5,
      "input": {"voltages": [[0, 1, 1], [0.5, 2, -1]]},
      "robot_clock": {"ppm": -30},
      "tracker": {"noise_theta_deg": 1.0, "marker": [0, 0, 0.1]},
      "link": {"drop_probability": 0.05, "seed": 9}})");
  EXPECT_EQ(s.model, kScene);
  EXPECT_EQ(s.duration, 2);
  EXPECT_EQ(s.sensor_seed, 5u);
  EXPECT_EQ(s.link.seed, 9u);
  EXPECT_NE(s.tracker.seed, s.seed);  // derived from the master seed
  EXPECT_EQ(s.clock.ppm, -30);
  EXPECT_NEAR(s.tracker.noise_theta, M_PI / 180, 1e-15);
  EXPECT_EQ(s.tracker.sample_time, 0.020006);  // thesis 7.6.1 default
  EXPECT_EQ(s.tracker.offset, 1000);
  EXPECT_EQ(s.VoltagesAt(0.2).u_R, 1);
  EXPECT_EQ(s.VoltagesAt(0.7).u_L, -1);
  // A model name without a directory is looked up in mjcf/.
  EXPECT_EQ(Parse(R"({"duration": 1, "model": "scene_fast.xml"})").model,
            (std::filesystem::path(kMjcf) / "scene_fast.xml").string());
}

TEST(Scenario, ErrorsNameTheFileAndTheField) {
  const std::pair<const char*, const char*> cases[] = {
      {R"({"seed": 1})", "s.json: field 'duration' is required"},
      {R"({"duration": -1})", "s.json: field 'duration' must lie in (0"},
      {R"({"duration": 1, "link": {"hold_shape": 0}})", "field 'link.hold_shape' must lie in (0"},
      {R"({"duration": 1, "link": {"hold_mean": "x"}})", "field 'link.hold_mean' must be a number"},
      {R"({"duration": 1, "tracker": {"nosie_xy": 1}})", "field 'tracker.nosie_xy' is not known here"},
      {R"({"duration": 1, "input": {"voltages": [[0, 1, 9]]}})", "field 'input.voltages[0][2]' must lie in"},
      {R"({"duration": 1, "input": {"voltages": [[0.1, 1, 1]]}})", "field 'input.voltages[0]' must start at t = 0"},
      {R"({"duration": 1, "seed": -3})", "field 'seed' must be a non-negative integer"},
      {R"({"duration": 1, "model": "nothere.xml"})", "field 'model' names 'nothere.xml'"},
      {R"({"duration": 1, "version": 2})", "field 'version' must be 1"},
      {R"({"duration": 1,})", "s.json: not valid JSON"},
      {R"({"duration": 1, "duration": 2})", "s.json: field 'duration' is given twice in one object"},
      {R"({"duration": 1, "link": {"seed": 1, "baud": 9600, "seed": 2}})", "field 'link.seed' is given twice"},
      {R"({"duration": 3, "tracker": {"sample_time": 1e-6}})", "field 'tracker.sample_time' must lie in [0.001, 1] s"},
      {R"({"duration": 3, "robot_clock": {"period": 1e-5}})", "field 'robot_clock.period' must lie in [0.001, 0.1] s"},
  };
  for (const auto& [text, expected] : cases) {
    const std::string e = ErrorOf(text);
    EXPECT_NE(e.find(expected), std::string::npos) << "got '" << e << "' for " << text;
  }
}

// Inputs that crashed the reader or escaped it with another exception
// (found by reasoning beside the fuzzer of fuzz/scenario.cc, docs/reliability.md):
// a ScenarioError that names the file now.
TEST(Scenario, DeepNestingAndUnusableNamesAreScenarioErrors) {
  // A million '[': printing or copying the value overflowed the stack (SIGSEGV).
  const std::string deep = std::string(1000000, '[') + std::string(1000000, ']');
  EXPECT_NE(ErrorOf(R"({"duration": 1, "seed": )" + deep + "}").find(
                "s.json: objects and lists nest deeper than 32 levels"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"duration": 1, "tracker": {"marker": )" + deep + "}}").find(
                "s.json: objects and lists nest deeper than 32 levels"),
            std::string::npos);
  // 32 levels (the top object and 31 lists) still parse, to the field's own error.
  const std::string d31 = std::string(31, '[') + std::string(31, ']');
  EXPECT_NE(ErrorOf(R"({"duration": 1, "seed": )" + d31 + "}").find("field 'seed' must be"),
            std::string::npos);
  // A number beyond double: nlohmann::json's out_of_range escaped the reader
  // (found by fuzz/scenario.cc).
  EXPECT_NE(ErrorOf(R"({"duration": 3E750})").find("s.json: not valid JSON"), std::string::npos);
  // A model name longer than the system's file names: std::filesystem_error
  // ("File name too long") escaped the reader before.
  const std::string name(300, 'a');
  EXPECT_NE(ErrorOf(R"({"duration": 1, "model": ")" + name + R"("})").find(
                "s.json: field 'model' names '" + name + "', found neither"),
            std::string::npos);
}

std::string ReadAll(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string Ground(int seed) {
  return R"({"model": "scene_ground.xml", "duration": 3, "seed": )" + std::to_string(seed) +
         R"(, "start": {"keyframe": "lying"},
             "input": {"voltages": [[0, 0, 0], [0.3, 3, 2.5]]},
             "robot_clock": {"ppm": 30}, "link": {"drop_probability": 0.02}})";
}

TEST(SensorRun, WritesStreamsWithGroundTruthReproducibly) {
  namespace fs = std::filesystem;
  const fs::path base = fs::temp_directory_path() / ("twip_sensor_run_" + std::to_string(::getpid()));
  const auto a = RunSensorScenario(Parse(Ground(3)), (base / "a").string());
  const auto b = RunSensorScenario(Parse(Ground(3)), (base / "b").string());
  const auto c = RunSensorScenario(Parse(Ground(4)), (base / "c").string());
  // Ticks of 4.99985 ms (5 ms at +30 ppm) up to the last physics instant read,
  // 2.999 s: ticks 0 .. 599.
  EXPECT_EQ(a.ticks, 600u);
  // Images every 20.006 ms: 150 in [0, 3 s).
  EXPECT_EQ(a.images, 150u);
  EXPECT_GT(a.packets_received, 100u);
  EXPECT_LE(a.packets_received + a.packets_lost, a.images);  // the last ones are still in flight
  for (const char* f : {"sensors.csv", "tracker.csv", "packets.csv", "serial.bin", "serial.csv", "summary.json"}) {
    EXPECT_TRUE(fs::exists(base / "a" / f)) << f;
    EXPECT_EQ(ReadAll(base / "a" / f), ReadAll(base / "b" / f)) << f << " differs for the same seed";
  }
  EXPECT_NE(ReadAll(base / "a" / "serial.bin"), ReadAll(base / "c" / "serial.bin"));
  // Different seed, different sensor errors.
  const auto ja = nlohmann::json::parse(ReadAll(base / "a" / "summary.json"));
  const auto jc = nlohmann::json::parse(ReadAll(base / "c" / "summary.json"));
  EXPECT_NE(ja["sensors"]["accelerometer"]["M"], jc["sensors"]["accelerometer"]["M"]);
  EXPECT_NE(ja["sensors"]["encoder_R"]["radius_error"], jc["sensors"]["encoder_R"]["radius_error"]);
  // The header documented in docs/scenarios.md.
  std::ifstream s(base / "a" / "sensors.csv");
  std::string header;
  std::getline(s, header);
  EXPECT_EQ(header,
            "tick,t_tick,t,acc_x,acc_y,acc_z,gyro_x,gyro_y,gyro_z,enc_R,enc_L,"
            "f_x,f_y,f_z,w_x,w_y,w_z,phi_R,phi_L,x,y,theta,alpha,u_R,u_L");
  // The bytes on the line are the frames (23 bytes each; the run may end
  // inside one).
  const size_t n = ReadAll(base / "a" / "serial.bin").size();
  EXPECT_GE(n, 23 * a.packets_received);
  EXPECT_LT(n, 23 * (a.packets_received + 1));
  fs::remove_all(base);
}

}  // namespace
}  // namespace twip::sim
