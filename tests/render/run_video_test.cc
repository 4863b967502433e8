// The video of a closed-loop run: the frames rendered live (an observer of
// RunClosedLoop) and the frames rendered later from the run's trace are the
// same pixels; the trace reads back to the numbers written; the overlays of a
// run (ghost, estimate, tracker poses, path, target) are in its frames.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "render/image.h"
#include "render/renderer.h"
#include "render/run_video.h"
#include "sim/run.h"
#include "sim/run_trace.h"
#include "tests/render/render_test_util.h"
#include "tests/twin/mujoco_fixture.h"

namespace twip::testing {
namespace {

namespace fs = std::filesystem;

// 0.6 s from 2 deg, a set point 0.3 m ahead sent at 0.1 s: the robot drives,
// the tracker's packets arrive from about 0.07 s on.
constexpr const char* kScenario = R"({
  "version": 1, "model": "scene.xml", "duration": 0.6, "seed": 3,
  "start": {"alpha_deg": 2}, "mode": "balancing", "settle_time": 0.1,
  "setpoints": [[0.1, 0.3, 0.0, 0.0]]
})";

class RunVideoTest : public MuJoCoTest {
 protected:
  void SetUp() override {
    MuJoCoTest::SetUp();
    dir_ = fs::temp_directory_path() / ("twip_run_video_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
  }
  void TearDown() override {
    if (!std::getenv("TWIP_KEEP_TEST_OUTPUT")) fs::remove_all(dir_);
    MuJoCoTest::TearDown();
  }
  static render::RunVideoOptions Options(const fs::path& out) {
    render::RunVideoOptions o;
    o.recorder.dir = out.string();
    o.recorder.mp4 = false;
    o.recorder.png = true;
    o.recorder.video.width = 160;
    o.recorder.video.height = 120;
    o.recorder.video.fps = 10;
    o.ghost_resync = 0.3;  // one restart within the run, replayed too
    return o;
  }
  fs::path dir_;
};

TEST_F(RunVideoTest, FramesRenderedLiveAndFromTheTraceAreTheSamePixels) {
  const sim::RunScenario rs = sim::ParseRunScenario(kScenario, "inline.json", Mjcf("scene.xml"), TWIP_MJCF_DIR);
  render::LiveRunVideo live(Options(dir_ / "live"));
  const sim::RunSummary sum = sim::RunClosedLoop(rs, (dir_ / "run").string(), {&live});
  const render::RecordingSummary a = live.summary();
  const render::RecordingSummary b = render::RenderRunLog((dir_ / "run").string(), Options(dir_ / "log"));
  ASSERT_EQ(a.frames, 6);  // 0.6 s at 10 fps
  ASSERT_EQ(b.frames, a.frames);
  EXPECT_EQ(a.state_times, b.state_times);
  long differing_neighbours = 0;
  render::Image previous;
  for (long k = 0; k < a.frames; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%05ld.png", k);
    const render::Image x = render::ReadPng((dir_ / "live" / "frames" / name).string());
    const render::Image y = render::ReadPng((dir_ / "log" / "frames" / name).string());
    ASSERT_EQ(x.width, 160);
    ASSERT_EQ(y.height, 120);
    EXPECT_TRUE(x.rgb == y.rgb) << "frame " << k << " differs between live and log";
    if (k > 0 && x.rgb != previous.rgb) ++differing_neighbours;
    previous = x;
  }
  // Not a still: the robot drives, so consecutive frames differ.
  EXPECT_EQ(differing_neighbours, a.frames - 1);
  // Watching does not change the run: without the video, the same logs.
  sim::RunClosedLoop(rs, (dir_ / "plain").string());
  for (const char* f : {"run.csv", "trace.csv", "tracker.csv", "telemetry.csv"}) {
    std::ifstream x(dir_ / "run" / f), y(dir_ / "plain" / f);
    std::stringstream sx, sy;
    sx << x.rdbuf();
    sy << y.rdbuf();
    EXPECT_FALSE(sx.str().empty()) << f;
    EXPECT_TRUE(sx.str() == sy.str()) << f << " differs with the live video";
  }

  // The trace has a row per tick, at full precision: its last row is the
  // twin's last tick state, read back to the bit from text.
  const sim::TraceHeader h = sim::ReadTraceHeader((dir_ / "run").string());
  const std::vector<sim::TraceRow> rows = sim::ReadTrace((dir_ / "run").string(), h);
  EXPECT_EQ(rows.size(), sum.ticks);
  EXPECT_EQ(h.nq, 7);
  ASSERT_EQ(h.path.size(), 2u);
  EXPECT_EQ(h.path[1].x, 0.3);
  EXPECT_EQ(h.path[1].t, 0.1);
  for (size_t i = 1; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].tick, rows[i - 1].tick + 1);
    ASSERT_GT(rows[i].t, rows[i - 1].t);
  }
  // The set point reached the firmware: mode 2 (set point) by the end.
  EXPECT_EQ(rows.back().mode, 2);
  EXPECT_NEAR(rows.back().sp_x, 0.3, 1e-6);

  // Tracker: every arrival after its image, delays of tens of ms (docs/protocol.md: 8 ms
  // latency + a hold time of about 57 ms + radio), none after the end of the run.
  const std::vector<sim::TrackerRecord> tr = sim::ReadTrackerLog((dir_ / "run").string());
  EXPECT_EQ(tr.size(), static_cast<size_t>(std::floor(0.6 / 0.020006)) + 1);
  int arrived = 0;
  for (const sim::TrackerRecord& r : tr) {
    if (r.t_arrival < 0) continue;
    ++arrived;
    EXPECT_GT(r.t_arrival - r.t, 0.008);
    EXPECT_LT(r.t_arrival - r.t, 0.3);
    EXPECT_LE(r.t_arrival, 0.6);
    EXPECT_FALSE(r.dropped);
  }
  EXPECT_GT(arrived, 15);
}

