#include "render/run_video.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "sim/robot.h"

namespace twip::render {
namespace {

std::string Format(const char* fmt, double a, double b = 0, double c = 0) {
  char buf[128];
  std::snprintf(buf, sizeof buf, fmt, a, b, c);
  return buf;
}

constexpr double kDeg = 180.0 / M_PI;
// The push arrow [m, m/N]: its length grows with the force.
constexpr double kPushArrowBase = 0.1, kPushArrowPerNewton = 0.1, kPushArrowMax = 0.3;
constexpr double kPushHeight = 0.09;  // [m] above the axle: the housing's middle

}  // namespace

const char* ModeName(int mode) {
  switch (mode) {
    case 0: return "idle";
    case 1: return "balancing";
    case 2: return "set point";
    case 3: return "fallen";
    case 4: return "trajectory";
    case sim::kTraceNoFirmware: return "own controller";
    default: return "unknown";
  }
}

const char* GovernorName(int status) {
  switch (status) {
    case 0: return "inactive";
    case 1: return "temporary equilibrium";
    case 2: return "reference only";
    case 3: return "outside DoA";
    default: return "unknown";
  }
}

RunFrames::RunFrames(const mjModel* m, const sim::TraceHeader& header, const RunVideoOptions& options)
    : m_(m), h_(header), options_(options) {
  if (m->nq != h_.nq || m->nv != h_.nv) {
    throw RenderError("run video: the model has nq " + std::to_string(m->nq) + ", nv " + std::to_string(m->nv) +
                      ", the run's trace " + std::to_string(h_.nq) + ", " + std::to_string(h_.nv) +
                      " (render with the model the run used, --model)");
  }
  // The ghost is the analytic model of the robot this model describes
  // (its "robot" section or a rollout's perturbation, sim/robot.h).
  params_ = sim::AnalyticParams(sim::RobotValuesOf(sim::ReadMjcfTargets(m, "run video")));
  layout_.x = h_.x;
  layout_.y = h_.y;
  layout_.z = h_.z;
  layout_.theta = h_.theta;
  layout_.alpha = h_.alpha;
  layout_.wheel_R = h_.wheel_R;
  layout_.wheel_L = h_.wheel_L;
  d_ = mj_makeData(m);
  Overlays& o = overlays_;
  if (options_.path) {
    for (const sim::TracePathPoint& p : h_.path) o.path.push_back({p.x, p.y});
  }
  if (options_.events) {
    for (size_t i = 1; i < h_.path.size(); ++i) o.markers.push_back({h_.path[i].x, h_.path[i].y});
  }
  if (options_.legend) {
    const auto opaque = [](Rgba c) { return Rgba{c.r, c.g, c.b, 1.0f}; };
    if (options_.ghost && !options_.recorder.side_model) {
      o.legend.push_back({options_.ghost_beside != 0 ? "c-model ghost (beside the twin)" : "c-model ghost",
                          opaque(o.ghost_rgba)});
    }
    if (options_.estimate) o.legend.push_back({"firmware estimate", o.estimate_rgba});
    if (options_.tracker) o.legend.push_back({"tracker poses (as received)", o.poses_rgba});
    if (options_.path && h_.path.size() > 1) {
      o.legend.push_back({"path of set points", o.path_rgba});
      o.legend.push_back({"set point (current: ball)", o.target_rgba});
    }
    if (options_.events && !h_.pushes.empty()) o.legend.push_back({"push (arrow)", o.push_rgba});
    if (options_.events && !options_.faults.empty()) o.legend.push_back({"fault", opaque(o.fault_rgba)});
  }
}

RunFrames::~RunFrames() { mj_deleteData(d_); }

void RunFrames::Add(const sim::TraceRow& row, const std::vector<sim::TrackerRecord>& tracker) {
  if (static_cast<int>(row.qpos.size()) != m_->nq || static_cast<int>(row.qvel.size()) != m_->nv) {
    throw RenderError("run video: a row of tick " + std::to_string(row.tick) + " does not match the model");
  }
  if (!recorder_) {
    RecorderOptions o = options_.recorder;
    o.t0 = row.t;
    const long whole = std::lround(h_.duration * o.video.fps);  // the run's frames; fewer if the caller asks
    o.max_frames = o.max_frames >= 0 ? std::min(o.max_frames, whole) : whole;
    recorder_ = std::make_unique<Recorder>(m_, o, h_.tick_period);
    StartGhost(row);
  } else if (options_.ghost_resync > 0 && row.t - ghost_start_ >= options_.ghost_resync - 1e-9) {
    StartGhost(row);
  } else {
    ghost_->Step(Eigen::Vector2d(u_R_, u_L_), row.t - t_prev_);
  }
  t_prev_ = row.t;
  u_R_ = row.u_R;
  u_L_ = row.u_L;
  if (!recorder_->Due(row.t)) return;
  mju_copy(d_->qpos, row.qpos.data(), m_->nq);
  mju_copy(d_->qvel, row.qvel.data(), m_->nv);
  d_->time = row.t;
  mj_kinematics(m_, d_);
  mj_camlight(m_, d_);
  Overlay(row, tracker);
  recorder_->Offer(m_, d_, overlays_);
}

void RunFrames::StartGhost(const sim::TraceRow& row) {
  model::CModel::State x;
  x << row.qpos[layout_.x], row.qpos[layout_.y], row.qpos[layout_.theta], row.qpos[layout_.alpha],
      row.qvel[layout_.alpha], row.v_d, row.qvel[layout_.theta], row.i_R, row.i_L;
  ghost_ = std::make_unique<CModelGhost>(layout_, x, row.qpos, row.t, params_);
  ghost_->SetPushes(h_.pushes);
  ghost_start_ = row.t;
}

void RunFrames::Overlay(const sim::TraceRow& row, const std::vector<sim::TrackerRecord>& tracker) {
  Overlays& o = overlays_;
  const double alpha = row.qpos[layout_.alpha];
  const double ghost_alpha = ghost_->state()(model::CModel::kAlpha);
  std::string governor = GovernorName(row.governor);
  if (row.mode == 2 && row.eta_S > 0) governor += Format(", V/eta_S %.2f", row.V_T / row.eta_S);
  o.hud = {{"time", Format("%.2f s", row.t)},
           {"mode", ModeName(row.mode)},
           {"governor", governor},
           {"tilt", Format("%.1f deg (est. %.1f, model %.1f)", alpha * kDeg, row.est_alpha * kDeg, ghost_alpha * kDeg)}};
  o.ghost_qpos = options_.ghost ? ghost_->qpos() : nullptr;
  if (o.ghost_qpos && options_.ghost_beside != 0) {
    // Along the ghost's axle, to its left: (-sin theta, cos theta).
    ghost_shown_.assign(o.ghost_qpos, o.ghost_qpos + m_->nq);
    const double th = ghost_shown_[layout_.theta];
    ghost_shown_[layout_.x] -= options_.ghost_beside * std::sin(th);
    ghost_shown_[layout_.y] += options_.ghost_beside * std::cos(th);
    o.ghost_qpos = ghost_shown_.data();
  }
  o.estimate.reset();
  if (options_.estimate && std::isfinite(row.est_x)) {
    // The estimate has no axle height: the twin's (the wheels are on the floor).
    o.estimate = Overlays::TiltedPose{row.est_x, row.est_y, row.qpos[layout_.z], row.est_theta, row.est_alpha};
  }
  o.poses.clear();
  if (options_.tracker) {
    for (const sim::TrackerRecord& r : tracker) {
      if (r.t_arrival >= 0 && r.t_arrival <= row.t_tick) o.poses.push_back({r.x, r.y, r.theta});
    }
    const size_t keep = static_cast<size_t>(std::max(0, options_.tracker_trail));
    if (o.poses.size() > keep) o.poses.erase(o.poses.begin(), o.poses.end() - static_cast<long>(keep));
  }
  o.target.reset();
  if (options_.path) {
    for (size_t i = 1; i < h_.path.size(); ++i) {
      if (h_.path[i].t <= row.t) o.target = std::array<double, 2>{h_.path[i].x, h_.path[i].y};
    }
  }
  o.push.reset();
  o.fault_at.reset();
  if (!options_.events) return;
  const double x = row.qpos[layout_.x], y = row.qpos[layout_.y], z = row.qpos[layout_.z];
  for (const sim::Push& p : h_.pushes) {
    const double f = std::hypot(p.f_x, p.f_y);
    if (row.t < p.t || row.t >= p.t + p.duration || f <= 0) continue;
    // At the housing's middle, pointing along the force; 0.1 m plus 0.1 m per newton, at most 0.3 m.
    const double len = std::min(kPushArrowMax, kPushArrowBase + kPushArrowPerNewton * f);
    const std::array<double, 3> to{x - 0.03 * p.f_x / f, y - 0.03 * p.f_y / f, z + kPushHeight};
    o.push = Overlays::Arrow{{to[0] - len * p.f_x / f, to[1] - len * p.f_y / f, to[2]}, to};
  }
  for (const FaultSpan& f : options_.faults) {
    if (row.t >= f.start && row.t < f.end) {
      o.fault_at = std::array<double, 2>{x, y};
      o.hud.push_back({"fault", f.kind});
    }
  }
}

RecordingSummary RunFrames::Finish() {
  if (!recorder_) throw RenderError("run video: the run had no ticks, nothing to render");
  return recorder_->Finish();
}

void LiveRunVideo::OnStart(const sim::RunScenario& rs, const sim::Twin& twin, const sim::PcLink& link) {
  link_ = &link;
  frames_ = std::make_unique<RunFrames>(twin.model(), sim::MakeTraceHeader(rs, twin), options_);
}

void LiveRunVideo::OnTick(const sim::TickView& v) {
  tracker_.Update(*link_, v.t_tick);
  frames_->Add(sim::MakeTraceRow(v.tick, v.t_tick, v.twin, v.firmware), tracker_.records());
}

void LiveRunVideo::OnEnd(const sim::Twin&, const sim::PcLink&) { summary_ = frames_->Finish(); }

// trace.json's `faults` ([{"kind", "start", "end"}], seconds), if it has them.
static std::vector<FaultSpan> ReadFaults(const std::string& dir) {
  const std::string path = dir + "/trace.json";
  std::ifstream in(path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw sim::RunLogError(path + ": not JSON (" + e.what() + ")");
  }
  std::vector<FaultSpan> out;
  if (!j.contains("faults")) return out;
  const auto& fs = j.at("faults");
  if (!fs.is_array()) throw sim::RunLogError(path + ": field 'faults' must be a list");
  for (size_t i = 0; i < fs.size(); ++i) {
    const auto& f = fs[i];
    if (!f.is_object() || !f.contains("kind") || !f["kind"].is_string() || !f.contains("start") ||
        !f["start"].is_number() || !f.contains("end") || !f["end"].is_number()) {
      throw sim::RunLogError(path + ": field 'faults[" + std::to_string(i) +
                             "]' must be {\"kind\": text, \"start\": s, \"end\": s}");
    }
    out.push_back({f["kind"].get<std::string>(), f["start"].get<double>(), f["end"].get<double>()});
  }
  return out;
}

RecordingSummary RenderRunLog(const std::string& dir, const RunVideoOptions& options, const std::string& model) {
  const sim::TraceHeader h = sim::ReadTraceHeader(dir);
  const std::vector<sim::TraceRow> rows = sim::ReadTrace(dir, h);
  const std::vector<sim::TrackerRecord> tracker = sim::ReadTrackerLog(dir);
  const std::string path = model.empty() ? h.model : model;
  if (!std::filesystem::exists(path)) {
    throw sim::RunLogError(dir + "/trace.json: field 'model' names " + path +
                           ", which does not exist (give the run's model with --model)");
  }
  // The run's robot: the model file with the run's perturbation (not when
  // another model is given).
  sim::Twin twin = model.empty() && !h.variant.empty()
                       ? sim::Twin(sim::LoadRobotVariant(path, h.variant), path + " (perturbed)")
                       : sim::Twin(path);
  RunVideoOptions o = options;
  o.faults = ReadFaults(dir);
  RunFrames frames(twin.model(), h, o);
  for (const sim::TraceRow& r : rows) frames.Add(r, tracker);
  return frames.Finish();
}

}  // namespace twip::render
