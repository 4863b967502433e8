// Framing of the packets on the emulated serial line between the PC and the
// robot (Bluetooth SPP). Format, packet types and payloads: docs/protocol.md.
//
//   0xA5 0x5A | type | seq | len | payload[len] | crc16 (LE)
//   crc16 = CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF) over type..payload
//
// This is the twin's reference implementation (encoder for the PC side, a
// parser used by tools and tests). The firmware's own parser follows the same
// document. Pure C++.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <vector>

namespace twip::sim {

inline constexpr uint8_t kSync0 = 0xA5;
inline constexpr uint8_t kSync1 = 0x5A;
inline constexpr size_t kFrameOverhead = 7;  // sync (2) + type + seq + len + crc (2)
inline constexpr size_t kMaxPayload = 255;

// Packet types (docs/protocol.md). PC -> robot below 0x80, robot -> PC from 0x80.
enum class PacketType : uint8_t {
  kTrackerSample = 0x01,  // D_T: tracker index and pose (2.5)
  kTrajectory = 0x02,     // reserved: trajectory segment (Fig. 2.8)
  kSetpoint = 0x03,       // reserved: set point
  kTelemetry = 0x81,      // reserved: robot log data
};

uint16_t Crc16Ccitt(const uint8_t* data, size_t n, uint16_t crc = 0xFFFF);

// The bytes of one frame. Requires payload.size() <= kMaxPayload.
std::vector<uint8_t> EncodeFrame(uint8_t type, uint8_t seq, const std::vector<uint8_t>& payload);

// Payload of a kTrackerSample packet: 16 bytes, little-endian.
struct TrackerPayload {
  uint32_t index = 0;  // T_k, the tracker's sample index (2.4)
  float x = 0, y = 0;  // [m] marker position in the tracker frame
  float theta = 0;     // [rad] heading in (-pi, pi]
  std::vector<uint8_t> Encode() const;
  // False if the payload is not 16 bytes.
  static bool Decode(const uint8_t* data, size_t n, TrackerPayload* out);
};

struct Frame {
  uint8_t type = 0, seq = 0;
  std::vector<uint8_t> payload;
};

// Byte-wise parser with resynchronization: after a bad checksum it rescans the
// bytes of the rejected frame after its first sync byte, so a frame that starts
// inside a corrupted one is still found.
class FrameParser {
 public:
  // Feeds one received byte; complete frames queue up for Pop().
  void Push(uint8_t byte);
  bool Pop(Frame* out);

  uint64_t frames() const { return frames_; }
  uint64_t crc_errors() const { return crc_errors_; }

 private:
  enum class State { kWaitSync0, kWaitSync1, kType, kSeq, kLen, kPayload, kCrc0, kCrc1 };
  void Step(uint8_t byte, std::deque<uint8_t>& input);

  State state_ = State::kWaitSync0;
  std::vector<uint8_t> raw_;  // bytes of the frame in progress, from sync0
  Frame current_;
  size_t len_ = 0;
  uint16_t crc_rx_ = 0;
  std::deque<Frame> done_;
  std::deque<uint8_t> input_;  // bytes still to feed (Push's, re-fed ones); kept, not made per byte
  uint64_t frames_ = 0, crc_errors_ = 0;
};

}  // namespace twip::sim