// Hue tests: cyan tracker poses and the blue estimate rod (green below blue,
// unlike cyan) are told apart from the grey floor, the light housing, the
// green path and the orange ghost.
bool PoseLike(const std::uint8_t* p) { return p[1] > p[0] + 80 && p[2] > p[0] + 80; }
bool EstimateLike(const std::uint8_t* p) { return p[2] > p[0] + 60 && p[2] > p[1] + 30 && p[1] > p[0] + 20; }
bool GhostLike(const std::uint8_t* p) { return p[0] > p[1] + 40 && p[1] > p[2] + 40; }
bool PathLike(const std::uint8_t* p) { return p[1] > p[0] + 60 && p[1] > p[2] + 60; }
bool TargetLike(const std::uint8_t* p) { return p[0] > p[1] + 80 && p[2] > p[1] + 40; }

TEST_F(RunVideoTest, EveryOverlayIsInTheLastFrameAndEachCanBeSwitchedOff) {
  const sim::RunScenario rs = sim::ParseRunScenario(kScenario, "inline.json", Mjcf("scene.xml"), TWIP_MJCF_DIR);
  sim::RunClosedLoop(rs, (dir_ / "run").string());
  const auto last = [&](render::RunVideoOptions o) {
    o.recorder.video.width = 320;
    o.recorder.video.height = 240;
    o.recorder.camera.distance = 0.8;  // the estimate's mast below the heading text
    o.recorder.camera.elevation_deg = -30;
    const render::RecordingSummary s = render::RenderRunLog((dir_ / "run").string(), o);
    char name[32];
    std::snprintf(name, sizeof name, "frame_%05ld.png", s.frames - 1);
    return render::ReadPng((fs::path(o.recorder.dir) / "frames" / name).string());
  };
  const render::Image all = last(Options(dir_ / "all"));
  EXPECT_GT(Centroid(all, PoseLike)[2], 30);
  EXPECT_GT(Centroid(all, EstimateLike)[2], 30);
  EXPECT_GT(Centroid(all, GhostLike)[2], 100);
  EXPECT_GT(Centroid(all, PathLike)[2], 30);
  EXPECT_GT(Centroid(all, TargetLike)[2], 30);
  render::RunVideoOptions none = Options(dir_ / "none");
  none.ghost = none.estimate = none.tracker = none.path = none.events = false;
  const render::Image bare = last(none);
  EXPECT_EQ(Centroid(bare, PoseLike)[2], 0);
  EXPECT_EQ(Centroid(bare, EstimateLike)[2], 0);
  EXPECT_EQ(Centroid(bare, GhostLike)[2], 0);
  EXPECT_EQ(Centroid(bare, PathLike)[2], 0);
  EXPECT_EQ(Centroid(bare, TargetLike)[2], 0);
}

