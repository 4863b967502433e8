// twip render end to end: the default 1280x720 MP4 with the ghost and a path
// decodes with the asked-for size, rate and duration, and a frame taken out
// of it shows the ghost and the path by colour; bad options are named.
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "../support/shell.h"
#include <nlohmann/json.hpp>

#include "render/image.h"

namespace {

namespace fs = std::filesystem;

using twip::testing::Shell;

class RenderCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("twip_render_cli_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

// The same hue tests as overlay_test.cc (ghost orange, path green), applied
// after H.264 4:2:0 compression.
bool GhostLike(const std::uint8_t* p) { return p[0] > p[1] + 40 && p[1] > p[2] + 40; }
bool PathLike(const std::uint8_t* p) { return p[1] > p[0] + 60 && p[1] > p[2] + 60; }
long Count(const twip::render::Image& img, bool (*pred)(const std::uint8_t*)) {
  long n = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) n += pred(img.at(x, y));
  return n;
}

TEST_F(RenderCliTest, DefaultMp4HasTheSizeRateAndDurationAndShowsGhostAndPath) {
  const fs::path path = dir_ / "path.csv";
  std::ofstream(path) << "t,x,y\n0,0,0\n0.5,0.3,0.05\n1,0.6,0.2\n";
  const fs::path out = dir_ / "out";
  const auto [log, rc] = Shell(std::string(TWIP_EXE) + " render --duration 0.5 --voltage 1,1 --alpha0 1" +
                               " --camera chase --ghost --path '" + path.string() + "' --out '" + out.string() +
                               "'");
  ASSERT_EQ(rc, 0) << log;
  const std::string mp4 = (out / "video.mp4").string();
  const auto [probe, prc] = Shell("ffprobe -v error -count_frames -select_streams v:0 -show_entries "
                                  "stream=codec_name,width,height,r_frame_rate,nb_read_frames "
                                  "-show_entries format=duration -of json '" + mp4 + "'");
  ASSERT_EQ(prc, 0) << probe;
  const nlohmann::json j = nlohmann::json::parse(probe);
  const auto& st = j["streams"][0];
  EXPECT_EQ(st["codec_name"], "h264");
  EXPECT_EQ(st["width"], 1280);
  EXPECT_EQ(st["height"], 720);
  EXPECT_EQ(st["r_frame_rate"], "30/1");
  EXPECT_EQ(st["nb_read_frames"], "15");
  EXPECT_DOUBLE_EQ(std::stod(j["format"]["duration"].get<std::string>()), 0.5);
  const nlohmann::json meta = nlohmann::json::parse(std::ifstream(out / "render.json"));
  EXPECT_EQ(meta["frames"], 15);

  // Frame 6 (t = 0.2 s) out of the MP4, as a PNG.
  const std::string png = (dir_ / "frame6.png").string();
  const auto [x, xrc] = Shell("ffmpeg -v error -y -i '" + mp4 + "' -vf 'select=eq(n\\,6)' -frames:v 1 '" + png + "'");
  ASSERT_EQ(xrc, 0) << x;
  const twip::render::Image img = twip::render::ReadPng(png);
  ASSERT_EQ(img.width, 1280);
  // The ghost's shell around the robot and the path's line: a few hundred
  // pixels each at least (the robot spans about 100 x 200 px in the chase view).
  EXPECT_GT(Count(img, GhostLike), 500);
  EXPECT_GT(Count(img, PathLike), 200);
}

bool TargetLike(const std::uint8_t* p) { return p[0] > p[1] + 80 && p[2] > p[1] + 40; }

nlohmann::json Probe(const std::string& mp4) {
  const auto [probe, rc] = Shell("ffprobe -v error -count_frames -select_streams v:0 -show_entries "
                                 "stream=codec_name,width,height,r_frame_rate,nb_read_frames "
                                 "-show_entries format=duration -of json '" + mp4 + "'");
  EXPECT_EQ(rc, 0) << probe;
  return rc == 0 ? nlohmann::json::parse(probe) : nlohmann::json{};
}

// The demo's closed loop (scripts/demo.sh: scenarios/setpoint_0p3m.json, the
// set point sent at 3 s), cut to 4 s: twip run --video writes run.mp4 of the
// asked-for size, rate and duration, whose frame after the set point shows
// the ghost, the path and the target by colour, and report.md with its
// plots; twip render --run renders it again side by side.
TEST_F(RenderCliTest, DemoRunVideoAndReport) {
  nlohmann::json demo = nlohmann::json::parse(std::ifstream(std::string(TWIP_MJCF_DIR) +
                                                             "/../scenarios/setpoint_0p3m.json"));
  demo["duration"] = 4.0;
  demo["settle_time"] = 2.0;
  demo["model"] = std::string(TWIP_MJCF_DIR) + "/scene.xml";
  const std::string scenario = (dir_ / "demo_4s.json").string();
  std::ofstream(scenario) << demo.dump(2);
  const fs::path out = dir_ / "run";
  const auto [log, rc] = Shell(std::string(TWIP_EXE) + " run --scenario '" + scenario + "' --out '" +
                               out.string() + "' --video --width 480 --height 272 --fps 15");
  ASSERT_EQ(rc, 0) << log;
  const nlohmann::json j = Probe((out / "run.mp4").string());
  const auto& st = j["streams"][0];
  EXPECT_EQ(st["codec_name"], "h264");
  EXPECT_EQ(st["width"], 480);
  EXPECT_EQ(st["height"], 272);
  EXPECT_EQ(st["r_frame_rate"], "15/1");
  EXPECT_EQ(st["nb_read_frames"], "60");
  EXPECT_DOUBLE_EQ(std::stod(j["format"]["duration"].get<std::string>()), 4.0);
  // Frame 54 (t = 3.6 s): driving to the set point.
  const std::string png = (dir_ / "frame54.png").string();
  const auto [x, xrc] = Shell("ffmpeg -v error -y -i '" + (out / "run.mp4").string() +
                              "' -vf 'select=eq(n\\,54)' -frames:v 1 '" + png + "'");
  ASSERT_EQ(xrc, 0) << x;
  const twip::render::Image img = twip::render::ReadPng(png);
  EXPECT_GT(Count(img, GhostLike), 100);
  EXPECT_GT(Count(img, PathLike), 50);
  EXPECT_GT(Count(img, TargetLike), 20);
  // The report and every plot it names.
  std::ifstream report(out / "report.md");
  ASSERT_TRUE(report) << log;
  const std::string text((std::istreambuf_iterator<char>(report)), std::istreambuf_iterator<char>());
  for (const char* plot : {"states", "errors", "inputs", "governor", "estimation", "delays", "power"}) {
    EXPECT_NE(text.find(std::string("plots/") + plot + ".png"), std::string::npos) << plot;
    EXPECT_GT(fs::file_size(out / "plots" / (std::string(plot) + ".png")), 10000u) << plot;
  }
  EXPECT_NE(text.find("[run.mp4](run.mp4)"), std::string::npos);

  // Side by side from the log: chase left, top right, one frame size; by
  // default into DIR/render/, the live DIR/run.mp4 left as it was.
  const auto live_size = fs::file_size(out / "run.mp4");
  const auto [slog, src] = Shell(std::string(TWIP_EXE) + " render --run '" + out.string() +
                                 "' --side-camera top --width 320 --height 120 --fps 2");
  ASSERT_EQ(src, 0) << slog;
  const nlohmann::json s = Probe((out / "render" / "run.mp4").string());
  EXPECT_EQ(s["streams"][0]["width"], 320);
  EXPECT_EQ(s["streams"][0]["nb_read_frames"], "8");
  EXPECT_EQ(fs::file_size(out / "run.mp4"), live_size);
}

TEST_F(RenderCliTest, BadOptionsAreNamed) {
  const std::string exe = TWIP_EXE;
  const std::string out = (dir_ / "bad").string();
  {
    const auto [log, rc] = Shell(exe + " render --duration 0.1 --camera front --out '" + out + "'");
    EXPECT_EQ(rc, 1) << log;
    EXPECT_NE(log.find("camera 'front' is not in the model (cameras: chase, side, top)"), std::string::npos) << log;
  }
  {
    const auto [log, rc] = Shell(exe + " render --duration 0.1 --width 641 --out '" + out + "'");
    EXPECT_NE(rc, 0) << log;
    EXPECT_NE(log.find("must be even"), std::string::npos) << log;
  }
  {
    const auto [log, rc] = Shell(exe + " render --duration 0.1 --voltage 1 --out '" + out + "'");
    EXPECT_NE(rc, 0) << log;
    EXPECT_NE(log.find("--voltage"), std::string::npos) << log;
  }
  {
    fs::create_directories(dir_ / "empty");
    const auto [log, rc] = Shell(exe + " report '" + (dir_ / "empty").string() + "'");
    EXPECT_EQ(rc, 1) << log;
    EXPECT_NE(log.find("empty/summary.json: missing"), std::string::npos) << log;
  }
  {
    const auto [log, rc] = Shell(exe + " render --run /nonexistent/run");
    EXPECT_EQ(rc, 1) << log;
    EXPECT_NE(log.find("/nonexistent/run/trace.json: cannot read it"), std::string::npos) << log;
  }
  {
    const auto [log, rc] = Shell(exe + " render --duration 0.1 --path /nonexistent.csv --out '" + out + "'");
    EXPECT_EQ(rc, 1) << log;
    EXPECT_NE(log.find("/nonexistent.csv: cannot open the path file"), std::string::npos) << log;
  }
  {  // a robot section that is out of range is named as in `twip run`
    const fs::path sc = dir_ / "heavy.json";
    std::ofstream(sc) << R"({"version": 1, "duration": 1, "robot": {"body.mass": -1}})";
    const auto [log, rc] = Shell(exe + " render --duration 0.1 --robot '" + sc.string() + "' --out '" + out + "'");
    EXPECT_EQ(rc, 1) << log;
    EXPECT_NE(log.find("heavy.json: field 'robot.body.mass'"), std::string::npos) << log;
  }
}

// --robot renders another robot: a larger wheel shows in the frame (the
// PNG of the same instant differs from the nominal robot's), and the run's
// render.json names the scenario the robot came from.
TEST_F(RenderCliTest, RobotSectionSetsTheRenderedRobot) {
  const std::string exe = TWIP_EXE;
  const fs::path sc = dir_ / "big_wheels.json";
  std::ofstream(sc) << R"({"version": 1, "duration": 1, "robot": {"wheel.radius": 0.04}})";
  const std::string common = " render --duration 0.1 --fps 10 --width 160 --height 120 --png --no-mp4 --ghost";
  const auto [a_log, a_rc] = Shell(exe + common + " --out '" + (dir_ / "nominal").string() + "'");
  ASSERT_EQ(a_rc, 0) << a_log;
  const auto [b_log, b_rc] =
      Shell(exe + common + " --robot '" + sc.string() + "' --out '" + (dir_ / "big").string() + "'");
  ASSERT_EQ(b_rc, 0) << b_log;
  const twip::render::Image x = twip::render::ReadPng((dir_ / "nominal" / "frames" / "frame_00000.png").string());
  const twip::render::Image y = twip::render::ReadPng((dir_ / "big" / "frames" / "frame_00000.png").string());
  EXPECT_FALSE(x.rgb == y.rgb);
  std::ifstream in(dir_ / "big" / "render.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["robot"], sc.string());
}

}  // namespace
