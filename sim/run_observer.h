// Hooks into a closed-loop run (sim/closed_loop.h) for everything that
// watches it without changing it: the summary metrics (sim/run_metrics.h),
// run.csv and telemetry.csv (sim/run_files.h), the trace (sim/run_trace.h),
// the live video (render/run_video.h). Observers only read; the run is the
// same with or without them, and an observer that is not there costs nothing.
#pragma once

#include <cstdint>
#include <vector>

#include "firmware/firmware.h"
#include "sim/firmware_hal.h"
#include "sim/ideal_loop.h"
#include "sim/pc_link.h"
#include "sim/tracker.h"
#include "sim/twin.h"

namespace twip::sim {

struct RunScenario;

// One 5 ms tick as the observers see it: after the controller's step.
struct TickView {
  int64_t tick = 0;
  double t_tick = 0;  // [s] robot-clock time of the tick
  const Twin& twin;   // at physics time twin.time(), the new PWM voltages in ctrl
  const TrueState& truth;  // ground truth at the tick (d: the loop's integral of v_d)
  const FirmwareHal& hal;  // the registers the controller read, the duties it wrote
  // The thesis firmware when it is the controller (its estimate, mode,
  // governor); nullptr with another controller.
  const firmware::Firmware* firmware = nullptr;
};

class RunObserver {
 public:
  virtual ~RunObserver() = default;
  // The start state is set (mj_forward done), before the first tick. The
  // link lives until OnEnd (its packet fates grow as the run goes).
  virtual void OnStart(const RunScenario&, const Twin&, const PcLink&) {}
  virtual void OnTick(const TickView&) {}
  // A 0x81 telemetry frame the PC decoded at the tick t_tick [s].
  virtual void OnTelemetry(double /*t_tick*/, const firmware::Telemetry&) {}
  // A tracker image was taken (before its packet is queued).
  virtual void OnTrackerImage(const TrackerSample&) {}
  // The PC hands a frame to the link: the link's packet id, ready time, bytes.
  virtual void OnSend(uint64_t /*id*/, double /*t_ready*/, const std::vector<uint8_t>& /*frame*/) {}
  // The run is over (the link's fates are final for what was sent).
  virtual void OnEnd(const Twin&, const PcLink&) {}
};

}  // namespace twip::sim
