// Video and frame output: the MP4 decodes (ffprobe, ffmpeg) with the asked-for
// size, rate and duration; PNG frames are real PNGs; frames are taken by
// simulated time; ffmpeg failures are reported with ffmpeg's message.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "../support/shell.h"
#include <nlohmann/json.hpp>

#include "render/image.h"
#include "render/open_loop_video.h"
#include "render/recorder.h"
#include "render/video.h"
#include "tests/twin/mujoco_fixture.h"

namespace twip::testing {
namespace {

namespace fs = std::filesystem;

using twip::testing::Shell;

fs::path TempDir(const std::string& name) {
  fs::path dir = fs::temp_directory_path() / ("twip_render_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// ffprobe's view of the first video stream, frames counted by decoding.
nlohmann::json Probe(const std::string& file) {
  const auto [out, rc] = Shell("ffprobe -v error -count_frames -select_streams v:0 -show_entries "
                             "stream=codec_name,width,height,r_frame_rate,nb_read_frames,pix_fmt "
                             "-show_entries format=duration,format_name -of json '" + file + "'");
  EXPECT_EQ(rc, 0) << out;
  return nlohmann::json::parse(out, nullptr, false);
}

class RenderVideoTest : public MuJoCoTest {
 protected:
  void TearDown() override {
    fs::remove_all(fs::temp_directory_path() / ("twip_render_test_" + std::to_string(::getpid())));
    MuJoCoTest::TearDown();
  }
};

TEST_F(RenderVideoTest, Mp4DecodesWithTheRequestedSizeRateAndDuration) {
  sim::Twin twin(Mjcf("scene.xml"));
  render::OpenLoopVideoSpec spec;
  spec.run.duration = 0.8;
  spec.run.u_R = spec.run.u_L = 1.0;
  spec.run.alpha0 = 1.0 * M_PI / 180;
  spec.ghost = true;
  render::RecorderOptions o;
  o.dir = TempDir("mp4").string();
  o.video.width = 320;
  o.video.height = 240;
  o.video.fps = 25;
  o.camera.name = "chase";
  const render::RecordingSummary s = render::RenderOpenLoop(twin, spec, o);
  EXPECT_EQ(s.frames, 20);  // 0.8 s at 25 fps
  EXPECT_DOUBLE_EQ(s.video_seconds, 0.8);
  const nlohmann::json j = Probe(s.mp4);
  ASSERT_FALSE(j.is_discarded());
  const auto& st = j["streams"][0];
  EXPECT_EQ(st["codec_name"], "h264");
  EXPECT_EQ(st["pix_fmt"], "yuv420p");
  EXPECT_EQ(st["width"], 320);
  EXPECT_EQ(st["height"], 240);
  EXPECT_EQ(st["r_frame_rate"], "25/1");
  EXPECT_EQ(st["nb_read_frames"], "20");
  EXPECT_NE(j["format"]["format_name"].get<std::string>().find("mp4"), std::string::npos);
  // MP4 durations are exact multiples of the frame time here: 20 / 25 s.
  EXPECT_DOUBLE_EQ(std::stod(j["format"]["duration"].get<std::string>()), 0.8);
  // And it decodes to the end without errors.
  const auto [out, rc] = Shell("ffmpeg -v error -i '" + s.mp4 + "' -f null -");
  EXPECT_EQ(rc, 0) << out;
  EXPECT_TRUE(out.empty()) << out;
}

TEST_F(RenderVideoTest, FramesAreTakenBySimulatedTime) {
  sim::Twin twin(Mjcf("scene.xml"));
  twin.ResetUpright(0.0);
  mjModel* m = twin.model();
  mjData* d = twin.data();
  // States every 1 ms, frames at 30 fps: each frame shows the state nearest
  // its time k / 30 s, within half a physics step.
  {
    render::RecorderOptions o;
    o.dir = TempDir("clock").string();
    o.mp4 = false;
    o.png = true;
    o.video.width = 32;
    o.video.height = 24;
    o.video.fps = 30;
    render::Recorder rec(m, o, twin.timestep());
    while (d->time < 0.5 - 1e-9) {
      if (rec.Due(d->time)) rec.Offer(m, d, {});
      twin.Step();
    }
    const render::RecordingSummary s = rec.Finish();
    ASSERT_EQ(s.frames, 15);  // t_k = 0 .. 14/30 s < 0.5 s
    for (long k = 0; k < s.frames; ++k) {
      EXPECT_LE(std::abs(s.state_times[k] - k / 30.0), 0.5 * twin.timestep() + 1e-12) << "frame " << k;
    }
    EXPECT_TRUE(fs::exists(o.dir + "/frames/frame_00014.png"));
    EXPECT_FALSE(fs::exists(o.dir + "/frames/frame_00015.png"));
  }
  // States every 100 ms (a thinned log), frames at 30 fps: the rate holds,
  // a state fills every frame due at its time.
  {
    render::RecorderOptions o;
    o.dir = TempDir("slow").string();
    o.mp4 = false;
    o.png = true;
    o.video.width = 32;
    o.video.height = 24;
    o.video.fps = 30;
    o.max_frames = 30;
    render::Recorder rec(m, o, 0.1);
    for (int k = 0; k <= 10; ++k) {
      d->time = 0.1 * k;
      rec.Offer(m, d, {});
    }
    const render::RecordingSummary s = rec.Finish();
    ASSERT_EQ(s.frames, 30);
    for (long k = 0; k < s.frames; ++k) {
      // Frame k is shown by the first state with time >= k/30 - 0.05 s.
      const double t = k / 30.0;
      EXPECT_GE(s.state_times[k], t - 0.05 - 1e-12) << "frame " << k;
      EXPECT_LT(s.state_times[k], t + 0.05 + 1e-12) << "frame " << k;
    }
  }
}

TEST_F(RenderVideoTest, PngFramesAreRealPngs) {
  sim::Twin twin(Mjcf("scene.xml"));
  render::OpenLoopVideoSpec spec;
  spec.run.duration = 0.1;
  render::RecorderOptions o;
  o.dir = TempDir("png").string();
  o.mp4 = false;
  o.png = true;
  o.video.width = 160;
  o.video.height = 120;
  o.video.fps = 30;
  o.camera.name = "side";
  const render::RecordingSummary s = render::RenderOpenLoop(twin, spec, o);
  ASSERT_EQ(s.frames, 3);
  const std::string f = s.frames_dir + "/frame_00002.png";
  // Another tool reads it: ffprobe sees a 160x120 PNG image.
  const auto [out, rc] = Shell("ffprobe -v error -show_entries stream=codec_name,width,height -of csv=p=0 '" + f + "'");
  EXPECT_EQ(rc, 0) << out;
  EXPECT_EQ(out, "png,160,120\n");
  // And the pixels survive the round trip through libpng.
  const render::Image back = render::ReadPng(f);
  EXPECT_EQ(back.width, 160);
  EXPECT_EQ(back.height, 120);
  render::Image img(4, 2);
  for (size_t i = 0; i < img.rgb.size(); ++i) img.rgb[i] = static_cast<std::uint8_t>(37 * i);
  render::WritePng(o.dir + "/small.png", img);
  EXPECT_EQ(render::ReadPng(o.dir + "/small.png").rgb, img.rgb);
  EXPECT_THROW(render::ReadPng(o.dir + "/../png/missing.png"), render::RenderError);
}

TEST_F(RenderVideoTest, FfmpegFailuresAreReportedWithItsMessage) {
  const fs::path dir = TempDir("fail");
  render::VideoSpec v;
  v.width = 64;
  v.height = 48;
  // Not installed: says which program and how to get it.
  v.ffmpeg = "/nonexistent/ffmpeg";
  try {
    render::VideoWriter w((dir / "a.mp4").string(), v);
    FAIL() << "expected a RenderError";
  } catch (const render::RenderError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot start '/nonexistent/ffmpeg'"), std::string::npos) << e.what();
  }
  // ffmpeg cannot write the output: its status and message come through.
  v.ffmpeg = "ffmpeg";
  const render::Image frame(64, 48);
  std::string message;
  try {
    render::VideoWriter w((dir / "no_such_dir" / "a.mp4").string(), v);
    for (int k = 0; k < 10; ++k) w.Write(frame);
    w.Finish();
  } catch (const render::RenderError& e) {
    message = e.what();
  }
  EXPECT_NE(message.find("ffmpeg exited with status"), std::string::npos) << message;
  EXPECT_NE(message.find("ffmpeg says:"), std::string::npos) << message;
  EXPECT_NE(message.find("No such file or directory"), std::string::npos) << message;
  // Sizes H.264 cannot take are refused before ffmpeg runs.
  v.width = 63;
  EXPECT_THROW(render::VideoWriter((dir / "b.mp4").string(), v), render::RenderError);
  // A frame of the wrong size is refused.
  v.width = 64;
  render::VideoWriter w((dir / "c.mp4").string(), v);
  EXPECT_THROW(w.Write(render::Image(32, 48)), render::RenderError);
}

}  // namespace
}  // namespace twip::testing