// Side by side with the model: the twin left, the robot at the c-model's pose
// right, through the same chase camera. At the first frame the model starts
// at the twin's state, so below the heading text the halves are the same
// pixels; by the last (no restart) the model has drifted and they differ.
TEST_F(RunVideoTest, SideBySideShowsTheTwinLeftAndTheModelRight) {
  const sim::RunScenario rs = sim::ParseRunScenario(kScenario, "inline.json", Mjcf("scene.xml"), TWIP_MJCF_DIR);
  sim::RunClosedLoop(rs, (dir_ / "run").string());
  render::RunVideoOptions o = Options(dir_ / "side");
  o.recorder.video.width = 320;
  o.recorder.video.height = 240;
  o.recorder.side_model = true;
  o.ghost_resync = 0;
  o.estimate = o.tracker = false;  // the twin's own overlays, drawn on the left only
  const render::RecordingSummary s = render::RenderRunLog((dir_ / "run").string(), o);
  ASSERT_EQ(s.frames, 6);
  constexpr int kBelowText = 100;  // rows under the four heading lines (font 100)
  const auto halves_differ = [&](long k) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%05ld.png", k);
    const render::Image img = render::ReadPng((dir_ / "side" / "frames" / name).string());
    EXPECT_EQ(img.width, 320);
    EXPECT_EQ(Centroid(img, GhostLike)[2], 0) << "no ghost overlay side by side";
    long differ = 0;
    for (int y = kBelowText; y < img.height; ++y) {
      differ += std::memcmp(img.at(0, y), img.at(160, y), 3 * 160) != 0;
    }
    return differ;
  };
  EXPECT_EQ(halves_differ(0), 0);
  EXPECT_GT(halves_differ(5), 10);
  o.recorder.side_camera = render::CameraSpec{};
  EXPECT_THROW(render::RenderRunLog((dir_ / "run").string(), o), render::RenderError);
}

