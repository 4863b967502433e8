// The one wire format (firmware/protocol.h): the CRC against its check value,
// every packet type and every field through encode -> frame -> parse ->
// decode bit for bit, the documented byte layout, corrupted frames rejected,
// resynchronization, and the streaming parser against a scan of the whole
// stream written from the rules of docs/protocol.md.
#include "firmware/protocol.h"

#include <algorithm>
#include <cstring>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace twip::firmware {
namespace {

struct Parsed {
  uint8_t type, seq;
  std::vector<uint8_t> payload;
  bool operator==(const Parsed&) const = default;
};

std::vector<uint8_t> Frame(uint8_t type, uint8_t seq, const std::vector<uint8_t>& payload) {
  uint8_t buf[kMaxFrame];
  const size_t n = EncodeFrame(type, seq, payload.data(), payload.size(), buf, sizeof(buf));
  EXPECT_EQ(n, payload.size() + kFrameOverhead);
  return {buf, buf + n};
}

template <class P>
std::vector<uint8_t> FrameOf(const P& p, uint8_t seq) {
  uint8_t buf[kMaxFrame];
  const size_t n = EncodePacket(p, seq, buf, sizeof(buf));
  EXPECT_EQ(n, P::kSize + kFrameOverhead);
  return {buf, buf + n};
}

std::vector<Parsed> ParseAll(FrameParser& p, const std::vector<uint8_t>& bytes) {
  std::vector<Parsed> out;
  p.Feed(bytes.data(), bytes.size(), [&](const Packet& pkt) {
    out.push_back({pkt.type, pkt.seq, {pkt.payload, pkt.payload + pkt.len}});
  });
  return out;
}

// The rules of docs/protocol.md applied to a whole stream at once: from the
// front, a frame is sync 0, sync 1, type, seq, len, len bytes and a CRC that
// matches; a good frame is taken and the scan goes on after it; otherwise
// the scan goes on at the next byte. A frame not complete at the end of the
// stream ends the scan (a receiver waits for its bytes).
struct Scan {
  std::vector<Parsed> frames;
  size_t crc_errors = 0;
};
Scan ScanStream(const std::vector<uint8_t>& s) {
  Scan out;
  size_t i = 0;
  while (i < s.size()) {
    if (s[i] != 0xA5 || (i + 1 < s.size() && s[i + 1] != 0x5A)) {
      ++i;
      continue;
    }
    if (i + 5 > s.size()) break;
    const size_t len = s[i + 4];
    if (i + len + 7 > s.size()) break;
    const uint16_t crc = Crc16Ccitt(s.data() + i + 2, len + 3);
    if (s[i + 5 + len] != (crc & 0xFF) || s[i + 6 + len] != (crc >> 8)) {
      ++out.crc_errors;
      ++i;
      continue;
    }
    out.frames.push_back({s[i + 2], s[i + 3], {s.begin() + i + 5, s.begin() + i + 5 + len}});
    i += len + 7;
  }
  return out;
}

TEST(Protocol, CrcIsCcittFalseWithItsCheckValue) {
  const char* s = "123456789";
  EXPECT_EQ(Crc16Ccitt(reinterpret_cast<const uint8_t*>(s), 9), 0x29B1);
  EXPECT_EQ(Crc16Ccitt(nullptr, 0), 0xFFFF);  // the initial value, no final XOR
  // Split anywhere, the running CRC is the same.
  for (size_t k = 0; k <= 9; ++k) {
    const auto* b = reinterpret_cast<const uint8_t*>(s);
    EXPECT_EQ(Crc16Ccitt(b + k, 9 - k, Crc16Ccitt(b, k)), 0x29B1) << k;
  }
}

TEST(Protocol, FrameLayoutAndLimits) {
  const std::vector<uint8_t> f = Frame(0x42, 7, {1, 2, 3});
  ASSERT_EQ(f.size(), 10u);
  EXPECT_EQ(f[0], 0xA5);
  EXPECT_EQ(f[1], 0x5A);
  EXPECT_EQ(f[2], 0x42);
  EXPECT_EQ(f[3], 7);
  EXPECT_EQ(f[4], 3);
  const uint16_t crc = Crc16Ccitt(f.data() + 2, 6);
  EXPECT_EQ(f[8], crc & 0xFF);  // little-endian
  EXPECT_EQ(f[9], crc >> 8);
  uint8_t small[10];
  EXPECT_EQ(EncodeFrame(1, 0, nullptr, 4, small, sizeof(small)), 0u);  // does not fit
  uint8_t big[kMaxFrame + 1];
  const uint8_t payload[kMaxPayload + 1] = {};
  EXPECT_EQ(EncodeFrame(1, 0, payload, kMaxPayload + 1, big, sizeof(big)), 0u);
  EXPECT_EQ(EncodeFrame(1, 0, payload, kMaxPayload, big, sizeof(big)), kMaxFrame);
  EXPECT_EQ(EncodePacket(Telemetry{}, 0, small, sizeof(small)), 0u);
}

// Every field of every payload, listed here independently of the module's
// own Fields(): filled with random bits (floats too: any NaN, infinity,
// -0, denormal), framed, parsed and decoded into a fresh struct, each field
// must come back bit for bit. The fields listed add up to the payload size,
// so a field the wire format forgot, or one this list forgot, fails.
#define TRACKER_FIELDS(X) X(index) X(x) X(y) X(theta)
#define TRAJECTORY_FIELDS(X) \
  X(n) X(x) X(y) X(theta) X(alpha) X(v_alpha) X(v_d) X(v_theta) X(i_R) X(i_L) X(u_R) X(u_L)
#define SETPOINT_FIELDS(X) X(x) X(y) X(theta)
#define COMMAND_FIELDS(X) X(command)
#define TELEMETRY_FIELDS(X)                                                                     \
  X(tick) X(mode) X(flags) X(duty_R) X(duty_L) X(alpha) X(v_alpha) X(d) X(v_d) X(x) X(y)        \
  X(theta) X(v_theta) X(governor) X(falls) X(packets) X(crc_errors) X(rejected) X(seq_gaps)     \
  X(tracker_index) X(control_seq) X(control_duplicates)

template <class T>
void RandomBits(T* field, std::mt19937* rng) {
  uint8_t b[sizeof(T)];
  for (uint8_t& c : b) c = static_cast<uint8_t>((*rng)());
  std::memcpy(field, b, sizeof(T));
}

template <class T>
bool SameBits(const T& a, const T& b) {
  return std::memcmp(&a, &b, sizeof(T)) == 0;
}

#define FILL(f) RandomBits(&p.f, rng);
#define SIZE(f) n += sizeof(p->f);
#define CHECK(f) EXPECT_TRUE(SameBits(a.f, b.f)) << #f;
#define ROUND_TRIP_TEST(P, FIELDS)                                                 \
  void Fill(P& p, std::mt19937* rng) { FIELDS(FILL) }                              \
  size_t ListedSize(const P* p) {                                                  \
    size_t n = 0;                                                                  \
    FIELDS(SIZE)                                                                   \
    return n;                                                                      \
  }                                                                                \
  void ExpectSameBits(const P& a, const P& b) { FIELDS(CHECK) }
ROUND_TRIP_TEST(TrackerSample, TRACKER_FIELDS)
ROUND_TRIP_TEST(TrajectoryPoint, TRAJECTORY_FIELDS)
ROUND_TRIP_TEST(Setpoint, SETPOINT_FIELDS)
ROUND_TRIP_TEST(ModeCommand, COMMAND_FIELDS)
ROUND_TRIP_TEST(Telemetry, TELEMETRY_FIELDS)

template <class P>
void RoundTrip(uint8_t type, std::mt19937* rng) {
  EXPECT_EQ(P::kType, type);
  EXPECT_EQ(ListedSize(static_cast<const P*>(nullptr)), P::kSize);
  FrameParser parser;
  for (int trial = 0; trial < 500; ++trial) {
    P sent;
    Fill(sent, rng);
    const uint8_t seq = static_cast<uint8_t>(trial);
    const std::vector<Parsed> got = ParseAll(parser, FrameOf(sent, seq));
    ASSERT_EQ(got.size(), 1u) << "trial " << trial;
    Packet pkt;
    pkt.type = got[0].type;
    pkt.seq = got[0].seq;
    pkt.len = static_cast<uint8_t>(got[0].payload.size());
    std::copy(got[0].payload.begin(), got[0].payload.end(), pkt.payload);
    EXPECT_EQ(pkt.seq, seq);
    P back;  // zero-initialized: a field the format drops stays 0
    ASSERT_TRUE(back.Decode(pkt)) << "trial " << trial;
    ExpectSameBits(sent, back);
    if (::testing::Test::HasFailure()) return;
  }
  EXPECT_EQ(parser.crc_errors(), 0u);
}

TEST(Protocol, EveryPacketTypeAndEveryFieldRoundTripsBitForBit) {
  std::mt19937 rng(20261222);
  RoundTrip<TrackerSample>(0x01, &rng);
  RoundTrip<TrajectoryPoint>(0x02, &rng);
  RoundTrip<Setpoint>(0x03, &rng);
  RoundTrip<ModeCommand>(0x04, &rng);
  RoundTrip<Telemetry>(0x81, &rng);
}

// Decode takes only its own type with its own size, and leaves the struct
// as it was otherwise.
template <class P>
void RejectsOthers(uint8_t other_type, std::mt19937* rng) {
  P p;
  Fill(p, rng);
  const P before = p;
  Packet pkt;
  pkt.type = P::kType;
  for (size_t len : {P::kSize - 1, P::kSize + 1}) {
    pkt.len = static_cast<uint8_t>(len);
    EXPECT_FALSE(p.Decode(pkt)) << "length " << len;
  }
  pkt.len = static_cast<uint8_t>(P::kSize);
  pkt.type = other_type;
  EXPECT_FALSE(p.Decode(pkt));
  ExpectSameBits(p, before);
}

TEST(Protocol, DecodeRefusesAnotherTypeOrSize) {
  std::mt19937 rng(11);
  RejectsOthers<TrackerSample>(kPacketSetpoint, &rng);
  RejectsOthers<TrajectoryPoint>(kPacketTracker, &rng);
  RejectsOthers<Setpoint>(kPacketTrajectory, &rng);
  RejectsOthers<ModeCommand>(kPacketTelemetry, &rng);
  RejectsOthers<Telemetry>(kPacketCommand, &rng);
}

// The byte layout of docs/protocol.md's tables, read back here with explicit
// offsets: the one place outside the module that knows them, to pin the
// format a real robot and PC exchange.
uint32_t U32At(const uint8_t* p) {
  return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
}
uint16_t U16At(const uint8_t* p) { return static_cast<uint16_t>(p[0] | p[1] << 8); }
float F32At(const uint8_t* p) {
  const uint32_t u = U32At(p);
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}

TEST(Protocol, PayloadsHaveTheDocumentedByteLayout) {
  {
    TrackerSample t{0xDEADBEEF, 1.25f, -3.5f, 3.1f};
    uint8_t b[TrackerSample::kSize];
    t.Encode(b);
    EXPECT_EQ(U32At(b), 0xDEADBEEFu);
    EXPECT_EQ(b[0], 0xEF);  // little-endian
    EXPECT_EQ(F32At(b + 4), 1.25f);
    EXPECT_EQ(F32At(b + 8), -3.5f);
    EXPECT_EQ(F32At(b + 12), 3.1f);
  }
  {
    TrajectoryPoint t;
    t.n = 0x01020304;
    const float f[] = {0.5f, -1, 1.5f, -2, 2.5f, -3, 3.5f, -4, 4.5f, -5, 5.5f};
    float* g[] = {&t.x, &t.y, &t.theta, &t.alpha, &t.v_alpha, &t.v_d, &t.v_theta, &t.i_R, &t.i_L,
                  &t.u_R, &t.u_L};
    for (int i = 0; i < 11; ++i) *g[i] = f[i];
    uint8_t b[TrajectoryPoint::kSize];
    t.Encode(b);
    EXPECT_EQ(b[0], 0x04);
    EXPECT_EQ(b[3], 0x01);
    for (int i = 0; i < 11; ++i) EXPECT_EQ(F32At(b + 4 + 4 * i), f[i]) << "float " << i;
  }
  {
    Setpoint s{0.25f, -0.75f, 1.0f};
    uint8_t b[Setpoint::kSize];
    s.Encode(b);
    EXPECT_EQ(F32At(b), 0.25f);
    EXPECT_EQ(F32At(b + 4), -0.75f);
    EXPECT_EQ(F32At(b + 8), 1.0f);
    uint8_t c;
    ModeCommand{kCommandBalance}.Encode(&c);
    EXPECT_EQ(c, 1);
  }
  Telemetry t;
  t.tick = 0x11223344;
  t.mode = 4;
  t.flags = kTelemetryArmed | kTelemetryControlSeen;
  t.duty_R = -1000;
  t.duty_L = 999;
  const float f[] = {0.01f, -0.2f, 3.0f, -0.4f, 5.0f, -6.0f, 0.7f, -0.8f};
  t.alpha = f[0], t.v_alpha = f[1], t.d = f[2], t.v_d = f[3];
  t.x = f[4], t.y = f[5], t.theta = f[6], t.v_theta = f[7];
  t.governor = 3;
  t.falls = 2;
  t.packets = 0xABCD;
  t.crc_errors = 0x1234;
  t.rejected = 7;
  t.seq_gaps = 0xFFFF;
  t.tracker_index = 0xCAFEF00D;
  t.control_seq = 201;
  t.control_duplicates = 9;
  uint8_t b[Telemetry::kSize];
  t.Encode(b);
  EXPECT_EQ(U32At(b), 0x11223344u);
  EXPECT_EQ(b[4], 4);
  EXPECT_EQ(b[5], 0x11);
  EXPECT_EQ(static_cast<int16_t>(U16At(b + 6)), -1000);
  EXPECT_EQ(static_cast<int16_t>(U16At(b + 8)), 999);
  for (int i = 0; i < 8; ++i) EXPECT_EQ(F32At(b + 10 + 4 * i), f[i]) << "float " << i;
  EXPECT_EQ(b[42], 3);
  EXPECT_EQ(b[43], 2);
  EXPECT_EQ(U16At(b + 44), 0xABCD);
  EXPECT_EQ(U16At(b + 46), 0x1234);
  EXPECT_EQ(U16At(b + 48), 7);
  EXPECT_EQ(U16At(b + 50), 0xFFFF);
  EXPECT_EQ(U32At(b + 52), 0xCAFEF00Du);
  EXPECT_EQ(b[56], 201);
  EXPECT_EQ(b[57], 9);
}

// A CRC-16 detects every single-bit error and every burst of up to 16 bits
// in the bytes it covers. Each such damage of a telemetry frame is rejected
// and the good frame behind it is found. (Damage to the length byte makes
// the frame another length, and then the check holds by chance, 1 in 65536;
// for this frame no such damage passes, and the seeded test is the same on
// every run.)
TEST(Protocol, EveryBitFlipAndShortBurstIsRejected) {
  std::mt19937 rng(3);
  Telemetry t;
  Fill(t, &rng);
  const std::vector<uint8_t> frame = FrameOf(t, 5);
  const std::vector<uint8_t> next = FrameOf(Setpoint{1, 2, 3}, 6);
  auto check = [&](const std::vector<uint8_t>& bad, const char* what, size_t at) {
    std::vector<uint8_t> stream = bad;
    stream.insert(stream.end(), next.begin(), next.end());
    stream.insert(stream.end(), kMaxFrame, 0x00);  // so that any length the damage claims has ended
    FrameParser p;
    const std::vector<Parsed> got = ParseAll(p, stream);
    ASSERT_FALSE(got.empty()) << what << " at " << at;
    for (const Parsed& g : got) EXPECT_EQ(g.seq, 6) << what << " at " << at << ": a damaged frame passed";
    EXPECT_EQ(got.back(), (Parsed{kPacketSetpoint, 6, {next.begin() + 5, next.end() - 2}}));
  };
  // Bits 16.. (type, seq, len, payload, crc): the CRC covers all but the sync bytes.
  for (size_t bit = 16; bit < 8 * frame.size(); ++bit) {
    std::vector<uint8_t> bad = frame;
    bad[bit / 8] ^= static_cast<uint8_t>(1u << (bit % 8));
    check(bad, "bit", bit);
    if (::testing::Test::HasFailure()) return;
  }
  for (size_t start = 16; start + 16 <= 8 * frame.size(); start += 3) {
    std::vector<uint8_t> bad = frame;
    const uint32_t burst = (rng() | 1u | 0x8000u) & 0xFFFFu;  // first and last bit set: 16 bits long
    for (int k = 0; k < 16; ++k) {
      if (burst >> k & 1u) bad[(start + k) / 8] ^= static_cast<uint8_t>(1u << ((start + k) % 8));
    }
    check(bad, "burst", start);
    if (::testing::Test::HasFailure()) return;
  }
}

TEST(Protocol, CorruptionIsRejectedAndTheParserResynchronizes) {
  const TrackerSample tp{5, 0, 0, 0};
  const std::vector<uint8_t> good = FrameOf(tp, 1);
  std::vector<uint8_t> bad = FrameOf(tp, 2);
  bad[8] ^= 0x10;  // a flipped payload bit
  // A frame truncated after its length byte, then a good frame starting
  // inside the bytes the broken one claims.
  std::vector<uint8_t> stream = {0x00, 0xA5, 0x33, 0xA5};
  stream.insert(stream.end(), bad.begin(), bad.end());
  stream.insert(stream.end(), {0xA5, 0x5A, 0x01, 0x07, 0x40});
  stream.insert(stream.end(), good.begin(), good.end());
  // The truncated frame claims 0x40 payload bytes: the good frame inside is
  // found once that many have arrived and the checksum has failed.
  stream.insert(stream.end(), 0x40, 0x00);
  FrameParser p;
  const auto got = ParseAll(p, stream);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].seq, 1);
  TrackerSample back;
  Packet pkt;
  pkt.type = got[0].type;
  pkt.len = static_cast<uint8_t>(got[0].payload.size());
  std::copy(got[0].payload.begin(), got[0].payload.end(), pkt.payload);
  ASSERT_TRUE(back.Decode(pkt));
  EXPECT_EQ(back.index, 5u);
  const Scan want = ScanStream(stream);
  EXPECT_EQ(got, want.frames);
  EXPECT_EQ(p.crc_errors(), want.crc_errors);
  EXPECT_GE(p.crc_errors(), 2u);
}

