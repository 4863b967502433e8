#include "firmware/firmware.h"

#include <math.h>

#include "controller/generated/runtime_params.h"
#include "controller/runtime/angles.h"
#include "controller/runtime/control_law.h"
#include "controller/runtime/friction_compensation.h"
#include "controller/runtime/guidance.h"

namespace twip::firmware {

namespace rt = controller::rt;
namespace gen = controller::gen;

namespace {
// Upper bound of UART bytes taken per tick: 5 ms at 115200 baud is 58 bytes;
// a burst of the PC link (up to 64 packets) is worked off over a few ticks.
constexpr int kRxChunksPerTick = 8;  // x 64 bytes

int16_t Duty(float u, float u_battery) {
  float d = u / u_battery * static_cast<float>(kPwmFull);
  d = d > kPwmFull ? kPwmFull : (d < -kPwmFull ? -kPwmFull : d);
  return static_cast<int16_t>(lroundf(d));
}
}  // namespace

void Firmware::Init(Hal* hal, const FirmwareParams& params, Boot boot) {
  hal_ = hal;
  p_ = params;
  boot_ = boot;
  mode_ = Mode::kIdle;
  tick_ = 0;
  parser_ = FrameParser();
  est_.Init(p_);
  counters_ = Counters();
  out_ = StepOutput();
  setpoint_ = Setpoint();
  have_tracker_ = false;
  tx_seq_ = 0;
  hal_->WritePwm(0, 0);
  hal_->WriteStatus(0);
}

void Firmware::Step() {
  // 1. Local sensors first.
  imu_ = hal_->ReadImu();
  enc_ = hal_->ReadEncoders();
  // 2. Serial input, stamped with this tick.
  for (int chunk = 0; chunk < kRxChunksPerTick; ++chunk) {
    const size_t n = hal_->ReadUart(rx_buf_, sizeof(rx_buf_));
    for (size_t i = 0; i < n; ++i) {
      parser_.Push(rx_buf_[i]);
      Packet pkt;
      while (parser_.Pop(&pkt)) HandlePacket(pkt);
    }
    if (n < sizeof(rx_buf_)) break;
  }
  counters_.crc_errors = parser_.crc_errors();
  // 3. Clock estimation / time conversion: estimator/ (not in yet).
  // 4. State estimation, with the voltages applied during the last tick.
  est_.Update(imu_, enc_, out_.u.u_R, out_.u.u_L);
  // 5. Modes and safety.
  const StateEstimate& s = est_.state();
  out_.dead_reckoning =
      !have_tracker_ || static_cast<float>(tick_ - last_tracker_tick_) * p_.dt > p_.tracker_timeout;
  if (boot_ == Boot::kBalance && mode_ == Mode::kIdle && est_.valid()) {
    if (fabsf(s.alpha) < p_.arm_tilt_limit) {
      Arm();
      boot_ = Boot::kIdle;  // once
    }
  }
  const bool armed = mode_ == Mode::kBalancing || mode_ == Mode::kSetpoint;
  if (armed && fabsf(s.alpha) > p_.fall_tilt_limit) {
    mode_ = Mode::kFallen;
    ++counters_.falls;
  }
  if (mode_ == Mode::kSetpoint && have_tracker_ &&
      static_cast<float>(tick_ - last_tracker_tick_) * p_.dt > p_.dead_reckoning_limit) {
    HoldHere();  // tracker gone too long: stop where dead reckoning says we are
  }
  if (mode_ == Mode::kBalancing && fabsf(s.v_d) < p_.rest_speed && fabsf(s.v_alpha) < p_.rest_rate) {
    est_.LearnBalancePoint();
  }
  // 6. Guidance, governor, controller, friction compensation.
  Control();
  // 7. Actuators and status.
  Outputs();
  // 8. Telemetry.
  if (p_.telemetry_every > 0 && tick_ % p_.telemetry_every == 0) SendTelemetry();
  ++tick_;
}

void Firmware::HandlePacket(const Packet& pkt) {
  ++counters_.packets;
  switch (pkt.type) {
    case kPacketTracker: {
      TrackerSample m;
      if (!DecodeTracker(pkt, &m) || !isfinite(m.x) || !isfinite(m.y) || !isfinite(m.theta)) {
        ++counters_.malformed;
        return;
      }
      if (have_tracker_) {
        counters_.tracker_seq_gaps += static_cast<uint8_t>(pkt.seq - last_tracker_seq_ - 1);
      }
      last_tracker_seq_ = pkt.seq;
      last_tracker_tick_ = tick_;  // R_k stamp (6.4)
      last_tracker_index_ = m.index;
      have_tracker_ = true;
      ++counters_.tracker_samples;
      est_.Tracker(m);
      return;
    }
    case kPacketSetpoint: {
      Setpoint sp;
      if (!DecodeSetpoint(pkt, &sp) || !isfinite(sp.x) || !isfinite(sp.y) ||
          !isfinite(sp.theta)) {
        ++counters_.malformed;
        return;
      }
      setpoint_ = sp;
      ++counters_.setpoints;
      if (mode_ == Mode::kBalancing || mode_ == Mode::kSetpoint) mode_ = Mode::kSetpoint;
      return;
    }
    case kPacketCommand: {
      if (pkt.len != kCommandPayload) {
        ++counters_.malformed;
        return;
      }
      if (pkt.payload[0] == kCommandDisarm) {
        mode_ = Mode::kIdle;
      } else if (pkt.payload[0] == kCommandBalance) {
        if (mode_ == Mode::kIdle && est_.valid() && fabsf(est_.state().alpha) < p_.arm_tilt_limit) {
          Arm();
        } else if (mode_ == Mode::kSetpoint) {
          HoldHere();
        } else if (mode_ != Mode::kBalancing) {
          ++counters_.arm_rejected;
        }
      } else {
        ++counters_.malformed;
      }
      return;
    }
    default:
      ++counters_.unknown;
      return;
  }
}

void Firmware::Arm() {
  HoldHere();
}

void Firmware::HoldHere() {
  d_ref_ = est_.state().d;
  theta_ref_ = est_.state().theta_odo;
  mode_ = Mode::kBalancing;
}

void Firmware::Control() {
  const StateEstimate& s = est_.state();
  if (mode_ != Mode::kBalancing && mode_ != Mode::kSetpoint) {
    out_.u = {0.0f, 0.0f};
    out_.saturated = false;
    out_.governor = rt::GovernorStatus::kInactive;
    out_.V_D = out_.V_T = out_.eta_L = out_.eta_S = 0.0f;
    return;
  }
  float e[rt::kStates];
  if (mode_ == Mode::kBalancing) {  // hold: errors of the encoder odometry
    e[rt::kD] = d_ref_ - s.d;
    e[rt::kTheta] = rt::WrapAngle(theta_ref_ - s.theta_odo);
  } else {  // (5.9)-(5.15) on the fused pose
    const rt::PlanarPose desired{setpoint_.x, setpoint_.y, setpoint_.theta};
    const rt::PlanarPose estimated{s.x, s.y, s.theta};
    const rt::GuidanceResult g = rt::Guidance(rt::GuidanceParams{}, desired, estimated, s.v_d);
    e[rt::kD] = g.e_d;
    e[rt::kTheta] = g.e_theta;
  }
  e[rt::kAlpha] = -s.alpha;  // (5.7): desired upright and at rest
  e[rt::kVAlpha] = -s.v_alpha;
  e[rt::kVD] = -s.v_d;
  e[rt::kVTheta] = -s.v_theta;
  e[rt::kIR] = -s.i_R;
  e[rt::kIL] = -s.i_L;
  out_.e_d = e[rt::kD];
  out_.e_theta = e[rt::kTheta];
  const rt::GovernorResult gov = rt::GovernSetpoint(gen::kDoaSetpoint, e);  // (5.34)-(5.47)
  out_.governor = gov.status;
  out_.V_D = gov.V_D;
  out_.V_T = gov.V_T;
  out_.eta_L = gov.eta_L;
  out_.eta_S = gov.eta_S;
  const rt::WheelVoltages u_C = rt::ControlLaw(gen::kK, gov.e_C);  // (5.19)
  const rt::WheelVoltages u_F =
      rt::FrictionCompensation(gen::kFriction, s.omega_delta_R, s.omega_delta_L);  // (5.6)
  const rt::PlantInput in = rt::PlantInputSaturated(u_C, u_F, {0.0f, 0.0f}, p_.u_battery);
  out_.u = in.u;
  out_.saturated = in.saturated;
  if (in.saturated) ++counters_.saturated_ticks;
}

void Firmware::Outputs() {
  out_.duty_R = Duty(out_.u.u_R, p_.u_battery);
  out_.duty_L = Duty(out_.u.u_L, p_.u_battery);
  // The voltage the bridge really applies (the duty's 1000 increments).
  out_.u = {static_cast<float>(out_.duty_R) * p_.u_battery / kPwmFull,
            static_cast<float>(out_.duty_L) * p_.u_battery / kPwmFull};
  hal_->WritePwm(out_.duty_R, out_.duty_L);
  uint8_t status = 0;
  if (mode_ == Mode::kBalancing || mode_ == Mode::kSetpoint) status |= kStatusArmed;
  if (mode_ == Mode::kFallen) status |= kStatusFallen;
  if (!out_.dead_reckoning) status |= kStatusTrackerOk;
  if (out_.saturated) status |= kStatusSaturated;
  hal_->WriteStatus(status);
}

uint8_t Firmware::Telemetry(uint8_t* b) const {
  const StateEstimate& s = est_.state();
  uint8_t flags = 0;
  if (mode_ == Mode::kBalancing || mode_ == Mode::kSetpoint) flags |= kStatusArmed;
  if (mode_ == Mode::kFallen) flags |= kStatusFallen;
  if (!out_.dead_reckoning) flags |= kStatusTrackerOk;
  if (out_.saturated) flags |= kStatusSaturated;
  auto sat16 = [](uint32_t v) { return static_cast<uint16_t>(v > 0xFFFFu ? 0xFFFFu : v); };
  PutU32(b + 0, tick_);
  b[4] = static_cast<uint8_t>(mode_);
  b[5] = flags;
  PutU16(b + 6, static_cast<uint16_t>(out_.duty_R));
  PutU16(b + 8, static_cast<uint16_t>(out_.duty_L));
  PutF32(b + 10, s.alpha);
  PutF32(b + 14, s.v_alpha);
  PutF32(b + 18, s.d);
  PutF32(b + 22, s.v_d);
  PutF32(b + 26, s.x);
  PutF32(b + 30, s.y);
  PutF32(b + 34, s.theta);
  PutF32(b + 38, s.v_theta);
  b[42] = static_cast<uint8_t>(out_.governor);
  b[43] = static_cast<uint8_t>(counters_.falls > 255 ? 255 : counters_.falls);
  PutU16(b + 44, sat16(counters_.packets));
  PutU16(b + 46, sat16(counters_.crc_errors));
  PutU16(b + 48, sat16(counters_.malformed + counters_.unknown));
  PutU16(b + 50, sat16(counters_.tracker_seq_gaps));
  PutU32(b + 52, last_tracker_index_);
  return kTelemetryPayload;
}

void Firmware::SendTelemetry() {
  uint8_t payload[kTelemetryPayload];
  const uint8_t len = Telemetry(payload);
  const size_t n = EncodeFrame(kPacketTelemetry, tx_seq_++, payload, len, tx_buf_, sizeof(tx_buf_));
  const size_t sent = hal_->WriteUart(tx_buf_, n);
  counters_.tx_dropped += static_cast<uint32_t>(n - sent);
}

}  // namespace twip::firmware