TEST_F(RunVideoTest, BadRunFoldersAreNamed) {
  const auto message = [&](const std::string& dir) {
    try {
      render::RenderRunLog(dir, Options(dir_ / "x"));
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("/nonexistent/run").find("/nonexistent/run/trace.json"), std::string::npos);
  const sim::RunScenario rs = sim::ParseRunScenario(kScenario, "inline.json", Mjcf("scene.xml"), TWIP_MJCF_DIR);
  sim::RunClosedLoop(rs, (dir_ / "run").string());
  // A cut-off trace names its file and line.
  const fs::path csv = dir_ / "run" / "trace.csv";
  fs::resize_file(csv, fs::file_size(csv) - 40);
  const std::string m = message((dir_ / "run").string());
  EXPECT_NE(m.find("trace.csv:"), std::string::npos) << m;
  EXPECT_NE(m.find("columns"), std::string::npos) << m;
}

// A run of another robot (the scenario's "robot" section) rendered later
// from its trace is that robot, not the model file's: the same pixels as
// live (a larger wheel shows), and the trace's motor and friction values
// are the robot's analytic model.
TEST_F(RunVideoTest, RunOfAnotherRobotRendersAsThatRobotLater) {
  std::string text = kScenario;
  text.insert(text.rfind('}'), R"(, "robot": {"wheel.radius": 0.037, "friction.viscous": 0.0018})");
  const sim::RunScenario rs = sim::ParseRunScenario(text, "inline.json", Mjcf("scene.xml"), TWIP_MJCF_DIR);
  ASSERT_FALSE(rs.variant.empty());
  render::LiveRunVideo live(Options(dir_ / "live"));
  sim::RunClosedLoop(rs, (dir_ / "run").string(), {&live});
  const render::RecordingSummary a = live.summary();
  const render::RecordingSummary b = render::RenderRunLog((dir_ / "run").string(), Options(dir_ / "log"));
  const render::RecordingSummary c =
      render::RenderRunLog((dir_ / "run").string(), Options(dir_ / "nominal"), Mjcf("scene.xml"));
  ASSERT_EQ(a.frames, 6);
  ASSERT_EQ(b.frames, a.frames);
  ASSERT_EQ(c.frames, a.frames);
  int nominal_differs = 0;
  for (long k = 0; k < a.frames; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%05ld.png", k);
    const render::Image x = render::ReadPng((dir_ / "live" / "frames" / name).string());
    const render::Image y = render::ReadPng((dir_ / "log" / "frames" / name).string());
    const render::Image z = render::ReadPng((dir_ / "nominal" / "frames" / name).string());
    EXPECT_TRUE(x.rgb == y.rgb) << "frame " << k << " differs between live and log";
    if (x.rgb != z.rgb) ++nominal_differs;
  }
  EXPECT_EQ(nominal_differs, a.frames);  // the model file's robot (--model) looks different
  const sim::TraceHeader h = sim::ReadTraceHeader((dir_ / "run").string());
  EXPECT_EQ(h.variant, rs.variant);
  std::ifstream in(dir_ / "run" / "trace.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["friction"]["d_V"].get<double>(), 0.0018);
}

// Balancing with a push: the ghost coincides with the twin. The chase camera
// shows the robot over at least a quarter of the frame's height (MuJoCo's
// segmentation of the robot's geoms), the legend sits bottom left with a
// swatch per overlay, the ghost's orange is in the frame while balancing
// (and not without the ghost), and the red push arrow is there during the
// push only.
constexpr const char* kPushScenario = R"({
  "version": 1, "model": "scene.xml", "duration": 1.0, "seed": 3,
  "start": {"alpha_deg": 0}, "mode": "balancing", "settle_time": 0.1,
  "pushes": [[0.5, 0.2, 0.8, 0.0]]
})";

bool PushLike(const std::uint8_t* p) { return p[0] > 170 && p[1] < 70 && p[2] < 70; }

