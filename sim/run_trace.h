// The trace of a closed-loop run: what rendering it later (`twip render --run
// DIR`) and its report (scripts/run_report.py) need beyond run.csv, written at
// full precision (17 significant digits, so that a number read back is the
// number written and a frame rendered from the trace is the frame rendered
// live, tests/render/run_video_test.cc).
//
//   DIR/trace.json   nq, nv, the qpos/qvel addresses, timestep, the desired
//                    path (start and set points with their send times), the
//                    motor parameters of the power flows, model and scenario;
//   DIR/trace.csv    one row per tick (TraceRow);
//   DIR/tracker.csv  one row per tracker image: the measured and true pose,
//                    when it was taken, ready, arrived at the robot (or lost).
#pragma once

#include <array>
#include <cstdint>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "sim/run.h"
#include "sim/run_observer.h"

namespace twip::sim {

// The trace's mode of a run whose controller is not the thesis firmware
// (its estimate columns are then nan).
inline constexpr int kTraceNoFirmware = -1;

// One tick of the trace.
struct TraceRow {
  int64_t tick = 0;
  double t_tick = 0;                // [s] robot-clock tick time
  double t = 0;                     // [s] physics time of the state
  double u_R = 0, u_L = 0;          // [V] terminal voltages applied from t on (ctrl)
  int mode = 0, governor = 0;       // firmware::Mode (kTraceNoFirmware), controller::rt::GovernorStatus
  double V_D = 0, V_T = 0, eta_L = 0, eta_S = 0;  // governor's Lyapunov values, level sets
  double sp_x = 0, sp_y = 0, sp_theta = 0;        // the firmware's set point [m, m, rad]
  double est_x = 0, est_y = 0, est_theta = 0, est_alpha = 0;  // the firmware's estimate
  double v_d = 0;                   // [m/s] true forward speed of the axle
  double i_R = 0, i_L = 0;          // [A] true armature currents (act)
  std::vector<double> qpos, qvel;   // the twin's full state
};

struct TracePathPoint {
  double t = 0, x = 0, y = 0;  // [s] sent at t (the start point at 0)
};

struct TraceHeader {
  int nq = 0, nv = 0;
  double timestep = 0;     // [s] physics step
  double tick_period = 0;  // [s] nominal robot-clock tick (the spacing of the rows)
  double duration = 0;     // [s] of the run
  std::string model, scenario;
  std::vector<TracePathPoint> path;  // start position, then the set points
  std::vector<Push> pushes;          // the scenario's (the ghost receives them too)
  // The run's robot where it is not the model file's (the scenario's
  // "robot" section, a rollout's draw): rendering the trace builds it again.
  MjcfTargets variant;
  // Layout addresses (sim::TwipLayout) for readers without the model.
  int x = -1, y = -1, z = -1, theta = -1, alpha = -1, wheel_R = -1, wheel_L = -1;
};

struct TrackerRecord {
  uint32_t index = 0;               // T_k
  double t = 0;                     // [s] true time of the image
  double x = 0, y = 0, theta = 0;   // measured
  double x_true = 0, y_true = 0, theta_true = 0;
  double t_ready = -1;              // [s] ready at the PC (-1: not sent within the run)
  bool dropped = false;             // lost by the link
  double t_arrival = -1;            // [s] last byte at the robot (-1: not arrived)
};

// The tracker images of a run and what became of their packets: fed by the
// observer hooks, arrival times filled from the link's fates.
class TrackerBook {
 public:
  void OnImage(const TrackerSample& s);
  void OnSend(uint64_t id, double t_ready, const std::vector<uint8_t>& frame);
  // Fills t_arrival and dropped of the packets whose fate is known and whose
  // last byte reached the robot by time t.
  void Update(const PcLink& link, double t);
  const std::vector<TrackerRecord>& records() const { return images_; }

 private:
  std::vector<TrackerRecord> images_;
  std::map<uint32_t, size_t> by_index_;  // T_k -> images_
  std::map<uint64_t, size_t> pending_;   // link packet id -> images_, not yet arrived or lost
};

// Writes the three files (RunClosedLoop adds it when it has an output folder).
class TraceWriter : public RunObserver {
 public:
  explicit TraceWriter(const std::string& dir);
  void OnStart(const RunScenario& rs, const Twin& twin, const PcLink& link) override;
  void OnTick(const TickView& v) override;
  void OnTrackerImage(const TrackerSample& s) override;
  void OnSend(uint64_t id, double t_ready, const std::vector<uint8_t>& frame) override;
  void OnEnd(const Twin& twin, const PcLink& link) override;

 private:
  std::string dir_;
  std::ofstream csv_;
  TrackerBook tracker_;
};

// The header of a run of rs on twin (at its start state).
TraceHeader MakeTraceHeader(const RunScenario& rs, const Twin& twin);

// The row of the twin and firmware now (what TraceWriter writes).
TraceRow MakeTraceRow(int64_t tick, double t_tick, const Twin& twin, const firmware::Firmware* fw);

// The desired path of a scenario: the start position, then each set point.
std::vector<TracePathPoint> DesiredPath(const RunScenario& rs, const Twin& twin);

// Readers; errors (RunLogError) name the file, the line and the column.
struct RunLogError : std::runtime_error {
  using std::runtime_error::runtime_error;
};
TraceHeader ReadTraceHeader(const std::string& dir);
std::vector<TraceRow> ReadTrace(const std::string& dir, const TraceHeader& h);
std::vector<TrackerRecord> ReadTrackerLog(const std::string& dir);

}  // namespace twip::sim
