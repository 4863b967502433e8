#include "sim/serial_frame.h"

#include <cstring>
#include <stdexcept>

namespace twip::sim {

uint16_t Crc16Ccitt(const uint8_t* data, size_t n, uint16_t crc) {
  for (size_t i = 0; i < n; ++i) {
    crc ^= static_cast<uint16_t>(data[i]) << 8;
    for (int b = 0; b < 8; ++b) {
      crc = (crc & 0x8000) ? static_cast<uint16_t>((crc << 1) ^ 0x1021) : static_cast<uint16_t>(crc << 1);
    }
  }
  return crc;
}

std::vector<uint8_t> EncodeFrame(uint8_t type, uint8_t seq, const std::vector<uint8_t>& payload) {
  if (payload.size() > kMaxPayload) throw std::invalid_argument("payload longer than 255 bytes");
  std::vector<uint8_t> f;
  f.reserve(payload.size() + kFrameOverhead);
  f.push_back(kSync0);
  f.push_back(kSync1);
  f.push_back(type);
  f.push_back(seq);
  f.push_back(static_cast<uint8_t>(payload.size()));
  for (uint8_t b : payload) f.push_back(b);
  const uint16_t crc = Crc16Ccitt(f.data() + 2, f.size() - 2);
  f.push_back(static_cast<uint8_t>(crc & 0xff));
  f.push_back(static_cast<uint8_t>(crc >> 8));
  return f;
}

namespace {
void PutU32(std::vector<uint8_t>& v, uint32_t x) {
  for (int i = 0; i < 4; ++i) v.push_back(static_cast<uint8_t>(x >> (8 * i)));
}
uint32_t GetU32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | static_cast<uint32_t>(p[1]) << 8 |
         static_cast<uint32_t>(p[2]) << 16 | static_cast<uint32_t>(p[3]) << 24;
}
uint32_t FloatBits(float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  return u;
}
float BitsFloat(uint32_t u) {
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}
}  // namespace

std::vector<uint8_t> TrackerPayload::Encode() const {
  std::vector<uint8_t> v;
  PutU32(v, index);
  PutU32(v, FloatBits(x));
  PutU32(v, FloatBits(y));
  PutU32(v, FloatBits(theta));
  return v;
}

bool TrackerPayload::Decode(const uint8_t* data, size_t n, TrackerPayload* out) {
  if (n != 16) return false;
  out->index = GetU32(data);
  out->x = BitsFloat(GetU32(data + 4));
  out->y = BitsFloat(GetU32(data + 8));
  out->theta = BitsFloat(GetU32(data + 12));
  return true;
}

void FrameParser::Push(uint8_t byte) {
  input_.push_back(byte);  // empty between calls
  while (!input_.empty()) {
    const uint8_t b = input_.front();
    input_.pop_front();
    Step(b, input_);
  }
}

bool FrameParser::Pop(Frame* out) {
  if (done_.empty()) return false;
  *out = std::move(done_.front());
  done_.pop_front();
  return true;
}

void FrameParser::Step(uint8_t b, std::deque<uint8_t>& input) {
  switch (state_) {
    case State::kWaitSync0:
      if (b == kSync0) {
        raw_.assign(1, b);
        state_ = State::kWaitSync1;
      }
      return;
    case State::kWaitSync1:
      if (b == kSync1) {
        raw_.push_back(b);
        state_ = State::kType;
      } else if (b == kSync0) {
        raw_.assign(1, b);  // stay: a new candidate start
      } else {
        state_ = State::kWaitSync0;
      }
      return;
    case State::kType:
      raw_.push_back(b);
      current_.type = b;
      state_ = State::kSeq;
      return;
    case State::kSeq:
      raw_.push_back(b);
      current_.seq = b;
      state_ = State::kLen;
      return;
    case State::kLen:
      raw_.push_back(b);
      len_ = b;
      current_.payload.clear();
      state_ = len_ ? State::kPayload : State::kCrc0;
      return;
    case State::kPayload:
      raw_.push_back(b);
      current_.payload.push_back(b);
      if (current_.payload.size() == len_) state_ = State::kCrc0;
      return;
    case State::kCrc0:
      raw_.push_back(b);
      crc_rx_ = b;
      state_ = State::kCrc1;
      return;
    case State::kCrc1: {
      raw_.push_back(b);
      crc_rx_ |= static_cast<uint16_t>(b) << 8;
      state_ = State::kWaitSync0;
      const uint16_t crc = Crc16Ccitt(raw_.data() + 2, raw_.size() - 4);
      if (crc == crc_rx_) {
        done_.push_back(current_);
        ++frames_;
      } else {
        ++crc_errors_;
        // Rescan everything after the rejected frame's first byte.
        input.insert(input.begin(), raw_.begin() + 1, raw_.end());
      }
      raw_.clear();
      return;
    }
  }
}

}  // namespace twip::sim
