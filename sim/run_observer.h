// Hooks into a closed-loop run (sim/run.h) for what watches it without
// changing it: the trace log (sim/run_trace.h) and the live video
// (render/run_video.h). Observers only read; the run is the same with or
// without them.
#pragma once

#include <cstdint>
#include <vector>

#include "firmware/firmware.h"
#include "sim/pc_link.h"
#include "sim/tracker.h"
#include "sim/twin.h"

namespace twip::sim {

struct RunScenario;

class RunObserver {
 public:
  virtual ~RunObserver() = default;
  // The start state is set (mj_forward done), before the first tick. The
  // link lives until OnEnd (its packet fates grow as the run goes).
  virtual void OnStart(const RunScenario&, const Twin&, const PcLink&) {}
  // After the firmware's step of tick `tick` (robot-clock time t_tick); the
  // twin is at physics time twin.time() with the new PWM voltages in ctrl.
  virtual void OnTick(int64_t /*tick*/, double /*t_tick*/, const Twin&, const firmware::Firmware&) {}
  // A tracker image was taken (before its packet is queued).
  virtual void OnTrackerImage(const TrackerSample&) {}
  // The PC hands a frame to the link: the link's packet id, ready time, bytes.
  virtual void OnSend(uint64_t /*id*/, double /*t_ready*/, const std::vector<uint8_t>& /*frame*/) {}
  // The run is over (the link's fates are final for what was sent).
  virtual void OnEnd(const Twin&, const PcLink&) {}
};

}  // namespace twip::sim
