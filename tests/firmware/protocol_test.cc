// The firmware's packet parser against the twin's reference implementation
// (sim/serial_frame): round trips, corruption, resynchronization, and the
// same output as the reference on random damaged streams.
#include "firmware/protocol.h"

#include <algorithm>
#include <cstring>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "sim/serial_frame.h"

namespace twip::firmware {
namespace {

struct Parsed {
  uint8_t type, seq;
  std::vector<uint8_t> payload;
  bool operator==(const Parsed&) const = default;
};

std::vector<Parsed> ParseAll(FrameParser& p, const std::vector<uint8_t>& bytes) {
  std::vector<Parsed> out;
  Packet pkt;
  for (uint8_t b : bytes) {
    p.Push(b);
    while (p.Pop(&pkt)) out.push_back({pkt.type, pkt.seq, {pkt.payload, pkt.payload + pkt.len}});
  }
  return out;
}

std::vector<Parsed> ParseReference(sim::FrameParser& p, const std::vector<uint8_t>& bytes) {
  std::vector<Parsed> out;
  sim::Frame f;
  for (uint8_t b : bytes) {
    p.Push(b);
    while (p.Pop(&f)) out.push_back({f.type, f.seq, f.payload});
  }
  return out;
}

TEST(FirmwareProtocol, CrcCheckValue) {
  const char* s = "123456789";
  EXPECT_EQ(Crc16Ccitt(reinterpret_cast<const uint8_t*>(s), 9), 0x29B1);
}

TEST(FirmwareProtocol, EncoderGivesTheReferenceBytesAndRoundTrips) {
  std::mt19937 rng(7);
  for (int len : {0, 1, 16, 100, 255}) {
    std::vector<uint8_t> payload(len);
    for (auto& b : payload) b = static_cast<uint8_t>(rng());
    const std::vector<uint8_t> ref = sim::EncodeFrame(0x42, static_cast<uint8_t>(len), payload);
    uint8_t buf[kMaxFrame];
    const size_t n = EncodeFrame(0x42, static_cast<uint8_t>(len), payload.data(), payload.size(),
                                 buf, sizeof(buf));
    ASSERT_EQ(n, ref.size());
    EXPECT_EQ(std::vector<uint8_t>(buf, buf + n), ref);
    FrameParser p;
    const auto got = ParseAll(p, ref);
    ASSERT_EQ(got.size(), 1u);
    EXPECT_EQ(got[0], (Parsed{0x42, static_cast<uint8_t>(len), payload}));
  }
  uint8_t small[10];
  EXPECT_EQ(EncodeFrame(1, 0, nullptr, 4, small, sizeof(small)), 0u);  // does not fit
}

TEST(FirmwareProtocol, TrackerPayloadDecodesTheReferenceEncoding) {
  sim::TrackerPayload tp;
  tp.index = 0xDEADBEEF;
  tp.x = 1.25f;
  tp.y = -3.5f;
  tp.theta = 3.1f;
  FrameParser p;
  const auto bytes = sim::EncodeFrame(0x01, 9, tp.Encode());
  for (uint8_t b : bytes) p.Push(b);
  Packet pkt;
  ASSERT_TRUE(p.Pop(&pkt));
  TrackerSample s;
  ASSERT_TRUE(DecodeTracker(pkt, &s));
  EXPECT_EQ(s.index, tp.index);
  EXPECT_EQ(s.x, tp.x);
  EXPECT_EQ(s.y, tp.y);
  EXPECT_EQ(s.theta, tp.theta);
  pkt.len = 15;  // wrong length is rejected
  EXPECT_FALSE(DecodeTracker(pkt, &s));
}

// 0x02: index little-endian first, then the 11 floats in the documented
// order (docs/protocol.md), byte offsets checked against GetF32.
TEST(FirmwareProtocol, TrajectoryPointRoundTripsWithTheDocumentedLayout) {
  TrajectoryPoint t;
  t.n = 0x01020304;
  float* f[] = {&t.x, &t.y, &t.theta, &t.alpha, &t.v_alpha, &t.v_d, &t.v_theta, &t.i_R, &t.i_L,
                &t.u_R, &t.u_L};
  for (int i = 0; i < 11; ++i) *f[i] = 0.5f * static_cast<float>(i + 1) - 2.0f;
  uint8_t b[kTrajectoryPayload];
  ASSERT_EQ(EncodeTrajectory(t, b), kTrajectoryPayload);
  EXPECT_EQ(b[0], 0x04);
  EXPECT_EQ(b[3], 0x01);
  for (int i = 0; i < 11; ++i) EXPECT_EQ(GetF32(b + 4 + 4 * i), *f[i]) << "float " << i;
  FrameParser p;
  for (uint8_t c : sim::EncodeFrame(kPacketTrajectory, 3, std::vector<uint8_t>(b, b + sizeof(b))))
    p.Push(c);
  Packet pkt;
  ASSERT_TRUE(p.Pop(&pkt));
  TrajectoryPoint u;
  ASSERT_TRUE(DecodeTrajectory(pkt, &u));
  EXPECT_EQ(u.n, t.n);
  EXPECT_EQ(u.u_L, t.u_L);
  EXPECT_EQ(u.theta, t.theta);
  pkt.len = kTrajectoryPayload - 1;
  EXPECT_FALSE(DecodeTrajectory(pkt, &u));
}

TEST(FirmwareProtocol, CorruptionIsRejectedAndTheParserResynchronizes) {
  sim::TrackerPayload tp;
  tp.index = 5;
  std::vector<uint8_t> good = sim::EncodeFrame(0x01, 1, tp.Encode());
  std::vector<uint8_t> bad = sim::EncodeFrame(0x01, 2, tp.Encode());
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
  sim::FrameParser ref;
  const auto want = ParseReference(ref, stream);
  EXPECT_EQ(got, want);
  ASSERT_FALSE(got.empty());
  EXPECT_EQ(got.back().seq, 1);
  EXPECT_EQ(p.crc_errors(), ref.crc_errors());
  EXPECT_GE(p.crc_errors(), 2u);
}

// Random frames, bit flips, truncations and inserted bytes: the same frames
// as the reference parser, in the same order, and the same checksum
// failures; and every intact frame with a maximal frame's worth of bytes
// after it (so that any frame claimed before it has ended) is found.
TEST(FirmwareProtocol, MatchesTheReferenceParserOnRandomDamagedStreams) {
  std::mt19937 rng(20261213);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<uint8_t> stream;
    std::vector<std::pair<Parsed, size_t>> intact;  // frame, offset of its end
    for (int f = 0; f < 40; ++f) {
      std::vector<uint8_t> payload(rng() % 40);
      for (auto& b : payload) b = static_cast<uint8_t>(rng());
      std::vector<uint8_t> frame =
          sim::EncodeFrame(static_cast<uint8_t>(rng()), static_cast<uint8_t>(f), payload);
      const unsigned what = rng() % 10;
      if (what == 0) frame[rng() % frame.size()] ^= static_cast<uint8_t>(1u << (rng() % 8));
      if (what == 1) frame.resize(rng() % frame.size());
      if (what == 2) frame.insert(frame.begin() + rng() % frame.size(), 0xA5);
      if (what == 3) stream.push_back(static_cast<uint8_t>(rng()));
      stream.insert(stream.end(), frame.begin(), frame.end());
      if (what > 2) intact.push_back({{frame[2], frame[3], payload}, stream.size()});
    }
    FrameParser p;
    sim::FrameParser ref;
    const std::vector<Parsed> got = ParseAll(p, stream);
    ASSERT_EQ(got, ParseReference(ref, stream)) << "trial " << trial;
    EXPECT_EQ(p.frames(), ref.frames());
    EXPECT_EQ(p.crc_errors(), ref.crc_errors());
    for (const auto& [f, end] : intact) {
      if (end + kMaxFrame > stream.size()) continue;
      EXPECT_NE(std::find(got.begin(), got.end(), f), got.end())
          << "trial " << trial << " seq " << int(f.seq);
    }
  }
}

TEST(FirmwareProtocol, FramesWaitUntilPoppedAndAFullWindowDropsTheOldest) {
  std::vector<uint8_t> bytes;
  const int kFrames = 100;  // 8 bytes each: 800 bytes > the 512-byte window
  for (int i = 0; i < kFrames; ++i) {
    const auto f = sim::EncodeFrame(0x04, static_cast<uint8_t>(i), {1});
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
