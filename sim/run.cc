#include "sim/run.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <memory>
#include <sstream>
#include <thread>
#include <tuple>

#include <nlohmann/json.hpp>

#include "estimator/codegen.h"
#include "estimator/generated/runtime_params.h"
#include "model/params.h"
#include "plugins/encoder_sensor.h"
#include "sim/clock_log.h"
#include "sim/control_sender.h"
#include "sim/firmware_hal.h"
#include "sim/ideal_loop.h"
#include "sim/output_file.h"
#include "sim/pc_link.h"
#include "sim/run_trace.h"
#include "sim/tracker.h"
#include "sim/scenario_json.h"
#include "sim/twin.h"

namespace twip::sim {

namespace fs = std::filesystem;
namespace {

using nlohmann::json;

double Num(const std::string& file, const std::string& field, const json& v, double lo, double hi,
           const char* what) {
  if (!v.is_number()) FailField(file, field, std::string("must be a number (") + what + ")");
  const double x = v.get<double>();
  if (!std::isfinite(x) || x < lo || x > hi) {
    std::ostringstream s;
    s << "must lie in [" << lo << ", " << hi << "] " << what << " (got " << x << ")";
    FailField(file, field, s.str());
  }
  return x;
}

// The run's own fields (docs/scenarios.md, "twip run"); the rest goes to
// ParseScenario, which checks it and rejects unknown fields.
constexpr const char* kRunFields[] = {"mode",     "setpoints", "commands",          "pushes",
                                     "settle_time", "firmware", "estimator_weights", "trajectory",
                                     "tracking_from", "robot"};

}  // namespace

RunScenario ParseRunScenario(const std::string& text, const std::string& path,
                             const std::string& default_model, const std::string& mjcf_dir) {
  json top = ParseScenarioObject(text, path);
  for (const char* k : {"randomize", "success"}) {
    if (top.contains(k)) {
      FailField(path, k, "is read by `twip rollout` (batches of randomized robots, docs/rollout.md); "
                    "`twip run` runs the nominal robot: remove it, or use `twip rollout replay --run I`");
    }
  }
  if (top.contains("input")) {
    FailField(path, "input", "is for the open-loop `twip sensors`; `twip run` is closed loop (use "
                        "mode, setpoints and commands)");
  }
  json own = json::object();
  for (const char* k : kRunFields) {
    if (top.contains(k)) {
      own[k] = top[k];
      top.erase(k);
    }
  }
  RunScenario r;
  r.base = ParseScenario(top.dump(), path, default_model, mjcf_dir,
                         std::vector<std::string>(std::begin(kRunFields), std::end(kRunFields)));
  if (own.contains("mode")) {
    const json& m = own["mode"];
    if (m == "balancing") {
      r.boot = firmware::Boot::kBalance;
    } else if (m == "idle") {
      r.boot = firmware::Boot::kIdle;
    } else {
      FailField(path, "mode", "must be \"balancing\" (arm when upright at start) or \"idle\" (got " +
                             m.dump() + ")");
    }
  }
  const double T = r.base.duration;
  if (own.contains("setpoints")) {
    const json& l = own["setpoints"];
    if (!l.is_array()) FailField(path, "setpoints", "must be a list of [t, x, y, theta_deg]");
    for (size_t i = 0; i < l.size(); ++i) {
      const std::string f = "setpoints[" + std::to_string(i) + "]";
      if (!l[i].is_array() || l[i].size() != 4) FailField(path, f, "must be [t, x, y, theta_deg] (s, m, m, deg)");
      TimedSetpoint s;
      s.t = Num(path, f + "[0]", l[i][0], 0, T, "s, within the duration");
      s.x = Num(path, f + "[1]", l[i][1], -100, 100, "m");
      s.y = Num(path, f + "[2]", l[i][2], -100, 100, "m");
      s.theta = Num(path, f + "[3]", l[i][3], -36000, 36000, "deg") * M_PI / 180.0;
      if (!r.setpoints.empty() && s.t < r.setpoints.back().t) FailField(path, f, "must not be earlier than the one before");
      r.setpoints.push_back(s);
    }
  }
  if (own.contains("commands")) {
    const json& l = own["commands"];
    if (!l.is_array()) FailField(path, "commands", "must be a list of [t, \"balance\" | \"disarm\"]");
    for (size_t i = 0; i < l.size(); ++i) {
      const std::string f = "commands[" + std::to_string(i) + "]";
      if (!l[i].is_array() || l[i].size() != 2 || !l[i][1].is_string()) {
        FailField(path, f, "must be [t, \"balance\" | \"disarm\"]");
      }
      TimedCommand c;
      c.t = Num(path, f + "[0]", l[i][0], 0, T, "s, within the duration");
      const std::string name = l[i][1].get<std::string>();
      if (name == "balance") {
        c.command = firmware::kCommandBalance;
      } else if (name == "disarm") {
        c.command = firmware::kCommandDisarm;
      } else {
        FailField(path, f + "[1]", "must be \"balance\" or \"disarm\" (got \"" + name + "\")");
      }
      if (!r.commands.empty() && c.t < r.commands.back().t) FailField(path, f, "must not be earlier than the one before");
      r.commands.push_back(c);
    }
  }
  if (own.contains("pushes")) {
    const json& l = own["pushes"];
    if (!l.is_array()) FailField(path, "pushes", "must be a list of [t, duration, f_x, f_y] (s, s, N, N)");
    for (size_t i = 0; i < l.size(); ++i) {
      const std::string f = "pushes[" + std::to_string(i) + "]";
      if (!l[i].is_array() || l[i].size() != 4) FailField(path, f, "must be [t, duration, f_x, f_y] (s, s, N, N)");
      Push p;
      p.t = Num(path, f + "[0]", l[i][0], 0, T, "s, within the duration");
      p.duration = Num(path, f + "[1]", l[i][1], 0, 10, "s");
      p.f_x = Num(path, f + "[2]", l[i][2], -100, 100, "N");
      p.f_y = Num(path, f + "[3]", l[i][3], -100, 100, "N");
      r.pushes.push_back(p);
    }
  }
  if (own.contains("settle_time")) {
    r.settle_time = Num(path, "settle_time", own["settle_time"], 0, T, "s");
    if (T - r.settle_time < kMinHoldWindow) {
      std::ostringstream msg;
      msg << "leaves " << T - r.settle_time << " s of the " << T << " s run for the settled metrics; they "
          << "need at least " << kMinHoldWindow << " s: lower settle_time or lengthen the duration";
      FailField(path, "settle_time", msg.str());
    }
  }
  if (own.contains("tracking_from")) {
    r.tracking_from = Num(path, "tracking_from", own["tracking_from"], 0, T, "s, within the duration");
  }
  r.params.dt = static_cast<float>(r.base.clock.nominal_period);
  r.params.marker_x = static_cast<float>(r.base.tracker.marker[0]);
  r.params.marker_z = static_cast<float>(r.base.tracker.marker[2]);
  if (own.contains("firmware")) {
    const json& fw = own["firmware"];
    if (!fw.is_object()) FailField(path, "firmware", "must be a JSON object");
    for (auto it = fw.begin(); it != fw.end(); ++it) {
      const std::string f = "firmware." + it.key();
      if (it.key() == "fall_tilt_deg") {
        r.params.fall_tilt_limit = static_cast<float>(Num(path, f, *it, 1, 90, "deg") * M_PI / 180);
      } else if (it.key() == "arm_tilt_deg") {
        r.params.arm_tilt_limit = static_cast<float>(Num(path, f, *it, 0, 90, "deg") * M_PI / 180);
      } else if (it.key() == "estimator") {
        const std::string v = it->is_string() ? it->get<std::string>() : it->dump();
        if (v == "cqlkf") {
          r.params.delay_mode = 0;
        } else if (v == "at_arrival") {
          r.params.delay_mode = 1;
        } else if (v == "constant_delay") {
          r.params.delay_mode = 2;
        } else {
          FailField(path, f, "must be \"cqlkf\" (time stamps, 6.3), \"at_arrival\" (baseline a) or "
                        "\"constant_delay\" (baseline b) (got " + it->dump() + ")");
        }
      } else if (it.key() == "constant_delay_ms") {
        const double ms = Num(path, f, *it, 0, 315, "ms, within the CQLKF's 320 ms buffer");
        r.params.constant_delay_steps =
            static_cast<uint8_t>(std::lround(ms / 1000.0 / r.params.dt));
      } else if (it.key() == "clock") {
        const std::string v = it->is_string() ? it->get<std::string>() : it->dump();
        r.clock_exact = false;
        if (v == "estimated") {
          r.params.clock_estimation = true;
        } else if (v == "first_packet") {
          r.params.clock_estimation = false;
        } else if (v == "exact") {
          r.params.clock_estimation = false;
          r.clock_exact = true;
        } else {
          FailField(path, f, "must be \"estimated\" (Chapter 7), \"first_packet\" (fixed from the "
                        "first packet) or \"exact\" (the true parameters, the comparison setting "
                        "of thesis 6.4) (got " + it->dump() + ")");
        }
      } else if (it.key() == "setpoint_guidance") {
        const std::string v = it->is_string() ? it->get<std::string>() : it->dump();
        if (v == "final_approach") {
          r.params.setpoint_final_approach = true;
        } else if (v == "thesis") {
          r.params.setpoint_final_approach = false;
        } else {
          FailField(path, f, "must be \"final_approach\" (the default: drive to the point, turn in "
                        "place, docs/decisions.md) or \"thesis\" (the near regime (5.13)-(5.15)) "
                        "(got " + it->dump() + ")");
        }
      } else if (it.key() == "telemetry_every") {
        const double n = Num(path, f, *it, 0, 1000, "ticks");
        if (n != std::floor(n)) FailField(path, f, "must be an integer number of ticks");
        r.params.telemetry_every = static_cast<uint16_t>(n);
      } else {
        FailField(path, f, "is not known here (known: arm_tilt_deg, clock, constant_delay_ms, "
                      "estimator, fall_tilt_deg, setpoint_guidance, telemetry_every)");
      }
    }
  }
  if (own.contains("trajectory")) {
    const json& tj = own["trajectory"];
    const char* known = "t, file, figure_eight, offset, repeat, shift";
    if (!tj.is_object()) {
      FailField(path, "trajectory", std::string("must be an object with the fields ") + known +
                                   " (docs/scenarios.md)");
    }
    TrajectorySource& f = r.trajectory_source;
    bool have_file = false, have_eight = false;
    for (auto it = tj.begin(); it != tj.end(); ++it) {
      const std::string k = it.key(), fk = "trajectory." + k;
      if (k == "t") {
        f.t = Num(path, fk, *it, 0, T, "s, within the duration");
      } else if (k == "file") {
        if (!it->is_string() || it->get<std::string>().empty())
          FailField(path, fk, "must name a trajectory file (docs/trajectory.md), relative to the "
                         "scenario's folder, e.g. \"../trajectory/reference/reference.csv\"");
        const fs::path p = it->get<std::string>();
        f.file = (p.is_absolute() || path.empty()) ? p.string()
                                                   : (fs::path(path).parent_path() / p).string();
        if (!fs::exists(f.file))
          FailField(path, fk, "'" + f.file + "' does not exist (paths are relative to the scenario's folder)");
        have_file = true;
      } else if (k == "figure_eight") {
        if (!it->is_object())
          FailField(path, fk, "must be an object {\"half_width\", \"half_height\", \"period\", "
                         "\"ramp\", \"duration\"} (controller/reference_trajectory.h)");
        controller::FigureEightOptions& o = f.figure_eight;
        for (auto e = it->begin(); e != it->end(); ++e) {
          const std::string ek = fk + "." + e.key();
          if (e.key() == "half_width") {
            o.half_width = Num(path, ek, *e, 0.05, 10, "m");
          } else if (e.key() == "half_height") {
            o.half_height = Num(path, ek, *e, 0.05, 10, "m");
          } else if (e.key() == "period") {
            o.period = Num(path, ek, *e, 1, 1000, "s");
          } else if (e.key() == "ramp") {
            o.ramp = Num(path, ek, *e, 0, 100, "s");
          } else if (e.key() == "duration") {
            o.duration = Num(path, ek, *e, 0.1, 3600, "s");
          } else {
            FailField(path, ek, "is not known here (known: half_width, half_height, period, ramp, duration)");
          }
        }
        have_eight = true;
      } else if (k == "offset") {
        if (!it->is_object())
          FailField(path, fk, "must be an object {\"x\", \"y\", \"theta_deg\"}: the trajectory "
                         "rotated by theta_deg about the origin, then shifted by x, y");
        for (auto e = it->begin(); e != it->end(); ++e) {
          const std::string ek = fk + "." + e.key();
          if (e.key() == "x") {
            f.offset_x = Num(path, ek, *e, -1000, 1000, "m");
          } else if (e.key() == "y") {
            f.offset_y = Num(path, ek, *e, -1000, 1000, "m");
          } else if (e.key() == "theta_deg") {
            f.offset_theta = Num(path, ek, *e, -360, 360, "deg") * M_PI / 180.0;
          } else {
            FailField(path, ek, "is not known here (known: x, y, theta_deg)");
          }
        }
      } else if (k == "shift") {
        if (!it->is_object())
          FailField(path, fk, "must be an object {\"t\", \"x\", \"y\"}: from t [s after the "
                         "trajectory's start] on the PC sends it shifted by x, y [m] (5.8.5)");
        bool have_t = false;
        for (auto e = it->begin(); e != it->end(); ++e) {
          const std::string ek = fk + "." + e.key();
          if (e.key() == "t") {
            f.shift_t = Num(path, ek, *e, 0, T, "s after the trajectory's start");
            have_t = true;
          } else if (e.key() == "x") {
            f.shift_x = Num(path, ek, *e, -1000, 1000, "m");
          } else if (e.key() == "y") {
            f.shift_y = Num(path, ek, *e, -1000, 1000, "m");
          } else {
            FailField(path, ek, "is not known here (known: t, x, y)");
          }
        }
        if (!have_t) FailField(path, fk + ".t", "is missing: when the shift starts [s after the trajectory's start]");
      } else if (k == "repeat") {
        const double n = Num(path, fk, *it, 1, 10000, "copies of the file's repeatable section");
        if (n != std::floor(n)) FailField(path, fk, "must be an integer");
        f.repeat = static_cast<int>(n);
      } else {
        FailField(path, fk, std::string("is not known here (known: ") + known + ")");
      }
    }
    if (have_file == have_eight)
      FailField(path, "trajectory", "needs exactly one of \"file\" (a trajectory file) and "
                               "\"figure_eight\" (the analytic eight)");
    if (have_eight && f.repeat > 1)
      FailField(path, "trajectory.repeat", "needs a trajectory file with a repeatable section");
    try {
      r.trajectory = std::make_shared<const trajectory::Trajectory>(LoadTrajectory(f));
    } catch (const trajectory::TrajectoryFileError& e) {
      FailField(path, "trajectory.file", e.what());
    } catch (const std::invalid_argument& e) {
      FailField(path, have_file ? "trajectory.file" : "trajectory.figure_eight", e.what());
    }
    r.has_trajectory = true;
  }
  if (own.contains("robot")) {
    r.robot = ParseRobotSection(own["robot"], path);
    const MjcfTargets& file = FileMjcfTargets(r.base.model);
    r.mjcf_attributes = MjcfAttributesFor(file, ApplyRobot(file, r.robot));
  }
  if (own.contains("estimator_weights")) {
    const json& w = own["estimator_weights"];
    // A preset, "twin" (estimator::TwinTunedInputs, the generated header's
    // design) or "table_c2" (the thesis's Table C.2, EstimatorInputs{}), or an
    // object of weights over the "twin" set.
    estimator::EstimatorInputs in = estimator::TwinTunedInputs();
    if (w.is_string()) {
      const std::string preset = w.get<std::string>();
      if (preset == "table_c2") {
        in = estimator::EstimatorInputs{};
      } else if (preset != "twin") {
        FailField(path, "estimator_weights", "must be \"twin\" (the default), \"table_c2\" (the thesis's "
                                             "Table C.2) or an object of Table C.2 weights (got \"" +
                                                 preset + "\")");
      }
    } else if (!w.is_object()) {
      FailField(path, "estimator_weights", "must be \"table_c2\", \"twin\" or a JSON object of Table C.2 weights");
    }
    for (auto it = w.begin(); w.is_object() && it != w.end(); ++it) {
      const auto& names = estimator::EstimatorWeightNames();
      if (std::find(names.begin(), names.end(), it.key()) == names.end()) {
        std::string known;
        for (const std::string& n : names) known += (known.empty() ? "" : ", ") + n;
        FailField(path, "estimator_weights." + it.key(), "is not a weight of Table C.2 (known: " + known + ")");
      }
      estimator::EstimatorWeight(in, it.key()) = Num(path, "estimator_weights." + it.key(), *it, 0, 1e300, "positive");
    }
    try {
      r.cqlkf = std::make_shared<const estimator::rt::CqlkfParams>(
          estimator::MakeRuntimeParams(estimator::DesignEstimator(in)));
    } catch (const std::exception& e) {
      FailField(path, "estimator_weights", std::string("give no estimator: ") + e.what());
    }
    r.params.cqlkf = r.cqlkf.get();
  }
  return r;
}

RunScenario LoadRunScenario(const std::string& path, const std::string& default_model,
                            const std::string& mjcf_dir) {
  std::ifstream in(path);
  if (!in) throw ScenarioError(path + ": cannot read the scenario file");
  std::stringstream text;
  text << in.rdbuf();
  return ParseRunScenario(text.str(), path, default_model, mjcf_dir);
}

namespace {

Pose PoseOf(const mjData* d, const TwipLayout& L) {
  return {d->time, d->qpos[L.x], d->qpos[L.y], d->qpos[L.z], d->qpos[L.theta], d->qpos[L.alpha]};
}

std::ofstream Open(const std::filesystem::path& p) {
  std::ofstream out = OpenOutput(p);
  out << std::setprecision(9);
  return out;
}

// "From when on does a condition hold for good": the last tick it did not
// hold, and whether it does not at the end. Settled(t0, dt) is the time
// after t0 from which it holds to the end, -1 if it does not hold at the end.
struct HoldsFromTracker {
  double last_violated = -1;  // [s]
  bool violated_at_end = false;
  void Tick(double t, bool violated) {
    if (violated) last_violated = t;
    violated_at_end = violated;
  }
  double Settled(double t0, double dt) const {
    if (violated_at_end) return -1;
    return last_violated < 0 ? 0.0 : last_violated + dt - t0;
  }
};

// A packet the PC side sends when it is ready (tracker samples, set points, commands).
struct Outgoing {
  double t_ready;
  std::vector<uint8_t> bytes;
};

}  // namespace

double HoldFrom(const RunScenario& rs) {
  return rs.setpoints.empty() ? rs.settle_time : rs.setpoints.back().t + rs.settle_time;
}

double PhysicsStepForTicks(double step, const RobotClock& clock) {
  const double n = std::max(1.0, std::round(clock.true_period() / step));
  return clock.true_period() / n;
}

RunSummary RunClosedLoop(const RunScenario& rs, const std::string& dir,
                          const std::vector<RunObserver*>& observers) {
  namespace fs = std::filesystem;
  const Scenario& sc = rs.base;
  const auto wall0 = std::chrono::steady_clock::now();
  Twin twin = rs.mjcf_attributes.empty() && rs.mjcf_edits.empty()
                  ? Twin(sc.model)
                  : Twin(LoadMjcfVariant(sc.model, rs.mjcf_edits, rs.mjcf_attributes),
                         sc.model + " (perturbed)");
  mjModel* m = twin.model();
  mjData* d = twin.data();
  const TwipLayout& L = twin.layout();
  // Physics steps that divide the robot's true tick (PhysicsStepForTicks), so
  // that every tick reads its registers at its own instant; through
  // SetTimestep, so the motors' handed-over damping is that of the new step.
  twin.SetTimestep(PhysicsStepForTicks(m->opt.timestep, sc.clock));
  ResetToStart(sc, twin);
  plugins::ReseedSensors(m, d, sc.sensor_seed);
  mj_forward(m, d);

  FirmwareHal hal(&twin);
  firmware::Firmware fw;
  firmware::FirmwareParams params = rs.params;
  if (rs.clock_exact) params.clock_given = ToClockParams(TrueClock(sc.clock, sc.tracker));
  fw.Init(&hal, params, rs.boot);
  Tracker tracker(sc.tracker);
  PcLink link(sc.link);
  firmware::FrameParser pc_rx;  // the PC's decoder of the telemetry (robot -> PC is not delayed here)
  // Observers: the trace (with an output folder), then the caller's.
  std::unique_ptr<TraceWriter> trace;
  std::vector<RunObserver*> obs;
  if (!dir.empty()) {
    trace = std::make_unique<TraceWriter>(dir);
    obs.push_back(trace.get());
  }
  obs.insert(obs.end(), observers.begin(), observers.end());
  for (RunObserver* o : obs) o->OnStart(rs, twin, link);

  // PC packets in time order: trajectory points and tracker samples (as
  // taken) once each, set points and commands through the control channel,
  // which re-sends each until the telemetry acknowledges it.
  std::multimap<double, std::vector<uint8_t>> pending;
  ControlSender control;
  {
    size_t is = 0, ic = 0;
    while (is < rs.setpoints.size() || ic < rs.commands.size()) {
      // At equal times the scenario's set point goes first.
      if (ic == rs.commands.size() ||
          (is < rs.setpoints.size() && rs.setpoints[is].t <= rs.commands[ic].t)) {
        const TimedSetpoint& s = rs.setpoints[is++];
        control.Add(s.t, firmware::Setpoint{static_cast<float>(s.x), static_cast<float>(s.y),
                                            static_cast<float>(s.theta)});
      } else {
        const TimedCommand& c = rs.commands[ic++];
        control.Add(c.t, firmware::ModeCommand{c.command});
      }
    }
  }
  uint8_t traj_seq = 0;
  if (rs.has_trajectory) {  // point n handed to the link at t + 20 ms n
    const std::vector<firmware::TrajectoryPoint> pts = TrajectoryPoints(*rs.trajectory);
    {  // the trajectory must start where the robot stands (or the offset is wrong)
      const firmware::TrajectoryPoint& p0 = pts.front();
      const double gap = std::hypot(p0.x - d->qpos[L.x], p0.y - d->qpos[L.y]);
      const double turn = std::abs(std::remainder(p0.theta - d->qpos[L.theta], 2 * M_PI));
      if (gap > 0.1 || turn > 10 * M_PI / 180) {
        std::ostringstream msg;
        msg << sc.file << ": field 'trajectory.offset': the trajectory starts at (" << p0.x << ", "
          << p0.y << " m, " << p0.theta * 180 / M_PI << " deg), the robot at (" << d->qpos[L.x]
          << ", " << d->qpos[L.y] << " m, " << d->qpos[L.theta] * 180 / M_PI
          << " deg); place the trajectory at the start (within 0.1 m and 10 deg) with the offset";
        throw ScenarioError(msg.str());
      }
    }
    const double period = firmware::kTrajectoryTicks * sc.clock.nominal_period;
    const TrajectorySource& src = rs.trajectory_source;
    for (firmware::TrajectoryPoint p : pts) {
      if (src.Shifted(p.n, period)) {  // (5.8.5)
        p.x += static_cast<float>(src.shift_x);
        p.y += static_cast<float>(src.shift_y);
      }
      pending.emplace(rs.trajectory_source.t + period * p.n, FrameOf(p, traj_seq++));
    }
  }

  std::ofstream csv, tel;
  if (!dir.empty()) {
    fs::create_directories(dir);
    csv = Open(fs::path(dir) / "run.csv");
    tel = Open(fs::path(dir) / "telemetry.csv");
    csv << "tick,t_tick,t,x,y,theta,alpha,v_alpha,d,v_d,v_theta,i_R,i_L,u_R,u_L,duty_R,duty_L,"
           "mode,governor,est_alpha,est_v_alpha,est_d,est_v_d,est_x,est_y,est_theta,est_v_theta,"
           "est_i_R,est_i_L,des_x,des_y,des_theta,des_alpha,des_v_alpha,des_v_d,des_v_theta,"
           "des_i_R,des_i_L\n";
    tel << "tick,mode,flags,duty_R,duty_L,alpha,v_alpha,d,v_d,x,y,theta,v_theta,governor,falls,"
           "packets,crc_errors,rejected,seq_gaps,tracker_index,control_seq,control_duplicates\n";
  }

  RunSummary sum;
  const double h = m->opt.timestep;
  // The hold metrics: the axle's distance from where it is told to stay (its
  // start, or the last set point in a run with set points), from HoldFrom on.
  const double hold_x = rs.setpoints.empty() ? d->qpos[L.x] : rs.setpoints.back().x;
  const double hold_y = rs.setpoints.empty() ? d->qpos[L.y] : rs.setpoints.back().y;
  const double hold_from = HoldFrom(rs);
  double d_true = 0;
  double hold_sq = 0, alpha_sq = 0;
  size_t n_settled = 0;
  double est_a_sq = 0, est_d_sq = 0, est_v_sq = 0;
  size_t n_est = 0;
  double sq_x = 0, sq_y = 0, sq_th = 0, sq_a = 0, sq_va = 0, sq_vd = 0, sq_vt = 0, sq_i = 0;
  size_t n_est_settled = 0;
  size_t clock_checked = 0, n_clock = 0;
  double clock_sq = 0;
  HoldsFromTracker setpoint_band;  // within 1 cm / 1 deg of the last set point
  HoldsFromTracker shift_released, shift_band;  // trajectory.shift: governor off; Table 5.1's band
  const estimator::rt::CqlkfParams& kp = rs.params.cqlkf ? *rs.params.cqlkf : estimator::gen::kCqlkf;
  const double R_M = model::Params{}.R_M;
  double d_est_offset = 0;  // the estimate's d starts at its own zero
  bool have_d_offset = false;
  double prev_omega_R = 0, prev_omega_L = 0;  // [rad/s] the last tick's estimated wheel speeds
  int64_t tick = 0;
  std::vector<TrackerSample> images;
  size_t sent_images = 0;
  std::vector<ByteArrival> bytes;
  std::vector<std::pair<double, std::vector<uint8_t>>> ctl_out;
  const double fall_limit = rs.params.fall_tilt_limit;

  double t_decode = 0;  // [s] the tick whose telemetry is decoded
  auto decode_telemetry = [&]() {
    const std::vector<uint8_t> tx = hal.TakeTx();
    pc_rx.Feed(tx.data(), tx.size(), [&](const firmware::Packet& f) {
      firmware::Telemetry rx;
      if (!rx.Decode(f)) return;
      ++sum.telemetry_frames;
      control.OnTelemetry(t_decode, rx);
      if (!tel.is_open()) return;
      tel << rx.tick << ',' << int(rx.mode) << ',' << int(rx.flags) << ',' << rx.duty_R << ','
          << rx.duty_L;
      for (float v : {rx.alpha, rx.v_alpha, rx.d, rx.v_d, rx.x, rx.y, rx.theta, rx.v_theta}) {
        tel << ',' << v;
      }
      tel << ',' << int(rx.governor) << ',' << int(rx.falls) << ',' << rx.packets << ','
          << rx.crc_errors << ',' << rx.rejected << ',' << rx.seq_gaps << ',' << rx.tracker_index
          << ',' << ((rx.flags & firmware::kTelemetryControlSeen) ? int(rx.control_seq) : -1) << ','
          << int(rx.control_duplicates) << '\n';
    });
  };

  while (d->time < sc.duration - 0.5 * h) {
    const double t = d->time;
    const bool forwarded = sc.clock.TickTime(tick) <= t + 1e-9;
    if (forwarded) {
      mj_forward(m, d);  // the registers at t, under the voltages held since the last tick
      while (sc.clock.TickTime(tick) <= t + 1e-9) {
        const double t_tick = sc.clock.TickTime(tick);
        bytes.clear();
        link.Receive(t_tick, &bytes);
        for (const ByteArrival& b : bytes) hal.Receive(b.byte);
        fw.Step();
        t_decode = t_tick;
        decode_telemetry();
        // The firmware's time conversion of the images taken so far.
        for (; clock_checked < images.size(); ++clock_checked) {
          const TrackerSample& im = images[clock_checked];
          if (!fw.clock().valid || im.t < rs.settle_time) continue;
          const double err = TimeConversionError(fw.clock(), im, sc.clock);  // sim/clock_log.h
          clock_sq += err * err;
          ++n_clock;
          sum.clock_error_max = std::max(sum.clock_error_max, std::abs(err));
          sum.clock_error_last = err;
        }
        // Ground truth beside what the firmware has.
        const TrueState s = ReadTrueState(twin, d_true);
        const firmware::StateEstimate& e = fw.estimate();
        const firmware::StepOutput& o = fw.output();
        const bool armed = fw.mode() == firmware::Mode::kBalancing ||
                           fw.mode() == firmware::Mode::kSetpoint ||
                           fw.mode() == firmware::Mode::kTrajectory;
        sum.max_abs_alpha = std::max(sum.max_abs_alpha, std::abs(s.alpha));
        if (fw.mode() == firmware::Mode::kFallen && !sum.firmware_fall) {
          sum.firmware_fall = true;
          sum.t_fall = t_tick;
          sum.alpha_at_fall = s.alpha;
        }
        if (std::abs(s.alpha) > fall_limit) sum.fell = true;
        if (armed) {
          if (!have_d_offset) {
            d_est_offset = s.d - e.d;
            have_d_offset = true;
          }
          const double ea = e.alpha - s.alpha;
          est_a_sq += ea * ea;
          sum.est_alpha_max = std::max(sum.est_alpha_max, std::abs(ea));
          const double ed = e.d + d_est_offset - s.d;
          est_d_sq += ed * ed;
          const double ev = e.v_d - s.v_d;
          est_v_sq += ev * ev;
          ++n_est;
          if (t_tick >= rs.settle_time) {
            const double ex = e.x - s.x, ey = e.y - s.y;
            const double eth = WrapAngle(e.theta - s.theta);
            sq_x += ex * ex;
            sq_y += ey * ey;
            sq_th += eth * eth;
            sq_a += ea * ea;
            sq_va += (e.v_alpha - s.v_alpha) * (e.v_alpha - s.v_alpha);
            sq_vd += ev * ev;
            sq_vt += (e.v_theta - s.v_theta) * (e.v_theta - s.v_theta);
            // The observer's currents are those of u_O = u - u_F (6.10): the
            // friction compensation's share u_F / R_M is added back (3.67),
            // the share of the voltage that drove the current to this tick,
            // u_F at the previous tick's estimate (the one the controller and
            // the observer's u_O used), not this tick's (near zero wheel speed
            // the two differ by up to 2 u_coulomb / R_M = 0.35 A).
            const double iR = e.i_R + kp.u_coulomb * std::tanh(kp.d_0 * prev_omega_R) / R_M;
            const double iL = e.i_L + kp.u_coulomb * std::tanh(kp.d_0 * prev_omega_L) / R_M;
            sq_i += 0.5 * ((iR - s.i_R) * (iR - s.i_R) + (iL - s.i_L) * (iL - s.i_L));
            sum.est_pos_max_settled = std::max(sum.est_pos_max_settled, std::hypot(ex, ey));
            ++n_est_settled;
          }
        }
        if (!rs.setpoints.empty() && t_tick >= rs.setpoints.back().t) {
          const TimedSetpoint& sp = rs.setpoints.back();
          const bool outside = std::hypot(s.x - sp.x, s.y - sp.y) >= kArrivePosition ||
                               std::abs(WrapAngle(s.theta - sp.theta)) >= kArriveHeading;
          setpoint_band.Tick(t_tick, outside);
        }
        if (t_tick >= hold_from) {
          const double r = std::hypot(s.x - hold_x, s.y - hold_y);
          sum.hold_max = std::max(sum.hold_max, r);
          hold_sq += r * r;
          sum.alpha_max_settled = std::max(sum.alpha_max_settled, std::abs(s.alpha));
          alpha_sq += s.alpha * s.alpha;
          ++n_settled;
        }
        if (fw.mode() == firmware::Mode::kTrajectory &&
            (sum.shift.t >= 0 ||
             rs.trajectory_source.Shifted(fw.desired().n,
                                          firmware::kTrajectoryTicks * sc.clock.nominal_period))) {
          auto& sh = sum.shift;
          if (sh.t < 0) sh.t = t_tick;
          const firmware::TrajectoryPoint& dp = fw.desired();
          const bool active = o.governor != controller::rt::GovernorStatus::kInactive;
          if (active) ++sh.active_ticks;
          shift_released.Tick(t_tick, active);
          shift_band.Tick(t_tick, std::hypot(s.x - dp.x, s.y - dp.y) >= kTable51Position ||
                                      std::abs(WrapAngle(s.theta - dp.theta)) >= kTable51Heading);
          sh.max_e_d = std::max(sh.max_e_d, std::abs(static_cast<double>(o.e_d)));
          sh.max_e_C_d = std::max(sh.max_e_C_d, std::abs(static_cast<double>(o.e_C_d)));
          if (o.eta_L > 0) sh.max_V_over_eta_L = std::max(sh.max_V_over_eta_L, double(o.V_T) / o.eta_L);
          sh.max_alpha = std::max(sh.max_alpha, std::abs(s.alpha));
          if (o.saturated) ++sh.saturated_ticks;
        }
        if (fw.mode() == firmware::Mode::kTrajectory && t_tick >= rs.tracking_from) {
          auto& tr = sum.tracking;
          const firmware::TrajectoryPoint& dp = fw.desired();
          // |e| into its maximum, e^2 into its sum (the RMS at the end).
          auto add = [](double err, double& max, double& sum_sq) {
            max = std::max(max, std::abs(err));
            sum_sq += err * err;
          };
          add(s.x - dp.x, tr.x_max, tr.x_rms);
          add(s.y - dp.y, tr.y_max, tr.y_rms);
          add(WrapAngle(s.theta - dp.theta), tr.theta_max, tr.theta_rms);
          add(s.alpha - dp.alpha, tr.alpha_max, tr.alpha_rms);
          add(s.v_alpha - dp.v_alpha, tr.v_alpha_max, tr.v_alpha_rms);
          add(s.v_d - dp.v_d, tr.v_d_max, tr.v_d_rms);
          add(s.v_theta - dp.v_theta, tr.v_theta_max, tr.v_theta_rms);
          add(s.i_R - dp.i_R, tr.i_R_max, tr.i_R_rms);
          add(s.i_L - dp.i_L, tr.i_L_max, tr.i_L_rms);
          ++tr.ticks;
        }
        if (csv.is_open()) {
          csv << tick << ',' << t_tick << ',' << t << ',' << s.x << ',' << s.y << ',' << s.theta
              << ',' << s.alpha << ',' << s.v_alpha << ',' << s.d << ',' << s.v_d << ','
              << s.v_theta << ',' << s.i_R << ',' << s.i_L << ',' << o.u.u_R << ',' << o.u.u_L
              << ',' << hal.duty_R() << ',' << hal.duty_L() << ',' << int(fw.mode()) << ','
              << int(o.governor) << ',' << e.alpha << ',' << e.v_alpha << ',' << e.d << ','
              << e.v_d << ',' << e.x << ',' << e.y << ',' << e.theta << ',' << e.v_theta << ','
              << e.i_R << ',' << e.i_L << ',' << fw.desired().x << ',' << fw.desired().y << ','
              << fw.desired().theta << ',' << fw.desired().alpha << ',' << fw.desired().v_alpha << ','
              << fw.desired().v_d << ',' << fw.desired().v_theta << ',' << fw.desired().i_R << ','
              << fw.desired().i_L << '\n';
        }
        for (RunObserver* ob : obs) ob->OnTick(tick, t_tick, twin, fw);
        prev_omega_R = e.omega_delta_R;
        prev_omega_L = e.omega_delta_L;
        ++tick;
      }
    }
    double fx = 0, fy = 0;
    for (const Push& p : rs.pushes) {
      if (t >= p.t && t < p.t + p.duration) {
        fx += p.f_x;
        fy += p.f_y;
      }
    }
    if (rs.speed > 0) {  // hold the wall clock back to simulated time / speed
      const auto due = wall0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                   std::chrono::duration<double>(t / rs.speed));
      std::this_thread::sleep_until(due);
    }
    d->xfrc_applied[6 * L.body + 0] = fx;
    d->xfrc_applied[6 * L.body + 1] = fy;
    const Pose p0 = PoseOf(d, L);
    const double v0 = twin.v_d();
    if (forwarded && !rs.full_step_at_ticks) {
      twin.StepAfterForward();  // only ctrl and xfrc_applied changed since the tick's mj_forward
    } else {
      mj_step(m, d);
    }
    d_true += 0.5 * (v0 + twin.v_d()) * h;
    const Pose p1 = PoseOf(d, L);
    tracker.Collect(p0, p1, &images);
    for (; sent_images < images.size(); ++sent_images) {
      const TrackerSample& im = images[sent_images];
      for (RunObserver* ob : obs) ob->OnTrackerImage(im);
      const firmware::TrackerSample tp{im.index, static_cast<float>(im.x), static_cast<float>(im.y),
                                       static_cast<float>(im.theta)};
      pending.emplace(im.t + sc.tracker.latency, FrameOf(tp, static_cast<uint8_t>(sent_images & 0xff)));
    }
    // Set points and commands due (first copies and re-sends), then
    // everything ready by now goes into the link, in time order.
    ctl_out.clear();
    control.Poll(t, p1.t, &ctl_out);
    for (auto& [t_ready, frame] : ctl_out) pending.emplace(t_ready, std::move(frame));
    while (!pending.empty() && pending.begin()->first <= p1.t) {
      const uint64_t id = link.Send(pending.begin()->first, pending.begin()->second);
      for (RunObserver* ob : obs) ob->OnSend(id, pending.begin()->first, pending.begin()->second);
      pending.erase(pending.begin());
    }
  }

