#include "sim/link_study.h"

#include <cmath>
#include <limits>

#include "plugins/seeded_random.h"
#include "firmware/protocol.h"

namespace twip::sim {

LinkStudy RunLinkStudy(const LinkStudySpec& spec) {
  Tracker tracker(spec.tracker);
  PcLink link(spec.link);
  LinkStudy r;
  std::vector<double> image_time;  // by packet id
  for (int64_t n = 0;; ++n) {
    const double t = tracker.ImageTime(n);
    if (t > spec.duration) break;
    firmware::TrackerSample p;
    p.index = static_cast<uint32_t>(n + spec.tracker.offset);
    link.Send(t + spec.tracker.latency, FrameOf(p, static_cast<uint8_t>(n & 0xff)));
    image_time.push_back(t);
  }
  link.Flush();
  std::vector<ByteArrival> bytes;
  link.Receive(std::numeric_limits<double>::infinity(), &bytes);
  firmware::FrameParser parser;
  for (const ByteArrival& b : bytes) parser.Feed(&b.byte, 1, [&](const firmware::Packet&) { ++r.parsed; });
  r.crc_errors = parser.crc_errors();
  r.sent = link.fates().size();
  r.outages = link.outages();
  for (const PacketFate& fate : link.fates()) {
    if (fate.dropped) {
      ++r.lost;
      continue;
    }
    const double t0 = image_time[fate.id];
    r.t_image.push_back(t0);
    r.arrival.push_back(fate.t_last_byte);
    r.delay.push_back(fate.t_last_byte - t0);
    // The firmware reads the UART at its ticks: the first tick at or after the byte.
    const int64_t k = spec.clock.LastTickAt(fate.t_last_byte);
    const double tick = spec.clock.TickTime(k) >= fate.t_last_byte - 1e-12
                            ? spec.clock.TickTime(k)
                            : spec.clock.TickTime(k + 1);
    r.delay_tick.push_back(tick - t0);
    r.burst_position.push_back(fate.position);
  }
  r.clump_sizes = ClumpSizes(r.arrival, 0.5 * spec.tracker.sample_time);
  size_t i = 0, clumps = 0, first_latest = 0;
  for (int size : r.clump_sizes) {
    if (size >= 2) {
      ++clumps;
      bool latest = true;
      for (int j = 1; j < size; ++j) latest = latest && r.delay[i] >= r.delay[i + j];
      if (latest) ++first_latest;
    }
    i += size;
  }
  r.first_is_latest = clumps ? static_cast<double>(first_latest) / clumps : 0;
  return r;
}

std::vector<double> IidGammaDelays(size_t n, double shape, double scale, uint64_t seed) {
  random::Generator g(seed, random::StreamId("iid-gamma"));
  std::vector<double> x(n);
  for (double& e : x) e = g.Gamma(shape, scale);
  return x;
}

}  // namespace twip::sim