// Random frames, bit flips, truncations and inserted bytes: the streaming
// parser gives the frames of the scan of the whole stream, in the same
// order, with the same checksum failures; and every intact frame with a
// maximal frame's worth of bytes after it (so that any frame claimed before
// it has ended) is found.
TEST(Protocol, StreamingParserMatchesTheScanOnRandomDamagedStreams) {
  std::mt19937 rng(20261213);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<uint8_t> stream;
    std::vector<std::pair<Parsed, size_t>> intact;  // frame, offset of its end
    for (int f = 0; f < 40; ++f) {
      std::vector<uint8_t> payload(rng() % 40);
      for (auto& b : payload) b = static_cast<uint8_t>(rng());
      std::vector<uint8_t> frame = Frame(static_cast<uint8_t>(rng()), static_cast<uint8_t>(f), payload);
      const unsigned what = rng() % 10;
      if (what == 0) frame[rng() % frame.size()] ^= static_cast<uint8_t>(1u << (rng() % 8));
      if (what == 1) frame.resize(rng() % frame.size());
      if (what == 2) frame.insert(frame.begin() + rng() % frame.size(), 0xA5);
      if (what == 3) stream.push_back(static_cast<uint8_t>(rng()));
      stream.insert(stream.end(), frame.begin(), frame.end());
      if (what > 2) intact.push_back({{frame[2], frame[3], payload}, stream.size()});
    }
    FrameParser p;
    const std::vector<Parsed> got = ParseAll(p, stream);
    const Scan want = ScanStream(stream);
    ASSERT_EQ(got, want.frames) << "trial " << trial;
    EXPECT_EQ(p.frames(), want.frames.size());
    EXPECT_EQ(p.crc_errors(), want.crc_errors);
    for (const auto& [f, end] : intact) {
      if (end + kMaxFrame > stream.size()) continue;
      EXPECT_NE(std::find(got.begin(), got.end(), f), got.end())
          << "trial " << trial << " seq " << int(f.seq);
    }
  }
}

