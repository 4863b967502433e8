// Physics of the MuJoCo twin against the thesis: kinetic energy, equilibrium,
// the fall, the power balance (Section 3.1.11), rolling without slip, and the
// closed-form current step against a fine-step reference.
#include <cmath>
#include <random>
#include <vector>

#include "model/energy.h"
#include "model/params.h"
#include "plugins/dc_motor.h"
#include "tests/twin/mujoco_fixture.h"

namespace twip::testing {
namespace {

const model::Params kP;

class PhysicsTest : public MuJoCoTest {};

// MuJoCo's kinetic energy equals T_B + T_W + T_G + T_Corr (3.26)-(3.33) at
// random states: the tendon armature reproduces the rotor and gear terms,
// including the coupling alpha_dot * omega_delta that a plain armature drops.
TEST_F(PhysicsTest, KineticEnergyIsTheThesisLagrangian) {
  sim::Twin twin(Mjcf("scene.xml"));
  mjModel* m = twin.model();
  mjData* d = twin.data();
  const auto& l = twin.layout();
  std::mt19937_64 rng(20261213);
  std::uniform_real_distribution<double> ang(-M_PI, M_PI), pos(-2, 2), rate(-20, 20), vel(-2, 2);
  for (int trial = 0; trial < 200; ++trial) {
    mj_resetData(m, d);
    std::array<double, 6> q = {pos(rng), pos(rng), ang(rng), 0.5 * ang(rng), 0, 0};
    std::array<double, 6> dq = {vel(rng), vel(rng), rate(rng), rate(rng), 0, 0};
    const double wheel_R = ang(rng), wheel_L = ang(rng), w_R = rate(rng), w_L = rate(rng);
    d->qpos[l.x] = q[0];
    d->qpos[l.y] = q[1];
    d->qpos[l.theta] = q[2];
    d->qpos[l.alpha] = q[3];
    d->qpos[l.wheel_R] = wheel_R;
    d->qpos[l.wheel_L] = wheel_L;
    d->qvel[l.x] = dq[0];
    d->qvel[l.y] = dq[1];
    d->qvel[l.theta] = dq[2];
    d->qvel[l.alpha] = dq[3];
    d->qvel[l.wheel_R] = w_R;
    d->qvel[l.wheel_L] = w_L;
    // Thesis coordinates: absolute wheel angles phi = alpha + omega_delta integral (3.29).
    q[4] = q[3] + wheel_R;
    q[5] = q[3] + wheel_L;
    dq[4] = dq[3] + w_R;
    dq[5] = dq[3] + w_L;
    mj_forward(m, d);
    const double T_mujoco = twin.energies().kinetic;
    const double T_thesis = model::MechanicalKineticEnergy(kP, q, dq);
    EXPECT_NEAR(T_mujoco, T_thesis, 1e-9 * T_thesis) << "trial " << trial;
  }
}

// Upright, at rest, zero volts: an equilibrium (unstable, so only up to the
// rounding noise that the fall amplifies at about 9 rad/s).
TEST_F(PhysicsTest, UprightAtRestIsAnEquilibrium) {
  sim::Twin twin(Mjcf("scene.xml"));
  twin.ResetUpright(0.0);
  for (int k = 0; k < 40; ++k) twin.Step();  // let the contacts settle (0.1 s)
  double max_alpha = 0;
  while (twin.time() < 1.0) {
    twin.Step();
    max_alpha = std::max(max_alpha, std::abs(twin.alpha()));
  }
  EXPECT_LT(max_alpha, 1e-9);
  EXPECT_LT(std::abs(twin.data()->qvel[twin.layout().x]), 1e-9);
  ExpectNoDataWarnings(twin.data());
}

// Time from alpha0 = 1 deg to 30 deg with zero input (motor terminals shorted in
// brake mode). Recorded for the cross-validation against the analytic model
// (docs/validation.md, check 2 compares it with the c-model); here: it falls
// forward, monotonically, in a time near the linear estimate acosh(30)/lambda_4
// = 0.54 s with the unstable eigenvalue lambda_4 = 7.53 1/s of Table 3.2.
TEST_F(PhysicsTest, FallsFromOneDegree) {
  sim::Twin twin(Mjcf("scene.xml"));
  twin.ResetUpright(1.0 * M_PI / 180);
  double last = twin.alpha();
  while (twin.alpha() < 30.0 * M_PI / 180 && twin.time() < 3.0) {
    twin.Step();
    EXPECT_GE(twin.alpha(), last - 1e-12);
    last = twin.alpha();
  }
  const double t30 = twin.time();
  RecordProperty("time_to_30deg_s", std::to_string(t30));
  std::printf("time from 1 deg to 30 deg: %.4f s\n", t30);
  const double t_linear = std::acosh(30.0) / 7.53;
  EXPECT_NEAR(t30, t_linear, 0.1 * t_linear);  // the nonlinearity and the stable pole stretch it
}

// Energy bookkeeping of one driven run (Section 3.1.11, Fig. 3.4):
//   P_in = P_R + P_friction + P_contact + d/dt (T + V + T_M).
// The electrical side is integrated in closed form (P_in, P_R, T_M and the
// back-EMF power close exactly, motor_circuit_test). On the mechanical side a
// force F_k of semi-implicit Euler does the work F_k . (v_k + v_{k+1}) / 2 h,
// which matches the kinetic energy change for a constant mass matrix. The
// motors' back-EMF damping is handed to MuJoCo's implicit joint damping
// (plugins/dc_motor.h): the damper in qfrc_passive is part of the motor, not
// friction, and the electrical energies are those of the step the motor took
// (DcMotor::AppliedStep). What remains is the integrator's energy error.
struct PowerRun {
  double rms_in = 0, rms_residual = 0, E_in = 0, E_resistive = 0, E_friction = 0, E_contact = 0,
         dE_stored = 0, slip = 0, distance = 0;
};

PowerRun DrivenRun(const std::string& scene, double alpha_stop, double timestep = 0) {
  sim::Twin twin(scene);
  mjModel* m = twin.model();
  if (timestep > 0) twin.SetTimestep(timestep);
  mjData* d = twin.data();
  const auto& l = twin.layout();
  twin.ResetUpright(0.0);
  const plugins::DcMotor* motors[2] = {plugins::FindDcMotor(m, d, l.motor_R),
                                       plugins::FindDcMotor(m, d, l.motor_L)};
  PowerRun r;
  const double h = twin.timestep();
  const double E0 = twin.energies().stored();
  const double phi0 = 0.5 * (d->qpos[l.wheel_R] + d->qpos[l.wheel_L]) + d->qpos[l.alpha];
  double sum_in2 = 0, sum_res2 = 0;
  int n = 0;
  double E_prev = E0;

  while (std::abs(twin.alpha()) < alpha_stop && twin.time() < 2.0) {
    // Pulses of the kind a balancing controller sends: +-1.5 V, 40 ms each.
    const double u = (static_cast<int>(twin.time() / 0.04) % 2 ? -1.5 : 1.5) + 0.3;
    twin.SetVoltages(u, 0.8 * u);
    std::vector<double> v0(d->qvel, d->qvel + m->nv);
    twin.Step();
    // The electrical energies of the step the motors took (the end current
    // follows the end-of-step speed; plugins/dc_motor.h).
    double dE_in = 0, dE_R = 0;
    for (int s = 0; s < 2; ++s) {
      const plugins::CircuitStep c = motors[s]->AppliedStep(m, d);
      dE_in += c.energy_in;
      dE_R += motors[s]->config().circuit.R * c.i2;
    }

    // Friction: the passive force without the joint damper, which is the
    // motors' back-EMF handed to MuJoCo (the motor plugin adds it back).
    double dE_fric = 0, dE_con = 0;
    for (int v = 0; v < m->nv; ++v) {
      const double v_mid = 0.5 * (v0[v] + d->qvel[v]);
      dE_fric -= (d->qfrc_passive[v] - d->qfrc_damper[v]) * v_mid * h;
      dE_con -= d->qfrc_constraint[v] * v_mid * h;
    }
    const double E_now = twin.energies().stored();
    const double residual = dE_in - dE_R - dE_fric - dE_con - (E_now - E_prev);
    E_prev = E_now;
    r.E_in += dE_in;
    r.E_resistive += dE_R;
    r.E_friction += dE_fric;
    r.E_contact += dE_con;
    sum_in2 += (dE_in / h) * (dE_in / h);
    sum_res2 += (residual / h) * (residual / h);
    ++n;
  }
  r.dE_stored = E_prev - E0;

  r.rms_in = std::sqrt(sum_in2 / n);
  r.rms_residual = std::sqrt(sum_res2 / n);
  // Slip: axle travel against the rolled-off wheel circumference.
  const double phi = 0.5 * (d->qpos[l.wheel_R] + d->qpos[l.wheel_L]) + d->qpos[l.alpha];
  r.distance = d->qpos[l.x];
  r.slip = std::abs(r.distance - kP.r_W * (phi - phi0));
  return r;
}

TEST_F(PhysicsTest, PowerBalanceClosesWithinOnePercent) {
  // The balance is checked at a quarter of the scene's 1 ms step and at the
  // scene's step; 2 ms and 2.5 ms are printed (docs/validation.md). Runs stop
  // before the shell lands.
  constexpr double kFineStep = 2.5e-4;  // [s]
  const PowerRun r = DrivenRun(Mjcf("scene.xml"), 60.0 * M_PI / 180, kFineStep);
  const PowerRun coarse = DrivenRun(Mjcf("scene.xml"), 60.0 * M_PI / 180, 1e-3);
  std::printf("dt %.4g s: E_in %.6f J = E_R %.6f + E_fric %.6f + E_contact %.3g + dE_stored %.6f "
              "(residual %.3g J); RMS residual power / RMS input power = %.3g\n",
              kFineStep, r.E_in, r.E_resistive, r.E_friction, r.E_contact, r.dE_stored,
              r.E_in - r.E_resistive - r.E_friction - r.E_contact - r.dE_stored,
              r.rms_residual / r.rms_in);
  std::printf("RMS residual / RMS input: 1 ms %.3g", coarse.rms_residual / coarse.rms_in);
  for (double h : {2e-3, 2.5e-3}) {
    const PowerRun p = DrivenRun(Mjcf("scene.xml"), 60.0 * M_PI / 180, h);
    std::printf(", %g ms %.3g", h * 1e3, p.rms_residual / p.rms_in);
  }
  std::printf("\n");
  RecordProperty("contact_energy_J", std::to_string(r.E_contact));
  RecordProperty("residual_rms_ratio", std::to_string(r.rms_residual / r.rms_in));
  EXPECT_LT(r.rms_residual, 0.01 * r.rms_in);
  EXPECT_LT(coarse.rms_residual, 0.01 * coarse.rms_in);
  // The residual is the integrator's and vanishes with the step: between
  // first order (4x for 4x the step; the explicit coupling before the
  // back-EMF damping went implicit) and second (16x).
  const double order = (coarse.rms_residual / coarse.rms_in) / (r.rms_residual / r.rms_in);
  EXPECT_GT(order, 2.5);
  EXPECT_LT(order, 16.0);
  EXPECT_GT(r.E_in, 0.0);
  // The soft contact dissipates (never generates), and little.
  EXPECT_GE(r.E_contact, 0.0);
  EXPECT_LT(r.E_contact, 0.01 * r.E_in);
}

// Wheels roll without measurable slip: < 1 % of the distance in the balancing
// pulses above and in ground driving (Section 3.1.5 constraints).
TEST_F(PhysicsTest, WheelsRollWithoutSlip) {
  const PowerRun r = DrivenRun(Mjcf("scene.xml"), 60.0 * M_PI / 180);
  std::printf("balancing pulses: distance %.4f m, slip %.3g m (%.3g %%)\n", r.distance, r.slip,
              100 * r.slip / std::abs(r.distance));
  EXPECT_LT(r.slip, 0.01 * std::abs(r.distance));

  // Ground mode, accelerating and turning: longitudinal and lateral slip.
  sim::Twin twin(Mjcf("scene_ground.xml"));
  mjModel* m = twin.model();
  mjData* d = twin.data();
  const auto& l = twin.layout();
  mj_resetDataKeyframe(m, d, mj_name2id(m, mjOBJ_KEY, "lying"));
  mj_forward(m, d);
  double path = 0, slip_long = 0, max_lateral = 0, max_speed = 0;
  double phi_prev[2] = {d->qpos[l.wheel_R] + d->qpos[l.alpha], d->qpos[l.wheel_L] + d->qpos[l.alpha]};
  while (twin.time() < 3.0) {
    twin.SetVoltages(4.0, twin.time() < 1.5 ? 4.0 : 2.0);
    const double th = d->qpos[l.theta];
    const double x0 = d->qpos[l.x], y0 = d->qpos[l.y];
    twin.Step();
    const double dth = d->qpos[l.theta] - th;
    const double ds = std::cos(th) * (d->qpos[l.x] - x0) + std::sin(th) * (d->qpos[l.y] - y0);
    const double phi[2] = {d->qpos[l.wheel_R] + d->qpos[l.alpha], d->qpos[l.wheel_L] + d->qpos[l.alpha]};
    // Rolling constraints (3.44): ds + d_W dtheta = r_W dphi_R, ds - d_W dtheta = r_W dphi_L.
    slip_long += std::abs(ds + kP.d_W * dth - kP.r_W * (phi[0] - phi_prev[0])) +
                 std::abs(ds - kP.d_W * dth - kP.r_W * (phi[1] - phi_prev[1]));
    phi_prev[0] = phi[0];
    phi_prev[1] = phi[1];
    path += std::abs(ds);
    const double v_lat = -std::sin(d->qpos[l.theta]) * d->qvel[l.x] + std::cos(d->qpos[l.theta]) * d->qvel[l.y];
    max_lateral = std::max(max_lateral, std::abs(v_lat));
    max_speed = std::max(max_speed, std::abs(twin.v_d()));
  }
  std::printf("ground: path %.3f m, longitudinal slip %.3g m (%.3g %%), max lateral %.3g m/s at "
              "max speed %.3f m/s\n", path, slip_long / 2, 100 * slip_long / 2 / path, max_lateral,
              max_speed);
  EXPECT_GT(path, 1.0);
  EXPECT_LT(slip_long / 2, 0.01 * path);
  EXPECT_LT(max_lateral, 0.01 * max_speed);
  ExpectNoDataWarnings(d);
}

}  // namespace
}  // namespace twip::testing

