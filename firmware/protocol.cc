#include "firmware/protocol.h"

#include <string.h>

namespace twip::firmware {

uint16_t Crc16Ccitt(const uint8_t* data, size_t n, uint16_t crc) {
  for (size_t i = 0; i < n; ++i) {
    crc = static_cast<uint16_t>(crc ^ (static_cast<uint16_t>(data[i]) << 8));
    for (int b = 0; b < 8; ++b) {
      crc = (crc & 0x8000u) ? static_cast<uint16_t>((crc << 1) ^ 0x1021u)
                            : static_cast<uint16_t>(crc << 1);
    }
  }
  return crc;
}

size_t EncodeFrame(uint8_t type, uint8_t seq, const uint8_t* payload, size_t len, uint8_t* out,
                   size_t cap) {
  if (len > kMaxPayload || cap < len + kFrameOverhead) return 0;
  out[0] = kSync0;
  out[1] = kSync1;
  out[2] = type;
  out[3] = seq;
  out[4] = static_cast<uint8_t>(len);
  if (len > 0) memcpy(out + 5, payload, len);
  const uint16_t crc = Crc16Ccitt(out + 2, len + 3);
  PutU16(out + 5 + len, crc);
  return len + kFrameOverhead;
}

void FrameParser::Push(uint8_t byte) {
  if (count_ == 0 && byte != kSync0) {  // hunting: nothing to keep
    ++skipped_;
    return;
  }
  while (count_ == kRing) {  // nobody popped: make room
    if (Next(nullptr)) {
      ++overflows_;
    } else {  // cannot happen (a full window always holds a complete candidate); be safe
      Drop(1);
      ++skipped_;
    }
  }
  ring_[(head_ + count_) & (kRing - 1)] = byte;
  ++count_;
}

bool FrameParser::Next(Packet* out) {
  for (;;) {
    while (count_ > 0 && At(0) != kSync0) {
      Drop(1);
      ++skipped_;
    }
    if (count_ < 2) return false;
    if (At(1) != kSync1) {
      Drop(1);
      ++skipped_;
      continue;
    }
    if (count_ < 5) return false;
    const size_t len = At(4);
    const size_t need = len + kFrameOverhead;
    if (count_ < need) return false;
    uint16_t crc = 0xFFFF;
    for (size_t i = 2; i < need - 2; ++i) {
      const uint8_t b = At(i);
      crc = Crc16Ccitt(&b, 1, crc);
    }
    const uint16_t rx = static_cast<uint16_t>(At(need - 2) | (At(need - 1) << 8));
    if (crc != rx) {
      ++crc_errors_;
      Drop(1);  // rescan from the byte after this frame's first sync byte
      continue;
    }
    ++frames_;
    if (out) {
      out->type = At(2);
      out->seq = At(3);
      out->len = static_cast<uint8_t>(len);
      for (size_t i = 0; i < len; ++i) out->payload[i] = At(5 + i);
    }
    Drop(need);
    return true;
  }
}

bool FrameParser::Pop(Packet* out) { return Next(out); }

float GetF32(const uint8_t* p) {
  const uint32_t u = GetU32(p);
  float f;
  memcpy(&f, &u, 4);
  return f;
}

void PutF32(uint8_t* p, float f) {
  uint32_t u;
  memcpy(&u, &f, 4);
  PutU32(p, u);
}

bool DecodeTracker(const Packet& p, TrackerSample* out) {
  if (p.type != kPacketTracker || p.len != kTrackerPayload) return false;
  out->index = GetU32(p.payload);
  out->x = GetF32(p.payload + 4);
  out->y = GetF32(p.payload + 8);
  out->theta = GetF32(p.payload + 12);
  return true;
}

bool DecodeSetpoint(const Packet& p, Setpoint* out) {
  if (p.type != kPacketSetpoint || p.len != kSetpointPayload) return false;
  out->x = GetF32(p.payload);
  out->y = GetF32(p.payload + 4);
  out->theta = GetF32(p.payload + 8);
  return true;
}

size_t EncodeSetpoint(const Setpoint& s, uint8_t* out) {
  PutF32(out, s.x);
  PutF32(out + 4, s.y);
  PutF32(out + 8, s.theta);
  return kSetpointPayload;
}

bool DecodeTrajectory(const Packet& p, TrajectoryPoint* out) {
  if (p.type != kPacketTrajectory || p.len != kTrajectoryPayload) return false;
  out->n = GetU32(p.payload);
  float* f[] = {&out->x,   &out->y,   &out->theta, &out->alpha, &out->v_alpha, &out->v_d,
                &out->v_theta, &out->i_R, &out->i_L,   &out->u_R,     &out->u_L};
  for (int i = 0; i < 11; ++i) *f[i] = GetF32(p.payload + 4 + 4 * i);
  return true;
}

size_t EncodeTrajectory(const TrajectoryPoint& t, uint8_t* out) {
  PutU32(out, t.n);
  const float f[] = {t.x, t.y, t.theta, t.alpha, t.v_alpha, t.v_d, t.v_theta, t.i_R, t.i_L,
                     t.u_R, t.u_L};
  for (int i = 0; i < 11; ++i) PutF32(out + 4 + 4 * i, f[i]);
  return kTrajectoryPayload;
}

}  // namespace twip::firmware