TEST(Protocol, FramesWaitUntilPoppedAndAFullWindowDropsTheOldest) {
  std::vector<uint8_t> bytes;
  const int kFrames = 100;  // 8 bytes each: 800 bytes > the 512-byte window
  for (int i = 0; i < kFrames; ++i) {
    const auto f = FrameOf(ModeCommand{kCommandBalance}, static_cast<uint8_t>(i));
    bytes.insert(bytes.end(), f.begin(), f.end());
  }
  FrameParser p;
  for (size_t i = 0; i < 6 * 8; ++i) p.Push(bytes[i]);  // six frames, nobody pops yet
  Packet pkt;
  for (int i = 0; i < 6; ++i) {
    ASSERT_TRUE(p.Pop(&pkt));
    EXPECT_EQ(pkt.seq, i);
  }
  EXPECT_FALSE(p.Pop(&pkt));
  for (size_t i = 6 * 8; i < bytes.size(); ++i) p.Push(bytes[i]);
  std::vector<int> seqs;
  while (p.Pop(&pkt)) seqs.push_back(pkt.seq);
  const int kept = static_cast<int>(FrameParser::kRing / 8);
  ASSERT_EQ(static_cast<int>(seqs.size()), kept);
  EXPECT_EQ(seqs.front(), kFrames - kept);
  EXPECT_EQ(seqs.back(), kFrames - 1);
  EXPECT_EQ(p.overflows(), static_cast<uint32_t>(kFrames - 6 - kept));
  EXPECT_EQ(p.frames(), static_cast<uint32_t>(kFrames));
}

}  // namespace
}  // namespace twip::firmware
