// twip render: video of an open-loop maneuver (MP4 and/or PNG frames), with
// the c-model ghost and a floor path. twip render-bench: rendering throughput.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "apps/commands.h"
#include "apps/progress.h"
#include "render/open_loop_video.h"
#include "render/recorder.h"
#include "render/renderer.h"
#include "render/run_video.h"
#include "render/video.h"
#include "sim/robot.h"
#include "sim/run_scenario.h"

namespace twip::apps {
namespace {

// Options shared by render and render-bench: size and the quality levers.
struct QualityOptions {
  int width = 1280, height = 720;
  bool shadows = false, no_reflections = false;
  int shadow_size = -1, samples = 0;
  std::string preset = "superfast";

  void Add(CLI::App* cmd) {
    cmd->add_option("--width", width, "Frame width [px] (even)")->capture_default_str()->check(CLI::Range(2, 8192));
    cmd->add_option("--height", height, "Frame height [px] (even)")->capture_default_str()->check(CLI::Range(2, 8192));
    cmd->add_flag("--shadows", shadows, "Switch shadow mapping on (off by default: cost and acne, docs/rendering.md)");
    cmd->add_flag("--no-reflections", no_reflections, "Switch floor reflections off");
    cmd->add_option("--shadow-size", shadow_size, "Shadow map side [px] (default: the model's)")
        ->check(CLI::Range(0, 16384));
    cmd->add_option("--samples", samples, "Multisamples for anti-aliasing (-1: the model's)")
        ->capture_default_str()->check(CLI::Range(-1, 16));
    cmd->add_option("--preset", preset, "x264 preset of the MP4 (ultrafast ... veryslow)")->capture_default_str();
  }
  render::RenderSettings Settings() const {
    render::RenderSettings s;
    s.width = width;
    s.height = height;
    s.shadows = shadows;
    s.reflections = !no_reflections;
    s.shadow_size = shadow_size;
    s.samples = samples;
    return s;
  }
};

// The chase camera of --wide [m, deg].
constexpr double kWideDistance = 1.8, kWideElevationDeg = -35.0;

// The video options of a closed-loop run, shared by `twip run --video` and
// `twip render --run DIR`.
struct RunVideoFlags {
  std::string camera = "chase", side_camera;
  double fps = 30;
  bool png = false, no_ghost = false, no_estimate = false, no_tracker = false, side_model = false;
  bool wide = false, no_legend = false;
  int trail = 10;
  double ghost_resync = 1.0, ghost_beside = 0;
  QualityOptions quality;

