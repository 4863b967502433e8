// The PC and Bluetooth link (thesis 2.4, 6.1.3, Figs. 6.1-6.2): the delay
// model imitates the buffering of the Windows serial-port (SPP) driver. A
// packet written into an empty driver buffer starts a hold time H drawn from a
// fitted Gamma distribution; every packet written before the hold ends joins
// the same burst; at the end of H the burst goes out over the radio and the
// robot's UART. So the packets arrive in clumps (20 ms tracker samples, H
// about 57 ms after a write on a 15.6 ms timer: three to five per clump), the first of a clump has waited the
// longest, and consecutive delays are strongly correlated (they fall by 20 ms
// within a clump and jump at the next), as in the thesis's experiments.
// The PC software writes at the ticks of its timer (poll_period), which
// smooths the edges of the delay distribution.
// Dropouts: a per-packet loss probability, a bounded driver buffer, outages
// (Poisson starts, exponential durations) during which no burst can leave,
// and bit errors on the line (rejected by the frame checksum).
// Pure C++; parameters and measured statistics: docs/protocol.md,
// docs/validation.md (`twip delays`).
#pragma once

#include <cstdint>
#include <deque>
#include <vector>

#include "firmware/protocol.h"
#include "plugins/seeded_random.h"

namespace twip::sim {

// The frame of a payload of firmware/protocol.h (TrackerSample, Setpoint,
// ...) with sequence number seq, as PcLink::Send takes it: the PC side
// frames its packets with the firmware's own encoder.
template <class P>
std::vector<uint8_t> FrameOf(const P& payload, uint8_t seq) {
  std::vector<uint8_t> f(P::kSize + firmware::kFrameOverhead);
  firmware::EncodePacket(payload, seq, f.data(), f.size());
  return f;
}

struct LinkConfig {
  double poll_period = 0.015625;   // [s] the PC software writes at its timer ticks (Windows default 15.625 ms)
  double hold_mean = 0.0565;       // [s] mean of the Gamma hold time H (fitted, docs/validation.md)
  double hold_shape = 20.0;        // [-] Gamma shape k of H
  double radio_latency = 0.006;    // [s] from the end of H to the first byte at the robot
  double baud = 115200;            // [bit/s] UART between Bluetooth module and MCU, 8N1
  double drop_probability = 0.0;   // [-] per packet, lost before the driver buffer
  int buffer_packets = 64;         // driver buffer capacity; packets beyond it are lost
  double outage_rate = 0.0;        // [1/s] rate of outage starts (Poisson)
  double outage_mean = 0.5;        // [s] mean outage duration (exponential)
  double byte_error_probability = 0.0;  // [-] per byte on the line, one bit flipped
  uint64_t seed = 1;

  double byte_time() const { return 10.0 / baud; }  // start + 8 data + stop bits
};

struct ByteArrival {
  double t = 0;      // [s] true time the byte is complete in the robot's UART
  uint8_t byte = 0;
};

// What happened to one packet.
struct PacketFate {
  uint64_t id = 0;
  double t_ready = 0;       // [s] ready for the PC software
  double t_write = 0;       // [s] written into the driver buffer (next timer tick)
  bool dropped = false;
  double t_flush = 0;       // [s] end of the hold time of its burst
  double t_last_byte = 0;   // [s] arrival of its last byte
  int64_t burst = -1;       // burst number
  int position = 0;         // 0 = first of its burst
};

class PcLink {
 public:
  explicit PcLink(LinkConfig config);
  const LinkConfig& config() const { return config_; }

  // A packet ready at t_ready (the PC software writes it at its next timer
  // tick); calls in non-decreasing t_ready. Returns its id.
  uint64_t Send(double t_ready, const std::vector<uint8_t>& bytes);
  // Appends the bytes complete at the robot by time t (in order). Every packet
  // written at or before t must have been sent before.
  void Receive(double t, std::vector<ByteArrival>* out);
  // Sends what is still held (end of a run); Receive(+inf) then drains it.
  void Flush();

  const std::vector<PacketFate>& fates() const { return fates_; }
  // The outages drawn so far, [start, end) pairs [s].
  const std::vector<std::pair<double, double>>& outages() const { return outages_; }

 private:
  struct Burst {
    double t_flush = 0;
    std::vector<uint64_t> ids;
    std::vector<std::vector<uint8_t>> bytes;
  };
  void Close();
  // The end of the outage that contains t, or t.
  double AfterOutages(double t);

  LinkConfig config_;
  random::Generator hold_rng_, drop_rng_, outage_rng_, line_rng_;
  bool open_ = false;
  Burst burst_;
  int64_t bursts_ = 0;
  double line_free_ = 0;  // [s] the line is busy until then
  std::deque<ByteArrival> in_flight_;
  std::vector<PacketFate> fates_;
  std::vector<std::pair<double, double>> outages_;
  double outage_horizon_ = 0;  // outages are drawn up to here
};

}  // namespace twip::sim
