#include "sim/control_sender.h"

#include <algorithm>

#include "sim/pc_link.h"

namespace twip::sim {

ControlSender::ControlSender(ControlConfig config) : config_(config) {}

template <class P>
uint8_t ControlSender::AddPacket(double t, const P& packet) {
  ControlRecord r;
  r.t_due = t;
  r.type = P::kType;
  r.seq = seq_++;
  records_.push_back(r);
  frames_.push_back(FrameOf(packet, r.seq));
  return r.seq;
}

uint8_t ControlSender::Add(double t, const firmware::Setpoint& setpoint) { return AddPacket(t, setpoint); }
uint8_t ControlSender::Add(double t, const firmware::ModeCommand& command) { return AddPacket(t, command); }

void ControlSender::Poll(double t_min, double t,
                         std::vector<std::pair<double, std::vector<uint8_t>>>* out) {
  while (head_ < records_.size()) {
    ControlRecord& r = records_[head_];
    const double due = r.sends == 0 ? std::max(r.t_due, head_since_) : next_send_;
    if (due > t) return;
    if (r.sends >= config_.max_sends) {  // the last copy's wait is over: give up
      r.given_up = true;
      head_since_ = due;
      ++head_;
      continue;
    }
    const double ready = std::max(due, t_min);
    if (r.sends == 0) r.t_first = ready;
    ++r.sends;
    next_send_ = ready + config_.resend_period;
    out->emplace_back(ready, frames_[head_]);
    return;  // one copy per call: the next is due resend_period later
  }
}

void ControlSender::OnTelemetry(double t, const firmware::Telemetry& telemetry) {
  if (head_ >= records_.size()) return;
  ControlRecord& r = records_[head_];
  if (r.sends == 0 || !(telemetry.flags & firmware::kTelemetryControlSeen) ||
      telemetry.control_seq != r.seq) {
    return;
  }
  r.t_ack = t;
  head_since_ = t;
  ++head_;
}

size_t ControlSender::sends() const {
  size_t n = 0;
  for (const ControlRecord& r : records_) n += static_cast<size_t>(r.sends);
  return n;
}
size_t ControlSender::acked() const {
  return static_cast<size_t>(std::count_if(records_.begin(), records_.end(),
                                           [](const ControlRecord& r) { return r.t_ack >= 0; }));
}
size_t ControlSender::given_up() const {
  return static_cast<size_t>(std::count_if(records_.begin(), records_.end(),
                                           [](const ControlRecord& r) { return r.given_up; }));
}
size_t ControlSender::unacknowledged() const { return records_.size() - acked() - given_up(); }
double ControlSender::max_ack_delay() const {
  double m = 0;
  for (const ControlRecord& r : records_) {
    if (r.t_ack >= 0) m = std::max(m, r.t_ack - r.t_first);
  }
  return m;
}

}  // namespace twip::sim