  // `with_common`: also --camera, --fps, --png and the quality options (twip
  // render has its own).
  void Add(CLI::App* cmd, bool with_common) {
    if (with_common) {
      cmd->add_option("--camera", camera, "chase, top, side or another camera of the MJCF")->capture_default_str();
      cmd->add_option("--fps", fps, "Frames per simulated second")->capture_default_str()->check(CLI::Range(1.0, 1000.0));
      cmd->add_flag("--png", png, "Also write PNG frames to DIR/frames/");
      quality.Add(cmd);
    }
    cmd->add_option("--side-camera", side_camera,
                    "Side by side: this camera in the right half of the frame (e.g. top)");
    cmd->add_flag("--side-by-side", side_model,
                  "Side by side: the twin left, the c-model's robot right (instead of the ghost overlay)");
    cmd->add_flag("--no-ghost", no_ghost, "Do not draw the c-model ghost");
    cmd->add_option("--ghost-beside", ghost_beside,
                    "Draw the ghost this far to the twin's left [m], with the same motion (e.g. 0.25; 0: over it)")
        ->capture_default_str()->check(CLI::Range(-5.0, 5.0));
    cmd->add_flag("--wide", wide, "Chase camera from further away and higher up (the robot small, its path in view)");
    cmd->add_flag("--no-legend", no_legend, "Do not draw the legend of the overlay colours");
    cmd->add_option("--ghost-resync", ghost_resync, "Restart the ghost from the twin's state every this many s (0: never)")
        ->capture_default_str()->check(CLI::Range(0.0, 1e6));
    cmd->add_flag("--no-estimate", no_estimate, "Do not draw the firmware's estimated pose");
    cmd->add_flag("--no-tracker", no_tracker, "Do not draw the tracker's measured poses");
    cmd->add_option("--tracker-trail", trail, "Measured poses shown (the last ones to arrive)")
        ->capture_default_str()->check(CLI::Range(0, render::kMaxPoses));
  }
  render::RunVideoOptions Options(const std::string& dir, bool mp4) const {
    if (quality.width % 2 || quality.height % 2) {
      throw CLI::ValidationError("--width/--height", "must be even (H.264 with yuv420p)");
    }
    if ((!side_camera.empty() || side_model) && quality.width % 4) {
      throw CLI::ValidationError("--width", "must be a multiple of 4 side by side (two even halves)");
    }
    if (!side_camera.empty() && side_model) {
      throw CLI::ValidationError("--side-by-side", "and --side-camera exclude each other (one right half)");
    }
    if (side_model && no_ghost) throw CLI::ValidationError("--side-by-side", "needs the model (not --no-ghost)");
    render::RunVideoOptions o;
    o.recorder.dir = dir;
    o.recorder.mp4 = mp4;
    o.recorder.png = png;
    o.recorder.video.width = quality.width;
    o.recorder.video.height = quality.height;
    o.recorder.video.fps = fps;
    o.recorder.video.preset = quality.preset;
    o.recorder.render = quality.Settings();
    o.recorder.camera.name = camera;
    if (!side_camera.empty()) {
      o.recorder.side_camera = render::CameraSpec{};
      o.recorder.side_camera->name = side_camera;
    }
    o.recorder.side_model = side_model;
    o.ghost = !no_ghost;
    o.estimate = !no_estimate;
    o.tracker = !no_tracker;
    o.tracker_trail = trail;
    o.ghost_resync = ghost_resync;
    o.ghost_beside = ghost_beside;
    o.legend = !no_legend;
    if (wide) {  // about 1.4 m of floor across the frame's height instead of 0.5 m
      o.recorder.camera.distance = kWideDistance;
      o.recorder.camera.elevation_deg = kWideElevationDeg;
    }
    return o;
  }
};

void PrintRecording(const char* what, const render::RecordingSummary& s, double fps, int w, int h,
                    double wall) {
  std::cerr << what << ": " << s.frames << " frames (" << s.video_seconds << " s at " << fps << " fps, " << w
            << "x" << h << ") in " << wall << " s -> " << (s.mp4.empty() ? s.frames_dir : s.mp4) << "\n";
}

class RunVideoCliImpl : public RunVideoCli {
 public:
  RunVideoCliImpl(CLI::App* cmd, bool on_by_default) {
    if (on_by_default) {
      video_ = true;
      cmd->add_flag("--no-video", no_video_, "Do not render the run into DIR/run.mp4");
    } else {
      cmd->add_flag("--video", video_, "Also render the run live into DIR/run.mp4 (options below)");
    }
    flags_.Add(cmd, true);
  }
  sim::RunObserver* Start(const std::string& dir) override {
    if (!video_ || no_video_) return nullptr;
    live_ = std::make_unique<render::LiveRunVideo>(flags_.Options(dir, true));
    t0_ = std::chrono::steady_clock::now();
    return live_.get();
  }
  void Finish() override {
    if (!live_) return;
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    PrintRecording("twip run --video", live_->summary(), flags_.fps, flags_.quality.width, flags_.quality.height,
                   wall);
  }

