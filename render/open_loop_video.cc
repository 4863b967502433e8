#include "render/open_loop_video.h"

#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "render/ghost.h"
#include "sim/robot.h"

namespace twip::render {
namespace {

std::string Format(const char* fmt, double a, double b) {
  char buf[96];
  std::snprintf(buf, sizeof buf, fmt, a, b);
  return buf;
}

}  // namespace

RecordingSummary RenderOpenLoop(sim::Twin& twin, const OpenLoopVideoSpec& spec,
                                const RecorderOptions& options) {
  const sim::OpenLoopSpec& run = spec.run;
  if (!(run.duration > 0) || !std::isfinite(run.duration)) {
    throw std::invalid_argument("--duration must be a positive number of seconds");
  }
  mjModel* m = twin.model();
  mjData* d = twin.data();
  if (!run.keyframe.empty()) {
    const int key = mj_name2id(m, mjOBJ_KEY, run.keyframe.c_str());
    if (key < 0) throw std::invalid_argument("--keyframe '" + run.keyframe + "' is not in the model");
    mj_resetDataKeyframe(m, d, key);
    mj_forward(m, d);
  } else {
    twin.ResetUpright(run.alpha0);
  }
  twin.SetVoltages(run.u_R, run.u_L);
  const Eigen::Vector2d u(run.u_R, run.u_L);

  RecorderOptions o = options;
  o.t0 = d->time;
  o.max_frames = std::lround(run.duration * o.video.fps);
  Recorder rec(m, o, twin.timestep());
  std::unique_ptr<CModelGhost> ghost;
  // The analytic model of the rendered robot (Table A.1 for the nominal one).
  if (spec.ghost) {
    ghost = std::make_unique<CModelGhost>(
        twin, sim::AnalyticParams(sim::RobotValuesOf(sim::ReadMjcfTargets(m, "the rendered model"))));
  }

  Overlays overlays;
  if (spec.path) overlays.path = spec.path->xy;
  const std::string inputs = Format("u_R %.2f V, u_L %.2f V", run.u_R, run.u_L);
  const double t_start = d->time;
  const long steps = std::lround(run.duration / twin.timestep());
  for (long k = 0;; ++k) {
    if (rec.Due(d->time)) {
      overlays.hud = {{"time", Format("%.3f s", d->time - t_start, 0)}, {"mode", "open loop"},
                      {"input", inputs},
                      {"tilt", Format("%.1f deg", twin.alpha() * 180 / M_PI, 0)}};
      overlays.ghost_qpos = nullptr;
      if (ghost) {
        overlays.ghost_qpos = ghost->qpos();
        overlays.hud.push_back(
            {"ghost", Format("c-model, tilt %.1f deg", ghost->state()(model::CModel::kAlpha) * 180 / M_PI, 0)});
      }
      if (spec.path) overlays.target = spec.path->TargetAt(d->time - t_start);
      rec.Offer(m, d, overlays);
    }
    if (k == steps) break;
    twin.Step();
    if (ghost) ghost->Step(u, twin.timestep());
  }
  return rec.Finish();
}

}  // namespace twip::render
