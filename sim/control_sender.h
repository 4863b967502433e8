// The PC side's reliable control channel (docs/protocol.md, "Reliability"):
// set points (0x03) and commands (0x04) are numbered in one sequence (the
// frame's seq), sent in order one at a time, and each is re-sent every
// resend_period until a telemetry frame (0x81) reports its seq as the last
// control packet the firmware applied, or given up after max_sends. The
// firmware applies a copy with the seq it last applied no second time
// (Firmware::NewControl), so re-sending is idempotent. Pure C++, no MuJoCo.
#pragma once

#include <cstdint>
#include <cstddef>
#include <utility>
#include <vector>

#include "firmware/protocol.h"

namespace twip::sim {

struct ControlConfig {
  // [s] above the link's longest delay plus a telemetry period (161 ms + 10 ms,
  // docs/protocol.md), so a packet that arrives is not re-sent.
  double resend_period = 0.2;
  int max_sends = 25;  // 5 s of re-sending, then it is given up (and reported)
};

// What happened to one control packet.
struct ControlRecord {
  double t_due = 0;      // [s] the scenario's time
  uint8_t type = 0, seq = 0;
  int sends = 0;         // copies handed to the link
  double t_first = -1;   // [s] first copy ready for the link
  double t_ack = -1;     // [s] the telemetry frame that acknowledged it; -1: none
  bool given_up = false;
};

class ControlSender {
 public:
  explicit ControlSender(ControlConfig config = {});
  // A set point or command due at t (non-decreasing over the calls);
  // returns its seq.
  uint8_t Add(double t, const firmware::Setpoint& setpoint);
  uint8_t Add(double t, const firmware::ModeCommand& command);
  // Appends the frames to hand to the link now, t_min < ready <= t: first
  // copies and re-sends that are due, each with its ready time >= t_min (the
  // time the link has been fed up to).
  void Poll(double t_min, double t,
            std::vector<std::pair<double, std::vector<uint8_t>>>* out);
  // A telemetry frame the PC decoded at time t.
  void OnTelemetry(double t, const firmware::Telemetry& telemetry);

  const ControlConfig& config() const { return config_; }
  const std::vector<ControlRecord>& records() const { return records_; }
  size_t sends() const;
  size_t acked() const;
  size_t given_up() const;
  size_t unacknowledged() const;  // neither acknowledged nor given up (yet)
  double max_ack_delay() const;   // [s] first copy -> acknowledgement

 private:
  template <class P>
  uint8_t AddPacket(double t, const P& packet);

  ControlConfig config_;
  std::vector<ControlRecord> records_;
  std::vector<std::vector<uint8_t>> frames_;
  size_t head_ = 0;         // the packet in flight (records_ index)
  double head_since_ = 0;   // [s] it became the head (ack or give-up of the one before)
  double next_send_ = 0;    // [s] its next copy is due
  uint8_t seq_ = 0;
};

}  // namespace twip::sim
