// Video of a closed-loop run (`twip run --video`, `twip render --run DIR`):
// the twin from the run's trace rows (sim/run_trace.h) with the overlays
//   - the analytic c-model as an orange ghost, started from a row's state
//     (the first, then every ghost_resync seconds) and driven by the
//     voltages the firmware applied (each row's u held until the next row,
//     as the PWM is);
//   - the firmware's estimated pose (x, y, theta, alpha): a blue rod along
//     the estimated body axis and a heading arrow on the floor;
//   - the tracker's measured poses as they arrive at the robot (cyan discs,
//     the last `tracker_trail`, the newest with a heading tick);
//   - the desired path (start, set points), a pole at each set point and
//     the current set point;
//   - during a push, a red arrow at the body along the force; during a
//     fault (the trace's `faults`), an amber disc under the robot and a
//     heads-up line naming it;
//   - a heads-up line: time, mode, command governor status, tilt;
//   - a legend of the overlays' colours, bottom left.
// Live and from the log the frames are built by the same RunFrames from the
// same rows, so they are the same pixels (tests/render/run_video_test.cc).
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "render/ghost.h"
#include "render/recorder.h"
#include "sim/run.h"
#include "sim/run_trace.h"

namespace twip::render {

// A fault of the run: what and when [s] (trace.json's `faults`).
struct FaultSpan {
  std::string kind;
  double start = 0, end = 0;
};

struct RunVideoOptions {
  RecorderOptions recorder;  // dir, size, rate, camera, side camera; mp4_name "run.mp4"
  bool ghost = true, estimate = true, tracker = true, path = true;
  bool events = true;  // push arrow, set-point poles, fault disc
  bool legend = true;
  // The ghost drawn this far to the twin's left [m] (along its axle), with
  // the same motion, so that it shows while the two agree; 0: over the twin.
  double ghost_beside = 0;
  std::vector<FaultSpan> faults;  // RenderRunLog reads them from trace.json
  int tracker_trail = 10;  // measured poses shown (0.2 s at 50 Hz)
  // The ghost restarts from the twin's state every this many seconds (0:
  // never). The c-model runs open loop on the firmware's voltages, and an
  // inverted pendulum amplifies any difference: from one start it falls
  // within about a second of a balancing run, so the default shows its
  // one-second predictions instead of a ghost lying on the floor.
  double ghost_resync = 1.0;  // [s]
  RunVideoOptions() { recorder.mp4_name = "run.mp4"; }
};

// Frames of a run from its rows, in order.
class RunFrames {
 public:
  RunFrames(const mjModel* m, const sim::TraceHeader& header, const RunVideoOptions& options);
  ~RunFrames();
  // One row; `tracker`: the tracker records known so far (those with
  // 0 <= t_arrival <= row.t_tick are drawn).
  void Add(const sim::TraceRow& row, const std::vector<sim::TrackerRecord>& tracker);
  RecordingSummary Finish();

 private:
  void Overlay(const sim::TraceRow& row, const std::vector<sim::TrackerRecord>& tracker);
  void StartGhost(const sim::TraceRow& row);
  const mjModel* m_;
  sim::TraceHeader h_;
  RunVideoOptions options_;
  sim::TwipLayout layout_;
  mjData* d_ = nullptr;  // the state shown (kinematics from the row's qpos)
  std::unique_ptr<Recorder> recorder_;
  std::unique_ptr<CModelGhost> ghost_;
  model::Params params_;  // the analytic model of the rendered robot
  double u_R_ = 0, u_L_ = 0, t_prev_ = 0;  // voltages held since the previous row
  double ghost_start_ = 0;                 // [s] the ghost's last start
  std::vector<mjtNum> ghost_shown_;        // the ghost's qpos moved beside the twin
  Overlays overlays_;
};

// The live video: an observer of RunClosedLoop.
class LiveRunVideo : public sim::RunObserver {
 public:
  explicit LiveRunVideo(const RunVideoOptions& options) : options_(options) {}
  void OnStart(const sim::RunScenario& rs, const sim::Twin& twin, const sim::PcLink& link) override;
  void OnTick(const sim::TickView& v) override;
  void OnTrackerImage(const sim::TrackerSample& s) override { tracker_.OnImage(s); }
  void OnSend(uint64_t id, double t_ready, const std::vector<uint8_t>& frame) override {
    tracker_.OnSend(id, t_ready, frame);
  }
  void OnEnd(const sim::Twin&, const sim::PcLink&) override;
  const RecordingSummary& summary() const { return summary_; }

 private:
  RunVideoOptions options_;
  const sim::PcLink* link_ = nullptr;
  sim::TrackerBook tracker_;
  std::unique_ptr<RunFrames> frames_;
  RecordingSummary summary_;
};

// Renders the run in folder `dir` (trace.json, trace.csv, tracker.csv of
// `twip run --out DIR`) with the model named in its trace (or `model` if not
// empty). Errors: sim::RunLogError naming the file, RenderError.
RecordingSummary RenderRunLog(const std::string& dir, const RunVideoOptions& options,
                              const std::string& model = "");

// Names for the heads-up line.
const char* ModeName(int mode);
const char* GovernorName(int status);

}  // namespace twip::render