namespace twip::testing {
namespace {

// The closed-form current step lets the physics step exceed L/R = 0.27 ms: the
// 1 ms scene matches a 25 us reference (L/R / 10, which resolves the current
// explicitly) on currents and motion, sampled at the 5 ms ticks, and the error
// is first order in the step (the 2.5 ms fast scene has about 3x of it).
struct Trace {
  std::vector<double> i_R, alpha, x;
};

// Voltage pulses of +-amplitude, 40 ms each, from upright, for `duration`;
// sampled every `sample` seconds (the 5 ms ticks; 10 ms for a step that does
// not divide 5 ms).
Trace PulseTrace(const std::string& scene, double timestep, double sample = 5e-3,
                 double amplitude = 1.5, double duration = 0.3) {
  sim::Twin twin(scene);
  twin.SetTimestep(timestep);
  twin.ResetUpright(0.0);
  Trace tr;
  const long per_pulse = std::lround(40e-3 / timestep), per_sample = std::lround(sample / timestep);
  const long steps = std::lround(duration / timestep);  // before |alpha| reaches 30 deg
  for (long k = 0; k < steps;) {
    const double u = (k / per_pulse) % 2 ? -amplitude : amplitude;
    twin.SetVoltages(u, u);
    for (long s = 0; s < per_sample; ++s, ++k) twin.Step();
    tr.i_R.push_back(twin.current_R());
    tr.alpha.push_back(twin.alpha());
    tr.x.push_back(twin.data()->qpos[twin.layout().x]);
  }
  return tr;
}
// Every second sample of a 5 ms trace: the 10 ms samples.
Trace Every10ms(const Trace& t) {
  Trace out;
  for (size_t k = 1; k < t.i_R.size(); k += 2) {
    out.i_R.push_back(t.i_R[k]);
    out.alpha.push_back(t.alpha[k]);
    out.x.push_back(t.x[k]);
  }
  return out;
}

double MaxAbs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}
double MaxDiff(const std::vector<double>& a, const std::vector<double>& b) {
  double m = 0;
  for (size_t k = 0; k < a.size(); ++k) m = std::max(m, std::abs(a[k] - b[k]));
  return m;
}

struct StepErrors {
  double current, alpha, x;  // max error / peak of the reference
};
StepErrors Errors(const Trace& t, const Trace& ref) {
  const bool every10 = t.i_R.size() < ref.i_R.size();  // a 2 ms trace, 10 ms samples
  const Trace r = every10 ? Every10ms(ref) : ref;
  return {MaxDiff(t.i_R, r.i_R) / MaxAbs(ref.i_R), MaxDiff(t.alpha, r.alpha) / MaxAbs(ref.alpha),
          MaxDiff(t.x, r.x) / MaxAbs(ref.x)};
}

TEST_F(PhysicsTest, CoarseStepMatchesFineStepReference) {
  const Trace ref = PulseTrace(Mjcf("scene.xml"), 2.5e-5);
  const StepErrors e = Errors(PulseTrace(Mjcf("scene.xml"), 1e-3), ref);
  const StepErrors e2 = Errors(PulseTrace(Mjcf("scene.xml"), 2e-3, 10e-3), ref);
  const StepErrors fast = Errors(PulseTrace(Mjcf("scene.xml"), 2.5e-3), ref);
  for (const auto& [h, v] : {std::pair{1.0, e}, std::pair{2.0, e2}, std::pair{2.5, fast}}) {
    std::printf("%.1f ms vs 25 us, max error / peak: current %.3g, alpha %.3g, x %.3g\n", h,
                v.current, v.alpha, v.x);
  }
  RecordProperty("current_error_1ms", std::to_string(e.current));
  // 3 % of the peak at 1 ms (3.75 electrical time constants per step): the
  // cross-validation budget of docs/validation.md is 2 % RMS.
  constexpr double kCoarseTol = 0.03;
  EXPECT_LT(e.current, kCoarseTol);
  EXPECT_LT(e.alpha, kCoarseTol);
  EXPECT_LT(e.x, kCoarseTol);
  // The back-EMF coupled over the step (the motor's implicit damping and its
  // end current at the end-of-step speed): the current's error was 2.7 % at
  // 1 ms and 8.5 % at 2.5 ms with the start-of-step speed alone.
  EXPECT_LT(e.current, 0.01);
  EXPECT_LT(fast.current, kCoarseTol);
  EXPECT_LT(fast.alpha, kCoarseTol);
  // First order: 2.5x the step, 2x to 4x the error.
  EXPECT_GT(fast.current / e.current, 2.0);
  EXPECT_LT(fast.current / e.current, 4.0);

  // Full battery voltage: the driver holds the current at its 3 A limit for
  // whole steps, where the circuit's torque does not depend on the speed and
  // the handed-over damping is an error of its own (docs/decisions.md). The
  // errors stay those of the unlimited pulses (0.15 s, before the fall).
  const Trace ref_hard = PulseTrace(Mjcf("scene.xml"), 2.5e-5, 5e-3, 7.4, 0.15);
  ASSERT_GT(MaxAbs(ref_hard.i_R), 2.999);  // the limit is reached
  const StepErrors hard = Errors(PulseTrace(Mjcf("scene.xml"), 1e-3, 5e-3, 7.4, 0.15), ref_hard);
  std::printf("7.4 V pulses, 1 ms vs 25 us: current %.3g, alpha %.3g, x %.3g\n", hard.current,
              hard.alpha, hard.x);
  EXPECT_LT(hard.current, 0.01);
  EXPECT_LT(hard.alpha, kCoarseTol);
  EXPECT_LT(hard.x, kCoarseTol);
}

}  // namespace
}  // namespace twip::testing
