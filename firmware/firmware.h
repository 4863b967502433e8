// The robot program (thesis 2.3.3, Fig. 2.4): Init() once, Step() at every
// 5 ms timer tick R_k. One step, in the order of Fig. 2.4:
//   1. local sensors: IMU registers, encoder counters (Hal)
//   2. serial input: UART bytes -> frames (docs/protocol.md), each packet
//      stamped with the tick R_k that parsed it (6.4)
//   3. [clock parameter estimation and time conversion: estimator/, not in
//      yet; tracker samples are taken with an assumed fixed delay]
//   4. state estimation (interim: firmware/attitude_estimator.h)
//   5. set point / mode logic and the fall detector
//   6. guidance (5.9)-(5.15), setpoint command governor (5.34)-(5.47),
//      control law (5.19) and friction compensation (5.6) (controller/runtime)
//   7. actuator outputs: PWM duty (brake mode, 1000 increments), status LEDs
//   8. telemetry out (packet 0x81)
// MCU-style: float, fixed-size members, no heap, no exceptions or RTTI.
#pragma once

#include <stdint.h>

#include "controller/runtime/command_governor.h"
#include "firmware/attitude_estimator.h"
#include "firmware/hal.h"
#include "firmware/params.h"
#include "firmware/protocol.h"

namespace twip::firmware {

enum class Mode : uint8_t {
  kIdle = 0,       // motors off, waiting for a balance command
  kBalancing = 1,  // holds d and heading where it was armed
  kSetpoint = 2,   // drives to the last set point (guidance + governor)
  kFallen = 3,     // tilt beyond fall_tilt_limit: motors cut until a disarm command
};

enum class Boot : uint8_t {
  kIdle,     // wait for a balance command (0x04)
  kBalance,  // arm at the first tick with a valid tilt within arm_tilt_limit (held upright)
};

// Counters of everything that was rejected or went wrong (telemetry).
struct Counters {
  uint32_t packets = 0;           // good frames
  uint32_t crc_errors = 0;        // parser: bad checksums
  uint32_t malformed = 0;         // known type, wrong payload length or value
  uint32_t unknown = 0;           // types the firmware does not handle
  uint32_t tracker_samples = 0;
  uint32_t tracker_seq_gaps = 0;  // tracker packets missing by sequence number
  uint32_t setpoints = 0;
  uint32_t arm_rejected = 0;      // balance command while too far from upright
  uint32_t falls = 0;
  uint32_t saturated_ticks = 0;
  uint32_t tx_dropped = 0;        // telemetry bytes the UART did not take
};

// What one step decided (for telemetry and tests).
struct StepOutput {
  controller::rt::WheelVoltages u;  // [V] applied
  int16_t duty_R = 0, duty_L = 0;
  controller::rt::GovernorStatus governor = controller::rt::GovernorStatus::kInactive;
  float e_d = 0, e_theta = 0;  // [m, rad] before the governor
  // The governor's Lyapunov values (5.25) and level sets (Section 5.6), for
  // the logs: V(e) to the desired equilibrium, V(e_C) to the temporary one.
  float V_D = 0, V_T = 0, eta_L = 0, eta_S = 0;
  bool saturated = false;
  bool dead_reckoning = false;  // tracker data older than tracker_timeout
};

// Telemetry payload (0x81), docs/protocol.md.
inline constexpr uint8_t kTelemetryPayload = 56;

class Firmware {
 public:
  void Init(Hal* hal, const FirmwareParams& params, Boot boot);
  void Step();

  Mode mode() const { return mode_; }
  uint32_t tick() const { return tick_; }  // R_k of the next step
  const StateEstimate& estimate() const { return est_.state(); }
  const Counters& counters() const { return counters_; }
  const StepOutput& output() const { return out_; }
  const Setpoint& setpoint() const { return setpoint_; }
  // Fills the 0x81 payload of the current state; returns its length.
  uint8_t Telemetry(uint8_t* payload) const;

 private:
  void HandlePacket(const Packet& p);
  void Arm();
  void HoldHere();
  void Control();
  void Outputs();
  void SendTelemetry();

  Hal* hal_ = nullptr;
  FirmwareParams p_;
  Boot boot_ = Boot::kIdle;
  Mode mode_ = Mode::kIdle;
  uint32_t tick_ = 0;
  FrameParser parser_;
  AttitudeEstimator est_;
  Counters counters_;
  StepOutput out_;
  ImuRegisters imu_;
  EncoderCounters enc_;
  Setpoint setpoint_;
  float d_ref_ = 0, theta_ref_ = 0;  // balancing: where it holds
  uint32_t last_tracker_tick_ = 0;
  uint32_t last_tracker_index_ = 0;
  bool have_tracker_ = false;
  uint8_t last_tracker_seq_ = 0;
  uint8_t tx_seq_ = 0;
  uint8_t rx_buf_[64] = {};
  uint8_t tx_buf_[kTelemetryPayload + kFrameOverhead] = {};
};

}  // namespace twip::firmware
