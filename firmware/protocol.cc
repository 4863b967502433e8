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
  out[5 + len] = static_cast<uint8_t>(crc);
  out[6 + len] = static_cast<uint8_t>(crc >> 8);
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

namespace {

// The visitors of the payloads' Fields(): bytes out, bytes in, and their count.
struct Writer {
  uint8_t* p;
  void Bytes(uint32_t x, int n) {
    for (int i = 0; i < n; ++i) *p++ = static_cast<uint8_t>(x >> (8 * i));
  }
  void operator()(uint8_t x) { Bytes(x, 1); }
  void operator()(uint16_t x) { Bytes(x, 2); }
  void operator()(int16_t x) { Bytes(static_cast<uint16_t>(x), 2); }
  void operator()(uint32_t x) { Bytes(x, 4); }
  void operator()(float x) {
    uint32_t u;
    memcpy(&u, &x, 4);
    Bytes(u, 4);
  }
};

struct Reader {
  const uint8_t* p;
  uint32_t Bytes(int n) {
    uint32_t x = 0;
    for (int i = 0; i < n; ++i) x |= static_cast<uint32_t>(*p++) << (8 * i);
    return x;
  }
  void operator()(uint8_t& x) { x = static_cast<uint8_t>(Bytes(1)); }
  void operator()(uint16_t& x) { x = static_cast<uint16_t>(Bytes(2)); }
  void operator()(int16_t& x) { x = static_cast<int16_t>(static_cast<uint16_t>(Bytes(2))); }
  void operator()(uint32_t& x) { x = Bytes(4); }
  void operator()(float& x) {
    const uint32_t u = Bytes(4);
    memcpy(&x, &u, 4);
  }
};

struct Sizer {
  size_t n = 0;
  template <class T>
  constexpr void operator()(const T&) {
    n += sizeof(T);
  }
};

template <class P>
constexpr size_t WireSize() {
  const P p{};
  Sizer s;
  P::Fields(p, s);
  return s.n;
}
static_assert(WireSize<TrackerSample>() == TrackerSample::kSize);
static_assert(WireSize<TrajectoryPoint>() == TrajectoryPoint::kSize);
static_assert(WireSize<Setpoint>() == Setpoint::kSize);
static_assert(WireSize<ModeCommand>() == ModeCommand::kSize);
static_assert(WireSize<Telemetry>() == Telemetry::kSize);
static_assert(sizeof(float) == 4, "float32 on the wire");

template <class P>
void EncodeFields(const P& p, uint8_t* out) {
  Writer w{out};
  P::Fields(p, w);
}

template <class P>
bool DecodeFields(const Packet& pkt, P* p) {
  if (pkt.type != P::kType || pkt.len != P::kSize) return false;
  Reader r{pkt.payload};
  P::Fields(*p, r);
  return true;
}

}  // namespace

void TrackerSample::Encode(uint8_t* out) const { EncodeFields(*this, out); }
bool TrackerSample::Decode(const Packet& p) { return DecodeFields(p, this); }
void TrajectoryPoint::Encode(uint8_t* out) const { EncodeFields(*this, out); }
bool TrajectoryPoint::Decode(const Packet& p) { return DecodeFields(p, this); }
void Setpoint::Encode(uint8_t* out) const { EncodeFields(*this, out); }
bool Setpoint::Decode(const Packet& p) { return DecodeFields(p, this); }
void ModeCommand::Encode(uint8_t* out) const { EncodeFields(*this, out); }
bool ModeCommand::Decode(const Packet& p) { return DecodeFields(p, this); }
void Telemetry::Encode(uint8_t* out) const { EncodeFields(*this, out); }
bool Telemetry::Decode(const Packet& p) { return DecodeFields(p, this); }

}  // namespace twip::firmware