  for (RunObserver* ob : obs) ob->OnEnd(twin, link);
  sum.ticks = static_cast<size_t>(tick);
  sum.final_mode = fw.mode();
  sum.counters = fw.counters();
  sum.control.packets = control.records().size();
  sum.control.sends = control.sends();
  sum.control.acked = control.acked();
  sum.control.given_up = control.given_up();
  sum.control.unacknowledged = control.unacknowledged();
  sum.control.max_ack_delay = control.max_ack_delay();
  if (sum.firmware_fall) sum.fell = true;
  sum.hold_ticks = n_settled;
  if (n_settled > 0) {
    sum.hold_rms = std::sqrt(hold_sq / n_settled);
    sum.alpha_rms_settled = std::sqrt(alpha_sq / n_settled);
  }
  if (n_est > 0) {
    sum.est_alpha_rms = std::sqrt(est_a_sq / n_est);
    sum.est_d_rms = std::sqrt(est_d_sq / n_est);
    sum.est_v_d_rms = std::sqrt(est_v_sq / n_est);
  }
  if (n_est_settled > 0) {
    auto rms = [&](double q) { return std::sqrt(q / static_cast<double>(n_est_settled)); };
    auto& r = sum.est_rms_settled;
    r.x = rms(sq_x);
    r.y = rms(sq_y);
    r.pos = rms(sq_x + sq_y);
    r.theta = rms(sq_th);
    r.alpha = rms(sq_a);
    r.v_alpha = rms(sq_va);
    r.v_d = rms(sq_vd);
    r.v_theta = rms(sq_vt);
    r.i = rms(sq_i);
  }
  sum.cqlkf = fw.cqlkf().counters();
  if (sum.tracking.ticks > 0) {
    auto& tr = sum.tracking;
    const double n = static_cast<double>(tr.ticks);
    for (double* v : {&tr.x_rms, &tr.y_rms, &tr.theta_rms, &tr.alpha_rms, &tr.v_alpha_rms,
                      &tr.v_d_rms, &tr.v_theta_rms, &tr.i_R_rms, &tr.i_L_rms}) {
      *v = std::sqrt(*v / n);
    }
  }
  sum.clock_optimizations = fw.clock_estimator().status().optimizations;
  if (n_clock > 0) sum.clock_error_rms = std::sqrt(clock_sq / static_cast<double>(n_clock));
  if (!rs.setpoints.empty()) {
    const TimedSetpoint& s = rs.setpoints.back();
    sum.setpoint_error = std::hypot(d->qpos[L.x] - s.x, d->qpos[L.y] - s.y);
    sum.setpoint_heading_error = WrapAngle(d->qpos[L.theta] - s.theta);
    sum.setpoint_settled_after = setpoint_band.Settled(s.t, rs.params.dt);
  }
  if (sum.shift.t >= 0) {
    sum.shift.released_after = shift_released.Settled(sum.shift.t, rs.params.dt);
    sum.shift.caught_up_after = shift_band.Settled(sum.shift.t, rs.params.dt);
  }
  sum.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  sum.real_time_factor = sum.wall_time > 0 ? d->time / sum.wall_time : 0;

