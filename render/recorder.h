// Frames by simulated time: a Recorder takes the state offered after each
// physics step (or each logged row) and renders a frame whenever one is due,
// at a frame rate independent of the step, into an MP4 and/or PNG files.
//
// Frame k is due at t_k = t0 + k / fps and shows the first offered state with
// time >= t_k - sample_dt / 2, i.e. the state nearest t_k when states come
// every sample_dt. If states come slower than frames, one state fills every
// frame due at its time (the video keeps a constant rate).
//
//   Recorder rec(m, options, twin.timestep());
//   for (...) { twin.Step(); if (rec.Due(d->time)) rec.Offer(m, d, overlays); }
//   RecordingSummary s = rec.Finish();
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "render/renderer.h"
#include "render/video.h"

namespace twip::render {

struct RecorderOptions {
  std::string dir;                     // output folder, created if missing
  bool mp4 = true;                     // DIR/<mp4_name>
  std::string mp4_name = "video.mp4";
  bool png = false;                    // DIR/frames/frame_00000.png, ...
  VideoSpec video;                     // size and frame rate (also of the PNGs)
  RenderSettings render;               // width/height are taken from `video`
  CameraSpec camera;
  // Side by side: a second camera in the right half of every frame (each
  // half is video.width / 2 wide); empty: one camera over the whole frame.
  std::optional<CameraSpec> side_camera;
  // Side by side with the model: the twin on the left (no ghost), the robot at
  // the ghost's pose (Overlays::ghost_qpos, e.g. the c-model) on the right,
  // drawn like the twin, through the same camera. Not with side_camera.
  bool side_model = false;
  double t0 = 0;                       // [s] time of frame 0
  long max_frames = -1;                // stop after this many frames (-1: no limit)
  // Also handed every frame as it is written (e.g. to Python's numpy
  // frames); with it, `dir` is needed only for an MP4 or PNGs.
  std::function<void(const Image&)> on_frame;
  // Called after each rendered state with its simulated time [s] (progress).
  std::function<void(double t)> progress;
};

struct RecordingSummary {
  long frames = 0;
  double video_seconds = 0;  // frames / fps
  std::string mp4;           // path, empty if none
  std::string frames_dir;    // PNG folder, empty if none
  std::vector<double> state_times;  // [s] simulated time of the state shown in each frame
  double render_wall_s = 0;  // wall time in Renderer::Render (scene, GL, read-back)
  double output_wall_s = 0;  // wall time writing to ffmpeg and PNG files
};

class Recorder {
 public:
  // `sample_dt`: the spacing of offered states [s] (the physics step).
  Recorder(const mjModel* m, const RecorderOptions& options, double sample_dt);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  // Whether a frame is due at simulated time t (compute overlays only then).
  bool Due(double t) const;
  // Renders the state of d once and writes it for every frame due at d->time.
  void Offer(const mjModel* m, mjData* d, const Overlays& overlays);
  // Closes the video (waits for ffmpeg; throws RenderError if it failed).
  RecordingSummary Finish();

  long frames() const { return frames_; }
  Renderer& renderer() { return *renderer_; }
  const RecorderOptions& options() const { return options_; }

 private:
  double FrameTime(long k) const { return options_.t0 + static_cast<double>(k) / options_.video.fps; }
  RecorderOptions options_;
  double half_dt_;
  std::unique_ptr<Renderer> renderer_;
  std::unique_ptr<VideoWriter> video_;
  Image frame_;  // the composed side-by-side frame
  mjData* model_data_ = nullptr;  // side_model: the robot at the ghost's pose
  long frames_ = 0;
  RecordingSummary summary_;
};

}  // namespace twip::render