 private:
  bool video_ = false, no_video_ = false;
  RunVideoFlags flags_;
  std::unique_ptr<render::LiveRunVideo> live_;
  std::chrono::steady_clock::time_point t0_;
};

void AddRender(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "render", "Video of an open-loop maneuver (MP4, PNG frames), optionally with the c-model ghost");
  struct Opts {
    std::string model = DefaultScene();
    sim::OpenLoopSpec run;
    std::string voltage = "0,0";
    double alpha0_deg = 0;
    std::string camera = "chase";
    bool ghost = false, png = false, no_mp4 = false;
    double fps = 30;
    std::string path_file, out, run_dir, robot_from;
    QualityOptions quality;
    RunVideoFlags run_video;
  };
  auto o = std::make_shared<Opts>();
  o->run.duration = 3.0;
  CLI::Option* model_opt = cmd->add_option("--model", o->model, "MJCF scene (with --run: default the run's)")
                               ->capture_default_str();
  cmd->add_option("--duration", o->run.duration, "Simulated time [s]")->capture_default_str();
  cmd->add_option("--voltage", o->voltage, "Terminal voltages U_R,U_L [V]")->capture_default_str();
  cmd->add_option("--alpha0", o->alpha0_deg, "Initial tilt [deg]")->capture_default_str();
  cmd->add_option("--keyframe", o->run.keyframe, "Start from this MJCF keyframe (e.g. lying)");
  cmd->add_option("--camera", o->camera, "chase, top, side or another camera of the MJCF")->capture_default_str();
  cmd->add_flag("--ghost", o->ghost, "Draw the analytic c-model (same inputs, same start) as a translucent ghost");
  cmd->add_option("--path", o->path_file, "Desired path CSV (header x,y[,t]) drawn on the floor with its target");
  cmd->add_option("--fps", o->fps, "Frames per simulated second")->capture_default_str()->check(CLI::Range(1.0, 1000.0));
  cmd->add_flag("--png", o->png, "Also write PNG frames to DIR/frames/");
  cmd->add_flag("--no-mp4", o->no_mp4, "Do not write DIR/video.mp4 (with --png)");
  cmd->add_option("--out", o->out, "Output folder (with --run: default DIR/render, so the run's own run.mp4 stays)");
  cmd->add_option("--robot", o->robot_from,
                  "Scenario file whose \"robot\" section sets the rendered robot and its ghost (docs/robot.md)");
  cmd->add_option("--run", o->run_dir, "Render the closed-loop run of `twip run --out DIR` from its trace "
                                   "(DIR/run.mp4; options below)");
  o->quality.Add(cmd);
  o->run_video.Add(cmd, false);
  cmd->callback([o, model_opt] {
    if (!o->run_dir.empty()) {
      if (!o->robot_from.empty()) {
        throw CLI::ValidationError("--robot", "is for open-loop renders: a run's robot is in its trace");
      }
      RunVideoFlags f = o->run_video;
      f.camera = o->camera;
      f.fps = o->fps;
      f.png = o->png;
      f.quality = o->quality;
      const std::string out = o->out.empty() ? o->run_dir + "/render" : o->out;
      if (o->no_mp4 && !o->png) throw CLI::ValidationError("--no-mp4", "needs --png (nothing to write otherwise)");
      PrepareOutputDir("--out", out);
      const auto t0 = std::chrono::steady_clock::now();
      const std::string model = model_opt->count() > 0 ? o->model : std::string();
      render::RunVideoOptions vo = f.Options(out, !o->no_mp4);
      Progress progress("twip render", sim::ReadTraceHeader(o->run_dir).duration, "s");
      vo.recorder.progress = [&progress](double t) { progress.Update(t); };
      const render::RecordingSummary s = render::RenderRunLog(o->run_dir, vo, model);
      progress.Finish();
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      PrintRecording("twip render --run", s, o->fps, o->quality.width, o->quality.height, wall);
      return;
    }
    if (o->out.empty()) throw CLI::ValidationError("--out", "is required (the output folder)");
    std::tie(o->run.u_R, o->run.u_L) = ParseVoltages(o->voltage);
    o->run.alpha0 = o->alpha0_deg * M_PI / 180.0;
    if (o->no_mp4 && !o->png) throw CLI::ValidationError("--no-mp4", "needs --png (nothing to write otherwise)");
    if (o->quality.width % 2 || o->quality.height % 2) {
      throw CLI::ValidationError("--width/--height", "must be even (H.264 with yuv420p)");
    }
    PrepareOutputDir("--out", o->out);
    render::OpenLoopVideoSpec spec;
    spec.run = o->run;
    spec.ghost = o->ghost;
    if (!o->path_file.empty()) spec.path = render::LoadPathCsv(o->path_file);
    render::RecorderOptions ro;
    ro.dir = o->out;
    ro.mp4 = !o->no_mp4;
    ro.png = o->png;
    ro.video.width = o->quality.width;
    ro.video.height = o->quality.height;
    ro.video.fps = o->fps;
    ro.video.preset = o->quality.preset;
    ro.render = o->quality.Settings();
    ro.camera.name = o->camera;
    sim::Twin twin = o->robot_from.empty() ? sim::Twin(o->model) : [&] {
      const sim::RobotValues robot = sim::LoadRunScenario(o->robot_from, o->model, MjcfDir()).robot;
      return sim::Twin(sim::LoadRobotVariant(o->model, sim::RobotVariant(o->model, robot)),
                       o->model + " (the robot of " + o->robot_from + ")");
    }();
    const auto t0 = std::chrono::steady_clock::now();
    Progress progress("twip render", o->run.duration, "s");
    ro.progress = [&progress](double t) { progress.Update(t); };
    const render::RecordingSummary s = render::RenderOpenLoop(twin, spec, ro);
    progress.Finish();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    nlohmann::json j = {{"model", o->model},
                        {"duration_s", o->run.duration},
                        {"voltage", {o->run.u_R, o->run.u_L}},
                        {"alpha0_deg", o->alpha0_deg},
                        {"robot", o->robot_from},
                        {"camera", o->camera},
                        {"ghost", o->ghost},
                        {"path", o->path_file},
                        {"width", o->quality.width},
                        {"height", o->quality.height},
                        {"fps", o->fps},
                        {"frames", s.frames},
                        {"video_seconds", s.video_seconds},
                        {"mp4", s.mp4},
                        {"frames_dir", s.frames_dir},
                        {"wall_s", wall},
                        {"render_wall_s", s.render_wall_s},
                        {"output_wall_s", s.output_wall_s}};
    std::ofstream(o->out + "/render.json") << j.dump(2) << "\n";
    std::cerr << "twip render: " << s.frames << " frames (" << s.video_seconds << " s at " << o->fps
              << " fps, " << o->quality.width << "x" << o->quality.height << ") in " << wall << " s -> "
              << (s.mp4.empty() ? s.frames_dir : s.mp4) << "\n";
  });
}

void AddRenderBench(CLI::App& app) {
  auto* cmd = app.add_subcommand("render-bench",
                                 "Rendering throughput: frames per wall second of a falling robot");
  struct Opts {
    std::string model = DefaultScene();
    std::string camera = "chase";
    bool ghost = false, encode = false, json = false;
    int frames = 150, repeats = 3;
    QualityOptions quality;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("--model", o->model, "MJCF scene")->capture_default_str();
  cmd->add_option("--camera", o->camera, "chase, top, side or another camera of the MJCF")->capture_default_str();
  cmd->add_flag("--ghost", o->ghost, "Draw the ghost (here at an offset copy of the robot's pose)");
  cmd->add_flag("--encode", o->encode, "Also pipe every frame to ffmpeg (H.264 MP4 in a temporary folder)");
  cmd->add_option("--frames", o->frames, "Frames per repeat")->capture_default_str()->check(CLI::Range(1, 100000));
  cmd->add_option("--repeats", o->repeats, "Repeats (median reported)")->capture_default_str()->check(CLI::Range(1, 100));
  cmd->add_flag("--json", o->json, "Print JSON");
  o->quality.Add(cmd);
  cmd->callback([o] {
    constexpr double kFps = 30.0;     // simulated frame spacing of the maneuver
    constexpr int kWarmupFrames = 5;  // shader compilation and first uploads, not timed
    sim::Twin twin(o->model);
    mjModel* m = twin.model();
    mjData* d = twin.data();
    render::Renderer renderer(m, o->quality.Settings());
    render::CameraSpec cam;
    cam.name = o->camera;
    std::vector<double> fps;
    std::vector<mjtNum> ghost(m->nq);
    const std::string tmp = (std::filesystem::temp_directory_path() / ("twip_render_bench_" +
                             std::to_string(::getpid()))).string();
    for (int r = 0; r < o->repeats; ++r) {
      twin.ResetUpright(5.0 * M_PI / 180.0);  // falls over and lies on the floor within the run
      std::unique_ptr<render::VideoWriter> video;
      if (o->encode) {
        std::filesystem::create_directories(tmp);
        render::VideoSpec vs;
        vs.width = o->quality.width;
        vs.height = o->quality.height;
        vs.fps = kFps;
        vs.preset = o->quality.preset;
        video = std::make_unique<render::VideoWriter>(tmp + "/bench.mp4", vs);
      }
      double wall = 0;
      for (int f = 0; f < kWarmupFrames + o->frames; ++f) {
        while (d->time < f / kFps) twin.Step();
        render::Overlays ov;
        ov.hud = {{"time", std::to_string(d->time)}, {"mode", "bench"}};
        if (o->ghost) {
          std::copy(d->qpos, d->qpos + m->nq, ghost.begin());
          ghost[twin.layout().x] += 0.1;
          ov.ghost_qpos = ghost.data();
        }
        const auto t0 = std::chrono::steady_clock::now();
        const render::Image& img = renderer.Render(m, d, cam, ov);
        if (video) video->Write(img);
        const auto t1 = std::chrono::steady_clock::now();
        if (f >= kWarmupFrames) wall += std::chrono::duration<double>(t1 - t0).count();
      }
      if (video) {
        const auto t0 = std::chrono::steady_clock::now();
        video->Finish();
        wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      }
      fps.push_back(o->frames / wall);
    }
    std::filesystem::remove_all(tmp);
    std::vector<double> sorted = fps;
    std::sort(sorted.begin(), sorted.end());
    const double median = sorted[sorted.size() / 2];
    const char* lp = std::getenv("LP_NUM_THREADS");
    const render::RenderSettings& s = renderer.settings();
    nlohmann::json j = {{"model", o->model},
                        {"width", s.width},
                        {"height", s.height},
                        {"camera", o->camera},
                        {"ghost", o->ghost},
                        {"encode", o->encode},
                        {"preset", o->quality.preset},
                        {"shadows", s.shadows},
                        {"reflections", s.reflections},
                        {"shadow_size", s.shadow_size >= 0 ? s.shadow_size : m->vis.quality.shadowsize},
                        {"samples", s.samples >= 0 ? s.samples : m->vis.quality.offsamples},
                        {"frames", o->frames},
                        {"fps", fps},
                        {"median_fps", median},
                        {"median_ms_per_frame", 1e3 / median},
                        {"gl_renderer", renderer.gl().renderer()},
                        {"gl_version", renderer.gl().version()},
                        {"LP_NUM_THREADS", lp ? lp : ""}};
    if (o->json) {
      std::cout << j.dump(2) << "\n";
      return;
    }
    std::cout << "rendering " << s.width << "x" << s.height << " (" << renderer.gl().renderer() << ")\n"
              << "  camera " << o->camera << (o->ghost ? " + ghost" : "") << (o->encode ? " + ffmpeg H.264" : "")
              << ", shadows " << (s.shadows ? "on" : "off") << " (map " << j["shadow_size"] << "), "
              << "reflections " << (s.reflections ? "on" : "off") << ", samples " << j["samples"] << "\n"
              << "  median frames/s     " << median << "  (" << 1e3 / median << " ms per frame)\n";
  });
}

}  // namespace

std::shared_ptr<RunVideoCli> AddRunVideoOptions(CLI::App* cmd, bool on_by_default) {
  return std::make_shared<RunVideoCliImpl>(cmd, on_by_default);
}

void AddRenderCommand(CLI::App& app) {
  AddRender(app);
  AddRenderBench(app);
}

}  // namespace twip::apps