  if (!dir.empty()) {
    CloseOutput(csv, fs::path(dir) / "run.csv");
    CloseOutput(tel, fs::path(dir) / "telemetry.csv");
    const firmware::Counters& c = sum.counters;
    const double deg = kDegPerRad;
    const auto& tr = sum.tracking;
    json tracking_max = json::object(), tracking_rms = json::object();
    for (const auto& [name, max, rms, scale] : std::initializer_list<
             std::tuple<const char*, double, double, double>>{
             {"x_mm", tr.x_max, tr.x_rms, 1e3},
             {"y_mm", tr.y_max, tr.y_rms, 1e3},
             {"theta_deg", tr.theta_max, tr.theta_rms, deg},
             {"alpha_deg", tr.alpha_max, tr.alpha_rms, deg},
             {"v_alpha_deg_s", tr.v_alpha_max, tr.v_alpha_rms, deg},
             {"v_d_mm_s", tr.v_d_max, tr.v_d_rms, 1e3},
             {"v_theta_deg_s", tr.v_theta_max, tr.v_theta_rms, deg},
             {"i_R_mA", tr.i_R_max, tr.i_R_rms, 1e3},
             {"i_L_mA", tr.i_L_max, tr.i_L_rms, 1e3}}) {
      tracking_max[name] = max * scale;
      tracking_rms[name] = rms * scale;
    }
    json j = {
        {"scenario", sc.file},
        {"model", sc.model},
        {"duration_s", sc.duration},
        {"timestep_s", h},
        {"seeds", {{"master", sc.seed}, {"sensors", sc.sensor_seed}, {"tracker", sc.tracker.seed},
                   {"link", sc.link.seed}}},
        {"robot_clock", {{"period_s", sc.clock.nominal_period}, {"ppm", sc.clock.ppm}}},
        {"start_alpha_deg", sc.alpha0 * deg},
        {"start_v_alpha_deg_s", sc.v_alpha0 * deg},
        {"start_theta_deg", sc.theta0 * deg},
        {"ticks", sum.ticks},
        {"fell", sum.fell},
        {"firmware_fall", sum.firmware_fall},
        {"t_fall_s", sum.t_fall},
        {"alpha_at_fall_deg", sum.alpha_at_fall * deg},
        {"final_mode", static_cast<int>(sum.final_mode)},
        {"max_abs_alpha_deg", sum.max_abs_alpha * deg},
        {"settle_time_s", rs.settle_time},
        {"tracking_from_s", rs.tracking_from},
        {"hold", sum.hold_ticks == 0
                     ? json{{"max_m", nullptr}, {"rms_m", nullptr}, {"alpha_max_deg", nullptr},
                            {"alpha_rms_deg", nullptr}}
                     : json{{"max_m", sum.hold_max}, {"rms_m", sum.hold_rms},
                            {"alpha_max_deg", sum.alpha_max_settled * deg},
                            {"alpha_rms_deg", sum.alpha_rms_settled * deg}}},
        {"hold_from_s", HoldFrom(rs)},
        {"estimation", {{"alpha_rms_deg", sum.est_alpha_rms * deg},
                        {"alpha_max_deg", sum.est_alpha_max * deg},
                        {"d_rms_m", sum.est_d_rms}, {"v_d_rms_mps", sum.est_v_d_rms},
                        {"settled_rms", {{"x_B_mm", sum.est_rms_settled.x * 1e3},
                                         {"y_B_mm", sum.est_rms_settled.y * 1e3},
                                         {"position_mm", sum.est_rms_settled.pos * 1e3},
                                         {"theta_deg", sum.est_rms_settled.theta * deg},
                                         {"alpha_deg", sum.est_rms_settled.alpha * deg},
                                         {"v_alpha_dps", sum.est_rms_settled.v_alpha * deg},
                                         {"v_d_mmps", sum.est_rms_settled.v_d * 1e3},
                                         {"v_theta_dps", sum.est_rms_settled.v_theta * deg},
                                         {"current_mA", sum.est_rms_settled.i * 1e3}}},
                        {"settled_position_max_mm", sum.est_pos_max_settled * 1e3}}},
        {"estimator", {{"delay_mode", int(rs.params.delay_mode)},
                       {"clock_estimation", rs.params.clock_estimation},
                       {"clock", rs.clock_exact ? "exact"
                                 : rs.params.clock_estimation ? "estimated" : "first_packet"},
                       {"cqlkf_counters", {{"applied", sum.cqlkf.applied},
                                           {"out_of_order", sum.cqlkf.out_of_order},
                                           {"too_old", sum.cqlkf.too_old},
                                           {"future", sum.cqlkf.future},
                                           {"late", sum.cqlkf.late},
                                           {"duplicates", sum.cqlkf.duplicates},
                                           {"no_clock", sum.cqlkf.no_clock},
                                           {"overflow", sum.cqlkf.overflow},
                                           {"max_repredicted", sum.cqlkf.max_repredicted}}},
                       {"clock_optimizations", sum.clock_optimizations},
                       {"time_conversion_error_ms", {{"rms", sum.clock_error_rms * 1e3},
                                                     {"max", sum.clock_error_max * 1e3},
                                                     {"last", sum.clock_error_last * 1e3}}}}},
        {"setpoint_final_error_m", sum.setpoint_error},
        {"setpoint_final_heading_error_deg", sum.setpoint_heading_error * deg},
        {"setpoint_settled_after_s", sum.setpoint_settled_after},
        {"setpoint_guidance", rs.params.setpoint_final_approach ? "final_approach" : "thesis"},
        {"trajectory_tracking",
         {{"ticks", sum.tracking.ticks}, {"max", tracking_max}, {"rms", tracking_rms}}},
        {"trajectory_shift",
         rs.trajectory_source.shift_t < 0
             ? json(nullptr)
             : json{{"t_s", sum.shift.t},
                    {"governor_released_after_s", sum.shift.released_after},
                    {"within_table_5_1_after_s", sum.shift.caught_up_after},
                    {"max_e_d_m", sum.shift.max_e_d},
                    {"max_e_C_d_m", sum.shift.max_e_C_d},
                    {"max_V_over_eta_L", sum.shift.max_V_over_eta_L},
                    {"max_alpha_deg", sum.shift.max_alpha * deg},
                    {"governor_active_ticks", sum.shift.active_ticks},
                    {"saturated_ticks", sum.shift.saturated_ticks}}},
        {"telemetry_frames", sum.telemetry_frames},
        {"control_link", {{"resend_period_s", control.config().resend_period},
                          {"max_sends", control.config().max_sends},
                          {"packets", sum.control.packets},
                          {"sends", sum.control.sends},
                          {"acknowledged", sum.control.acked},
                          {"given_up", sum.control.given_up},
                          {"unacknowledged_at_end", sum.control.unacknowledged},
                          {"ack_delay_max_s", sum.control.max_ack_delay},
                          {"packets_detail", json::array()}}},
        {"firmware_counters", {{"packets", c.packets}, {"crc_errors", c.crc_errors},
                               {"malformed", c.malformed}, {"unknown", c.unknown},
                               {"tracker_samples", c.tracker_samples},
                               {"tracker_seq_gaps", c.tracker_seq_gaps},
                               {"setpoints", c.setpoints}, {"arm_rejected", c.arm_rejected},
                               {"control_duplicates", c.control_duplicates},
                               {"trajectory_points", c.trajectory_points},
                               {"trajectory_gaps", c.trajectory_gaps},
                               {"falls", c.falls}, {"saturated_ticks", c.saturated_ticks},
                               {"tx_dropped", c.tx_dropped}}},
        {"wall_time_s", sum.wall_time},
        {"real_time_factor", sum.real_time_factor},
    };
    for (const ControlRecord& r : control.records()) {
      j["control_link"]["packets_detail"].push_back(
          {{"t_s", r.t_due}, {"type", r.type == firmware::kPacketSetpoint ? "setpoint" : "command"},
           {"seq", r.seq}, {"sends", r.sends}, {"t_first_send_s", r.t_first},
           {"t_ack_s", r.t_ack}, {"given_up", r.given_up}});
    }
    j["robot"] = json::object();
    for (const auto& [name, value] : RobotValuesOf(ReadMjcfTargets(m, sc.model))) j["robot"][name] = value;
    for (const MjcfAttribute& a : rs.mjcf_attributes) {
      j["model_perturbation"].push_back({{"anchor", a.anchor}, {"element", a.element},
                                         {"attribute", a.attribute}, {"value", a.value}});
    }
    WriteFileAtomically(fs::path(dir) / "summary.json", j.dump(2) + "\n");
  }
  return sum;
}

}  // namespace twip::sim
