// The CQLKF's local measurement model C_l (6.15)-(6.18), Table C.1, against
// the twin's real sensor plugins (registers read through the firmware's HAL,
// sim/firmware_hal.h): signs and scales of the encoder virtual measurement,
// gyro x (heading rate), gyro y (tilt rate) and accelerometer z (tilt).
// A sign or axis mix-up between the estimator's design and the plugins' chip
// frames would give a slope of -1 or 0 here.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "estimator/generated/runtime_params.h"
#include "plugins/encoder_sensor.h"
#include "sim/firmware_hal.h"
#include "sim/ideal_loop.h"
#include "sim/twin.h"

namespace twip::sim {
namespace {

const std::string kScene = std::string(TWIP_MJCF_DIR) + "/scene.xml";
const auto& kC = estimator::gen::kCqlkf.C_l;

// x_l = (alpha, v_alpha, v_d, v_theta, i_R, i_L) of the twin now.
std::vector<double> LowerState(const Twin& twin) {
  const TrueState s = ReadTrueState(twin, 0.0);
  return {s.alpha, s.v_alpha, s.v_d, s.v_theta, s.i_R, s.i_L};
}
double Row(int r, const std::vector<double>& x) {
  double y = 0;
  for (int c = 0; c < 6; ++c) y += kC[r][c] * x[c];
  return y;
}

// Least-squares slope of measured on predicted through the origin, and the
// residual RMS.
struct Fit {
  double slope = 0, residual = 0, predicted_rms = 0;
};
Fit FitSlope(const std::vector<double>& pred, const std::vector<double>& meas) {
  double pp = 0, pm = 0;
  for (size_t i = 0; i < pred.size(); ++i) {
    pp += pred[i] * pred[i];
    pm += pred[i] * meas[i];
  }
  Fit f;
  f.slope = pm / pp;
  double rr = 0;
  for (size_t i = 0; i < pred.size(); ++i) rr += std::pow(meas[i] - f.slope * pred[i], 2);
  f.residual = std::sqrt(rr / pred.size());
  f.predicted_rms = std::sqrt(pp / pred.size());
  return f;
}

// Scale errors of the chips are at most 0.5 % (accelerometer), 0.2 % (gyro),
// the encoders' radius error 1 % (plugins/README.md); the linearization of
// sin(alpha) at 0.15 rad is 0.4 %. Slopes within 3 % of 1.
constexpr double kSlopeTolerance = 0.03;

// Driving off with unequal voltages from upright: the robot speeds up, turns
// and tips (until 0.15 rad, where cos(alpha) in the gyro's x axis would
// show); every 5 ms the registers against C_l times the true state.
TEST(MeasurementModel, EncoderAndGyroRowsMatchThePluginsWhileDriving) {
  Twin twin(kScene);
  twin.ResetUpright(0.0);
  plugins::ReseedSensors(twin.model(), twin.data(), 11);
  mj_forward(twin.model(), twin.data());
  FirmwareHal hal(&twin);
  const double h = twin.timestep();
  const int per_tick = static_cast<int>(std::lround(0.005 / h));
  ASSERT_NEAR(per_tick * h, 0.005, 1e-12);
  twin.SetVoltages(3.0, 0.5);
  std::vector<double> p_enc, m_enc, p_gx, m_gx, p_gy, m_gy;
  firmware::EncoderCounters enc0 = hal.ReadEncoders();
  std::vector<double> x0 = LowerState(twin);
  for (int tick = 0; tick < 60 && std::abs(twin.alpha()) < 0.15; ++tick) {  // gyro x sees v_theta cos(alpha)
    for (int i = 0; i < per_tick; ++i) twin.Step();
    mj_forward(twin.model(), twin.data());
    const std::vector<double> x1 = LowerState(twin);
    const firmware::ImuRegisters imu = hal.ReadImu();
    const firmware::EncoderCounters enc1 = hal.ReadEncoders();
    // (6.17): the sum of both counter increments over the step, against the
    // state in the middle of the step (trapezoid).
    std::vector<double> xm(6);
    for (int c = 0; c < 6; ++c) xm[c] = 0.5 * (x0[c] + x1[c]);
    p_enc.push_back(Row(0, xm));
    m_enc.push_back(static_cast<int16_t>(enc1.right - enc0.right) +
                    static_cast<int16_t>(enc1.left - enc0.left));
    p_gx.push_back(Row(1, x1));
    m_gx.push_back(imu.gyro[0]);
    p_gy.push_back(Row(2, x1));
    m_gy.push_back(imu.gyro[1]);
    enc0 = enc1;
    x0 = x1;
  }
  ASSERT_GE(p_enc.size(), 15u);
  const Fit e = FitSlope(p_enc, m_enc), gx = FitSlope(p_gx, m_gx), gy = FitSlope(p_gy, m_gy);
  // The signals really moved (in LSB / counts per step).
  ASSERT_GT(e.predicted_rms, 20.0);
  ASSERT_GT(gx.predicted_rms, 100.0);
  ASSERT_GT(gy.predicted_rms, 100.0);
  EXPECT_NEAR(e.slope, 1.0, kSlopeTolerance);
  EXPECT_NEAR(gx.slope, 1.0, kSlopeTolerance);
  EXPECT_NEAR(gy.slope, 1.0, kSlopeTolerance);
  // Residuals: counter quantization (1 count each) plus the trapezoid; the
  // gyro's noise (2.8 LSB), its filter lag and 1 deg misalignment.
  EXPECT_LT(e.residual, 0.1 * e.predicted_rms);
  EXPECT_LT(gx.residual, 0.1 * gx.predicted_rms);
  EXPECT_LT(gy.residual, 0.1 * gy.predicted_rms);
}

// Held still at a tilt (mj_inverse: the generalized forces that make qacc
// zero are applied), the accelerometer's z register against c_S alpha.
TEST(MeasurementModel, AccelerometerRowMatchesThePluginAtKnownTilts) {
  Twin twin(kScene);
  mjModel* m = twin.model();
  mjData* d = twin.data();
  FirmwareHal hal(&twin);
  std::vector<double> pred, meas;
  for (double alpha : {-0.15, -0.1, -0.05, 0.05, 0.1, 0.15}) {
    twin.ResetUpright(alpha);
    plugins::ReseedSensors(m, d, 5);
    mj_forward(m, d);
    for (int i = 0; i < m->nv; ++i) d->qacc[i] = 0;
    mj_inverse(m, d);
    for (int i = 0; i < m->nv; ++i) d->qfrc_applied[i] = d->qfrc_inverse[i] - d->qfrc_actuator[i];
    mj_forward(m, d);
    double acc = 0;
    for (int i = 0; i < m->nv; ++i) acc = std::max(acc, std::abs(d->qacc[i]));
    ASSERT_LT(acc, 1e-3) << "the hold left qacc " << acc << " at alpha " << alpha;
    std::vector<double> x = LowerState(twin);
    pred.push_back(Row(3, x));
    meas.push_back(hal.ReadImu().acc[2]);
  }
  const Fit f = FitSlope(pred, meas);
  EXPECT_NEAR(f.slope, 1.0, kSlopeTolerance);
  // The misalignment (up to 1 deg: 4.5 LSB) is an offset the symmetric tilts
  // leave out of the slope; noise 2.3 LSB rms.
  EXPECT_LT(f.residual, 8.0);
}

}  // namespace
}  // namespace twip::sim
