#include "render/recorder.h"

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>

namespace twip::render {
namespace {

double Seconds(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

}  // namespace

Recorder::Recorder(const mjModel* m, const RecorderOptions& options, double sample_dt)
    : options_(options), half_dt_(0.5 * std::max(0.0, sample_dt)) {
  const bool files = options.mp4 || options.png;
  if (files && options.dir.empty()) throw RenderError("recorder: no output folder given");
  if (!files && !options.on_frame) throw RenderError("recorder: neither MP4 nor PNG output asked for");
  if (!(options.video.fps > 0)) throw RenderError("recorder: the frame rate must be positive");
  std::error_code ec;
  if (files) std::filesystem::create_directories(options.dir, ec);
  if (ec) throw RenderError(options.dir + ": cannot create the output folder: " + ec.message());
  options_.render.width = options.video.width;
  options_.render.height = options.video.height;
  if (options.side_camera && options.side_model) {
    throw RenderError("side by side: either a second camera or the model, not both");
  }
  if (options.side_camera || options.side_model) {
    if (options.video.width % 4) {
      throw RenderError("side by side: the frame width " + std::to_string(options.video.width) +
                        " must be a multiple of 4 (two halves of even width)");
    }
    options_.render.width = options.video.width / 2;
    frame_ = Image(options.video.width, options.video.height);
  }
  if (options.side_model) model_data_ = mj_makeData(m);
  renderer_ = std::make_unique<Renderer>(m, options_.render);
  if (options.png) {
    summary_.frames_dir = options.dir + "/frames";
    std::filesystem::create_directories(summary_.frames_dir, ec);
    if (ec) throw RenderError(summary_.frames_dir + ": cannot create: " + ec.message());
  }
  if (options.mp4) {
    summary_.mp4 = options.dir + "/" + options.mp4_name;
    video_ = std::make_unique<VideoWriter>(summary_.mp4, options.video);
  }
}

Recorder::~Recorder() {
  if (model_data_) mj_deleteData(model_data_);
}

bool Recorder::Due(double t) const {
  if (options_.max_frames >= 0 && frames_ >= options_.max_frames) return false;
  return t >= FrameTime(frames_) - half_dt_ - 1e-12;
}

void Recorder::Offer(const mjModel* m, mjData* d, const Overlays& overlays) {
  if (!Due(d->time)) return;
  const auto t0 = std::chrono::steady_clock::now();
  const int half = options_.render.width;
  const auto copy_half = [&](const Image& src, int x0) {
    for (int y = 0; y < src.height; ++y) std::memcpy(frame_.at(x0, y), src.at(0, y), 3 * static_cast<size_t>(half));
  };
  const Image* shown = nullptr;
  if (options_.side_model) {
    if (!overlays.ghost_qpos) throw RenderError("side by side with the model: no model pose (ghost) to draw");
    Overlays left = overlays;
    left.ghost_qpos = nullptr;  // each half shows one robot, drawn alike
    copy_half(renderer_->Render(m, d, options_.camera, left), 0);
    mju_copy(model_data_->qpos, overlays.ghost_qpos, m->nq);
    model_data_->time = d->time;
    mj_kinematics(m, model_data_);
    mj_camlight(m, model_data_);
    Overlays right = left;
    right.estimate.reset();  // the firmware's estimate and the tracker belong to the twin
    right.poses.clear();
    right.hud = {{"model", "analytic c-model, same inputs"}};
    copy_half(renderer_->Render(m, model_data_, options_.camera, right), half);
    shown = &frame_;
  } else {
    shown = &renderer_->Render(m, d, options_.camera, overlays);
    if (options_.side_camera) {
      copy_half(*shown, 0);
      Overlays right = overlays;
      right.hud.clear();  // the heads-up text once, on the left
      copy_half(renderer_->Render(m, d, *options_.side_camera, right), half);
      shown = &frame_;
    }
  }
  const Image& image = *shown;
  const auto t1 = std::chrono::steady_clock::now();
  while (Due(d->time)) {
    if (video_) video_->Write(image);
    if (options_.png) {
      char name[32];
      std::snprintf(name, sizeof name, "/frame_%05ld.png", frames_);
      WritePng(summary_.frames_dir + name, image);
    }
    if (options_.on_frame) options_.on_frame(image);
    summary_.state_times.push_back(d->time);
    ++frames_;
  }
  const auto t2 = std::chrono::steady_clock::now();
  summary_.render_wall_s += Seconds(t0, t1);
  summary_.output_wall_s += Seconds(t1, t2);
  if (options_.progress) options_.progress(d->time);
}

RecordingSummary Recorder::Finish() {
  const auto t0 = std::chrono::steady_clock::now();
  if (video_) video_->Finish();
  summary_.output_wall_s += Seconds(t0, std::chrono::steady_clock::now());
  summary_.frames = frames_;
  summary_.video_seconds = static_cast<double>(frames_) / options_.video.fps;
  return summary_;
}

}  // namespace twip::render
