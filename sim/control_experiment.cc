#include "sim/control_experiment.h"

#include "sim/output_file.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <stdexcept>

#include "controller/generated/runtime_params.h"
#include "controller/runtime/control_law.h"
#include "controller/runtime/friction_compensation.h"
#include "controller/runtime/tracking.h"

namespace twip::sim {
namespace {

namespace rt = controller::rt;
namespace gen = controller::gen;
using C = model::CModel;

rt::CState Estimated(const TrueState& s) {
  rt::CState c;
  c.x = static_cast<float>(s.x);
  c.y = static_cast<float>(s.y);
  c.theta = static_cast<float>(s.theta);
  c.alpha = static_cast<float>(s.alpha);
  c.v_alpha = static_cast<float>(s.v_alpha);
  c.v_d = static_cast<float>(s.v_d);
  c.v_theta = static_cast<float>(s.v_theta);
  c.i_R = static_cast<float>(s.i_R);
  c.i_L = static_cast<float>(s.i_L);
  return c;
}

// u = sat(K e_C + u_F + u_ff) (Figure 5.1).
void Apply(const float e_C[rt::kStates], const rt::WheelVoltages& u_F,
           const rt::WheelVoltages& u_ff, ControlSample& smp) {
  const rt::WheelVoltages u_C = rt::ControlLaw(gen::kK, e_C);
  const rt::PlantInput p = rt::PlantInputSaturated(u_C, u_F, u_ff, gen::kUBattery);
  smp.u = {p.u.u_R, p.u.u_L};
  smp.saturated = p.saturated;
}

}  // namespace

std::vector<ControlSample> RunSetpointExperiment(const SetpointExperimentOptions& o) {
  Twin twin(o.scene);
  twin.ResetUpright();
  std::vector<ControlSample> log;
  IdealLoopOptions lo;
  lo.duration = o.duration;
  lo.dt_control = gen::kDesignDt;
  rt::GuidanceLatch latch;  // the final approach's memory, reset by the command
  bool was_moved = false;
  RunIdealLoop(
      twin,
      [&](const TrueState& s) {
        ControlSample smp;
        smp.state = s;
        const bool moved = s.t >= o.command_time - 1e-9;
        if (moved != was_moved) latch = rt::GuidanceLatch{};
        was_moved = moved;
        smp.x_des = moved ? o.shift_x : 0.0;
        smp.y_des = moved ? o.shift_y : 0.0;
        smp.theta_des = moved ? o.theta_desired : 0.0;
        rt::CState desired;  // at rest upright
        desired.x = static_cast<float>(smp.x_des);
        desired.y = static_cast<float>(smp.y_des);
        desired.theta = static_cast<float>(smp.theta_des);
        float e[rt::kStates];
        smp.guidance = rt::TrackingError(o.guidance, desired, Estimated(s), e, &latch);
        for (int i = 0; i < rt::kStates; ++i) smp.e[i] = e[i];
        const float* e_C = e;
        if (o.governor) {
          smp.governed = true;
          smp.governor = rt::GovernSetpoint(gen::kDoaSetpoint, e);
          e_C = smp.governor.e_C;
        } else {
          for (int i = 0; i < rt::kStates; ++i) smp.governor.e_C[i] = e[i];
        }
        const rt::WheelVoltages u_F = rt::FrictionCompensation(
            gen::kFriction, static_cast<float>(s.omega_delta_R), static_cast<float>(s.omega_delta_L));
        Apply(e_C, u_F, {0.0f, 0.0f}, smp);
        log.push_back(smp);
        return smp.u;
      },
      lo);
  return log;
}

std::vector<ControlSample> RunTrajectoryExperiment(const trajectory::Trajectory& r,
                                                   const TrajectoryExperimentOptions& o) {
  if (std::abs(r.dt - gen::kDesignDt) > 1e-9)
    throw std::invalid_argument("trajectory '" + r.name + "': dt " + std::to_string(r.dt) +
                                " s, the controller runs at " + std::to_string(gen::kDesignDt) + " s");
  const long steps = std::lround(o.duration / gen::kDesignDt);
  if (steps > r.rows())
    throw std::invalid_argument("trajectory '" + r.name + "' has " + std::to_string(r.rows()) +
                                " rows, the run needs " + std::to_string(steps) +
                                " (shorten the duration)");
  {
    // The twin starts at rest; a trajectory that starts moving would start
    // with a velocity error the experiment does not intend.
    const C::State x0 = r.X.col(0);
    const double moving = std::max({std::abs(x0(C::kAlpha)), std::abs(x0(C::kVAlpha)),
                                    std::abs(x0(C::kVD)), std::abs(x0(C::kVTheta))});
    if (moving > 1e-6)
      throw std::invalid_argument("trajectory '" + r.name + "': row 0 is not at rest upright "
                                  "(alpha, v_alpha, v_d, v_theta up to " + std::to_string(moving) +
                                  "); the twin starts at rest: start the file at a rest point");
  }
  Twin twin(o.scene);
  twin.ResetUpright();
  {
    mjData* d = twin.data();
    const TwipLayout& l = twin.layout();
    d->qpos[l.x] = r.X(C::kXB, 0);
    d->qpos[l.y] = r.X(C::kYB, 0);
    d->qpos[l.theta] = r.X(C::kTheta, 0);
    mj_forward(twin.model(), d);
  }
  std::vector<ControlSample> log;
  IdealLoopOptions lo;
  lo.duration = o.duration;
  lo.dt_control = gen::kDesignDt;
  long k = 0;
  RunIdealLoop(
      twin,
      [&](const TrueState& s) {
        const C::State xd = r.X.col(k);
        const Eigen::Vector2d ud = r.U.col(k);
        ++k;
        ControlSample smp;
        smp.state = s;
        smp.trajectory = true;
        const bool shifted = s.t >= o.shift_time - 1e-9;
        smp.x_des = xd(C::kXB) + (shifted ? o.shift_x : 0.0);
        smp.y_des = xd(C::kYB) + (shifted ? o.shift_y : 0.0);
        smp.theta_des = xd(C::kTheta);
        smp.alpha_des = xd(C::kAlpha);
        smp.v_d_des = xd(C::kVD);
        rt::CState desired;
        desired.x = static_cast<float>(smp.x_des);
        desired.y = static_cast<float>(smp.y_des);
        desired.theta = static_cast<float>(smp.theta_des);
        desired.alpha = static_cast<float>(xd(C::kAlpha));
        desired.v_alpha = static_cast<float>(xd(C::kVAlpha));
        desired.v_d = static_cast<float>(xd(C::kVD));
        desired.v_theta = static_cast<float>(xd(C::kVTheta));
        desired.i_R = static_cast<float>(xd(C::kIR));
        desired.i_L = static_cast<float>(xd(C::kIL));
        float e[rt::kStates];
        smp.guidance = rt::TrackingError(o.guidance, desired, Estimated(s), e);
        for (int i = 0; i < rt::kStates; ++i) smp.e[i] = e[i];
        const rt::WheelVoltages u_ff{static_cast<float>(ud(0)), static_cast<float>(ud(1))};
        const float* e_C = e;
        if (o.governor) {
          smp.governed = true;
          smp.traj = rt::GovernTrajectory(gen::kDoaTrajectoryStatic, gen::kDoaTrajectoryDynamic, e,
                                          u_ff, static_cast<float>(xd(C::kAlpha)),
                                          static_cast<float>(xd(C::kIR)),
                                          static_cast<float>(xd(C::kIL)));
          smp.governor = smp.traj.selected;
          e_C = smp.governor.e_C;
        } else {
          for (int i = 0; i < rt::kStates; ++i) smp.governor.e_C[i] = e[i];
        }
        // (5.72): the trajectory's input already holds the friction of the
        // desired motion; compensate only the difference.
        const float w_R_des = rt::OmegaDeltaR(gen::kRW, gen::kDW, static_cast<float>(xd(C::kVAlpha)),
                                              static_cast<float>(xd(C::kVD)),
                                              static_cast<float>(xd(C::kVTheta)));
        const float w_L_des = rt::OmegaDeltaL(gen::kRW, gen::kDW, static_cast<float>(xd(C::kVAlpha)),
                                              static_cast<float>(xd(C::kVD)),
                                              static_cast<float>(xd(C::kVTheta)));
        const rt::WheelVoltages u_F = rt::FrictionCompensationTrajectory(
            gen::kFriction, static_cast<float>(s.omega_delta_R),
            static_cast<float>(s.omega_delta_L), w_R_des, w_L_des);
        Apply(e_C, u_F, u_ff, smp);
        log.push_back(smp);
        return smp.u;
      },
      lo);
  return log;
}

ExperimentMetrics Summarize(const std::vector<ControlSample>& log, double event_time,
                            double position_tol, double heading_tol) {
  ExperimentMetrics m;
  m.event_time = event_time;
  const double dt = log.size() > 1 ? log[1].state.t - log[0].state.t : 0.0;
  bool was_active = false;  // the governor at the previous sample
  for (const ControlSample& smp : log) {
    const TrueState& s = smp.state;
    const rt::GovernorResult& g = smp.governor;
    m.max_alpha = std::max(m.max_alpha, std::abs(s.alpha));
    m.max_v_d = std::max(m.max_v_d, std::abs(s.v_d));
    m.max_i = std::max({m.max_i, std::abs(s.i_R), std::abs(s.i_L)});
    m.max_u = std::max({m.max_u, std::abs(smp.u.u_R), std::abs(smp.u.u_L)});
    m.saturated_steps += smp.saturated ? 1 : 0;
    if (smp.governed && g.active()) {
      m.governor_active_time += dt;
      m.max_V_T_active = std::max(m.max_V_T_active, static_cast<double>(g.V_T));
    }
    // Errors in the desired frame: along and across the desired heading.
    const double ex = smp.x_des - s.x, ey = smp.y_des - s.y;
    const double c = std::cos(smp.theta_des), sn = std::sin(smp.theta_des);
    m.final_along = c * ex + sn * ey;
    m.final_lateral = -sn * ex + c * ey;
    m.final_heading = std::remainder(smp.theta_des - s.theta, 2.0 * M_PI);
    const bool active = smp.governed && g.active();
    const bool was = was_active;
    was_active = active;
    if (s.t < event_time - 1e-9) continue;
    if (smp.governed) {
      const double ratio = g.eta_L > 0 ? g.V_T / g.eta_L : (g.V_T > 0 ? INFINITY : 0.0);
      m.max_V_T_over_eta_L = std::max(m.max_V_T_over_eta_L, ratio);
    }
    m.max_e_C_d = std::max(m.max_e_C_d, std::abs(static_cast<double>(g.e_C[rt::kD])));
    if (active) {
      m.released_at = -1;
      if (g.eta_S > 0)
        m.max_e_C_d_per_sqrt_eta_S =
            std::max(m.max_e_C_d_per_sqrt_eta_S, std::abs(static_cast<double>(g.e_C[rt::kD])) /
                                                     std::sqrt(static_cast<double>(g.eta_S)));
    } else if (was) {
      m.released_at = s.t;
    }
    m.max_e_d = std::max(m.max_e_d, std::abs(static_cast<double>(smp.e[rt::kD])));
    const bool quiet = !active;
    const bool heading_in = std::abs(m.final_heading) < heading_tol;
    const bool in = quiet && heading_in && std::hypot(ex, ey) < position_tol;
    const bool along_in = quiet && heading_in && std::abs(m.final_along) < position_tol;
    if (in && m.settled_at < 0) m.settled_at = s.t;
    if (!in) m.settled_at = -1;
    if (along_in && m.settled_along_at < 0) m.settled_along_at = s.t;
    if (!along_in) m.settled_along_at = -1;
  }
  return m;
}

void WriteControlCsv(const std::vector<ControlSample>& log, const std::string& path) {
  std::ofstream out = OpenOutput(path);
  out << "t,x,y,theta,d,alpha,v_alpha,v_d,v_theta,i_R,i_L,u_R,u_L,saturated,"
         "x_des,y_des,theta_des,alpha_des,v_d_des,e_d,e_theta,regime,e_C_d,e_C_theta,d_T,theta_T,"
         "governed,status,active,two_dof,V_D,V_T,eta_L,eta_S,"
         "method,case,V_T_sal,eta_L_sal,eta_S_sal,status_sal,V_T_dal,eta_L_dal,eta_S_dal,status_dal\n";
  out << std::setprecision(9);
  for (const ControlSample& m : log) {
    const TrueState& s = m.state;
    const rt::GovernorResult& g = m.governor;
    out << s.t << "," << s.x << "," << s.y << "," << s.theta << "," << s.d << "," << s.alpha << ","
        << s.v_alpha << "," << s.v_d << "," << s.v_theta << "," << s.i_R << "," << s.i_L << ","
        << m.u.u_R << "," << m.u.u_L << "," << m.saturated << "," << m.x_des << "," << m.y_des
        << "," << m.theta_des << "," << m.alpha_des << "," << m.v_d_des << "," << m.e[rt::kD] << "," << m.e[rt::kTheta] << ","
        << static_cast<int>(m.guidance.regime) << "," << g.e_C[rt::kD] << ","
        << g.e_C[rt::kTheta] << "," << s.d + g.e_C[rt::kD] << ","  // (5.46)
        << s.theta + g.e_C[rt::kTheta] << ","                       // (5.47)
        << m.governed << "," << static_cast<int>(g.status) << "," << g.active() << ","
        << g.two_dof << "," << g.V_D << "," << g.V_T << "," << g.eta_L << "," << g.eta_S << ",";
    if (m.trajectory && m.governed) {
      const rt::GovernorResult& a = m.traj.static_alloc;
      const rt::GovernorResult& b = m.traj.dynamic_alloc;
      out << static_cast<int>(m.traj.method) << "," << static_cast<int>(m.traj.which) << ","
          << a.V_T << "," << a.eta_L << "," << a.eta_S << "," << static_cast<int>(a.status) << ","
          << b.V_T << "," << b.eta_L << "," << b.eta_S << "," << static_cast<int>(b.status);
    } else {
      out << "-1,-1,,,,,,,,";
    }
    out << "\n";
  }
  CloseOutput(out, path);
}

}  // namespace twip::sim