TEST_F(RunVideoTest, RobotIsLargeLegendGhostAndPushArrowAreInTheFrames) {
  const sim::RunScenario rs = sim::ParseRunScenario(kPushScenario, "inline.json", Mjcf("scene.xml"), TWIP_MJCF_DIR);
  sim::RunClosedLoop(rs, (dir_ / "run").string());
  const auto frames = [&](render::RunVideoOptions o) {
    o.recorder.video.width = 640;  // the legend's seven lines in the bottom-left quarter
    o.recorder.video.height = 360;
    const render::RecordingSummary s = render::RenderRunLog((dir_ / "run").string(), o);
    std::vector<render::Image> out;
    for (long k = 0; k < s.frames; ++k) {
      char name[32];
      std::snprintf(name, sizeof name, "frame_%05ld.png", k);
      out.push_back(render::ReadPng((fs::path(o.recorder.dir) / "frames" / name).string()));
    }
    return out;
  };
  // The robot's height in the default chase camera and in the wide view.
  const sim::TraceHeader h = sim::ReadTraceHeader((dir_ / "run").string());
  const std::vector<sim::TraceRow> rows = sim::ReadTrace((dir_ / "run").string(), h);
  sim::Twin twin(Mjcf("scene.xml"));
  mjModel* m = twin.model();
  mjData* d = twin.data();
  mju_copy(d->qpos, rows[100].qpos.data(), m->nq);
  mj_kinematics(m, d);
  mj_camlight(m, d);
  render::RenderSettings rset;
  rset.width = 320;
  rset.height = 180;
  render::Renderer r(m, rset);
  const int root = m->body_rootid[mj_name2id(m, mjOBJ_BODY, "body")];
  const auto robot_rows = [&](const render::CameraSpec& cam) {
    const std::vector<int> ids = r.RenderGeomIds(m, d, cam);
    int top = rset.height, bottom = -1;
    for (int y = 0; y < rset.height; ++y) {
      for (int x = 0; x < rset.width; ++x) {
        const int g = ids[static_cast<size_t>(y) * rset.width + x];
        if (g >= 0 && m->body_rootid[m->geom_bodyid[g]] == root) {
          top = std::min(top, y);
          bottom = std::max(bottom, y);
        }
      }
    }
    return bottom - top + 1;
  };
  const int chase = robot_rows(render::CameraSpec{});
  EXPECT_GE(chase, rset.height / 4) << "the robot is " << chase << " of " << rset.height << " rows";
  render::CameraSpec wide;
  wide.distance = 1.8;  // twip run --wide
  wide.elevation_deg = -35;
  const int far = robot_rows(wide);
  EXPECT_GT(far, 5);
  EXPECT_LT(far, chase);

  render::RunVideoOptions o = Options(dir_ / "all");
  const std::vector<render::Image> all = frames(o);
  ASSERT_EQ(all.size(), 10u);  // 1 s at 10 fps; the push is on in [0.5, 0.7) s
  // The legend: a dark band bottom left with the swatches' exact colours.
  const render::Image& f3 = all[3];
  const auto swatch = [&](render::Rgba c) {
    const std::array<int, 3> rgb{int(std::lround(c.r * 255)), int(std::lround(c.g * 255)), int(std::lround(c.b * 255))};
    int n = 0, inside = 0;
    for (int y = 0; y < f3.height; ++y) {
      for (int x = 0; x < f3.width; ++x) {
        if (Near(f3.at(x, y), rgb, 2)) {
          ++n;
          inside += x < f3.width / 2 && y > f3.height / 2;
        }
      }
    }
    return std::array<int, 2>{n, inside};
  };
  const render::Overlays colours;
  for (render::Rgba c : {render::Rgba{colours.ghost_rgba.r, colours.ghost_rgba.g, colours.ghost_rgba.b, 1},
                         colours.estimate_rgba, colours.poses_rgba, colours.push_rgba}) {
    const auto [n, inside] = swatch(c);
    EXPECT_GE(n, 9) << "swatch " << c.r << "," << c.g << "," << c.b;
    EXPECT_GE(inside, 9);
  }
  render::RunVideoOptions plain = Options(dir_ / "plain");
  plain.legend = false;
  const std::vector<render::Image> p = frames(plain);
  long legend_pixels = 0, elsewhere = 0;
  for (int y = 0; y < f3.height; ++y) {
    for (int x = 0; x < f3.width; ++x) {
      if (std::memcmp(f3.at(x, y), p[3].at(x, y), 3) != 0) {
        ++legend_pixels;
        elsewhere += !(x < f3.width / 2 && y > f3.height / 2);
      }
    }
  }
  EXPECT_GT(legend_pixels, 2000);
  EXPECT_EQ(elsewhere, 0) << "the legend changed pixels outside the bottom-left quarter";
  // The ghost while balancing (over the twin): orange in the frame, none without it.
  render::RunVideoOptions no_ghost = Options(dir_ / "no_ghost");
  no_ghost.legend = false;
  no_ghost.ghost = false;
  const std::vector<render::Image> q = frames(no_ghost);
  EXPECT_GT(Centroid(p[3], GhostLike)[2], 100);
  EXPECT_EQ(Centroid(q[3], GhostLike)[2], 0);
  // The push arrow: in frame 6 (t = 0.6 s), not in frames 3 and 8.
  EXPECT_GT(Centroid(p[6], PushLike)[2], 20);
  EXPECT_EQ(Centroid(p[3], PushLike)[2], 0);
  EXPECT_EQ(Centroid(p[8], PushLike)[2], 0);
  // Beside the twin: the ghost's orange moves to the robot's left (the
  // image's left from behind-right), the same motion.
  render::RunVideoOptions beside = plain;
  beside.recorder.dir = (dir_ / "beside").string();
  beside.ghost_beside = 0.25;
  const std::vector<render::Image> b = frames(beside);
  EXPECT_GT(Centroid(b[3], GhostLike)[2], 100);
  EXPECT_GT(std::abs(Centroid(b[3], GhostLike)[0] - Centroid(p[3], GhostLike)[0]), 20);
}

}  // namespace
}  // namespace twip::testing
