// The serial protocol of docs/protocol.md on the MCU side: CRC, frame
// encoder into a caller's buffer, and a byte-wise parser with fixed buffers
// and resynchronization, plus the payloads the firmware knows. MCU-style: no
// heap, no exceptions, no standard containers.
#pragma once

#include <stddef.h>
#include <stdint.h>

namespace twip::firmware {

inline constexpr uint8_t kSync0 = 0xA5;
inline constexpr uint8_t kSync1 = 0x5A;
inline constexpr size_t kFrameOverhead = 7;  // sync (2) + type + seq + len + crc (2)
inline constexpr size_t kMaxPayload = 255;
inline constexpr size_t kMaxFrame = kMaxPayload + kFrameOverhead;

// Packet types (docs/protocol.md).
enum PacketType : uint8_t {
  kPacketTracker = 0x01,    // tracker sample D_T (2.5), 16 bytes
  kPacketTrajectory = 0x02, // trajectory point, 48 bytes
  kPacketSetpoint = 0x03,   // desired pose x, y, theta, 12 bytes
  kPacketCommand = 0x04,    // mode command, 1 byte
  kPacketTelemetry = 0x81,  // robot -> PC
};

uint16_t Crc16Ccitt(const uint8_t* data, size_t n, uint16_t crc = 0xFFFF);

// Writes one frame into out[0 .. len+7); returns its size, or 0 if `cap` is
// too small or len > kMaxPayload.
size_t EncodeFrame(uint8_t type, uint8_t seq, const uint8_t* payload, size_t len, uint8_t* out,
                   size_t cap);

struct Packet {
  uint8_t type = 0, seq = 0, len = 0;
  uint8_t payload[kMaxPayload] = {};
};

// Byte-wise parser. Bytes wait in a ring window that always starts at a
// candidate sync byte; a frame whose checksum fails is dropped and the bytes
// after its first sync byte are scanned again, so a frame that starts inside
// a corrupted or truncated one is still found (the rule of docs/protocol.md).
// Frames are cut out of the window by Pop(), so one rejected long frame can
// release many short ones without a packet queue. Use: after each Push, Pop
// until it returns false. If the window is full (kRing bytes not popped),
// Push discards the oldest frame and counts it in overflows().
class FrameParser {
 public:
  static constexpr size_t kRing = 512;  // power of two >= kMaxFrame + 1

  void Push(uint8_t byte);
  bool Pop(Packet* out);

  uint32_t frames() const { return frames_; }          // good frames, popped or overflowed
  uint32_t crc_errors() const { return crc_errors_; }
  uint32_t skipped_bytes() const { return skipped_; }  // bytes dropped while hunting for sync
  uint32_t overflows() const { return overflows_; }

 private:
  uint8_t At(size_t i) const { return ring_[(head_ + i) & (kRing - 1)]; }
  void Drop(size_t n) {
    head_ = (head_ + n) & (kRing - 1);
    count_ -= n;
  }
  // Takes the next good frame from the front of the window into *out (if
  // not null); false if the window holds no complete frame.
  bool Next(Packet* out);

  uint8_t ring_[kRing] = {};
  size_t head_ = 0, count_ = 0;
  uint32_t frames_ = 0, crc_errors_ = 0, skipped_ = 0, overflows_ = 0;
};

// Little-endian field access.
inline uint32_t GetU32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | static_cast<uint32_t>(p[1]) << 8 |
         static_cast<uint32_t>(p[2]) << 16 | static_cast<uint32_t>(p[3]) << 24;
}
inline void PutU32(uint8_t* p, uint32_t x) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>(x >> (8 * i));
}
float GetF32(const uint8_t* p);
void PutF32(uint8_t* p, float f);
inline void PutU16(uint8_t* p, uint16_t x) {
  p[0] = static_cast<uint8_t>(x);
  p[1] = static_cast<uint8_t>(x >> 8);
}
inline uint16_t GetU16(const uint8_t* p) {
  return static_cast<uint16_t>(p[0] | (p[1] << 8));
}

// 0x01 tracker sample.
struct TrackerSample {
  uint32_t index = 0;                 // T_k
  float x = 0, y = 0, theta = 0;      // [m, m, rad]
};
inline constexpr size_t kTrackerPayload = 16;
bool DecodeTracker(const Packet& p, TrackerSample* out);

// 0x03 set point: desired pose of the axle midpoint in the tracker frame.
struct Setpoint {
  float x = 0, y = 0, theta = 0;  // [m, m, rad]
};
inline constexpr size_t kSetpointPayload = 12;
bool DecodeSetpoint(const Packet& p, Setpoint* out);
size_t EncodeSetpoint(const Setpoint& s, uint8_t* out);

// 0x02 trajectory point n: the desired state of the c-d-model and the
// feedforward input at robot tick t0 + kTrajectoryTicks n, t0 the tick the
// firmware received point 0 in plus kTrajectoryLead (docs/protocol.md).
struct TrajectoryPoint {
  uint32_t n = 0;                  // point index, 0 starts a trajectory
  float x = 0, y = 0, theta = 0;   // [m, m, rad] desired pose of the axle midpoint
  float alpha = 0, v_alpha = 0;    // [rad, rad/s]
  float v_d = 0, v_theta = 0;      // [m/s, rad/s]
  float i_R = 0, i_L = 0;          // [A]
  float u_R = 0, u_L = 0;          // [V] feedforward, with the desired motion's friction (5.72)
};
inline constexpr size_t kTrajectoryPayload = 48;
inline constexpr uint32_t kTrajectoryTicks = 4;   // 20 ms between points
inline constexpr uint32_t kTrajectoryLead = 40;   // [ticks] 200 ms: points arrive ahead
bool DecodeTrajectory(const Packet& p, TrajectoryPoint* out);
size_t EncodeTrajectory(const TrajectoryPoint& t, uint8_t* out);

// 0x04 command.
enum Command : uint8_t {
  kCommandDisarm = 0,   // motors off, mode idle (also clears a fall)
  kCommandBalance = 1,  // arm and hold the position where the robot is
};
inline constexpr size_t kCommandPayload = 1;

}  // namespace twip::firmware
