// libFuzzer harness: arbitrary bytes on the robot's UART, through the frame
// parser, the payload decoders and whole firmware steps (packet handling,
// modes, estimation) as the UART brings them. Clean: no crash, no sanitizer
// report, PWM duties within full scale (docs/reliability.md).
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "firmware/firmware.h"
#include "firmware/protocol.h"

namespace {

using namespace twip::firmware;

class FuzzHal : public Hal {
 public:
  const uint8_t* data = nullptr;
  size_t size = 0, pos = 0;
  ImuRegisters ReadImu() override {
    ImuRegisters r;
    r.acc[0] = 256;  // upright, 1 g
    return r;
  }
  EncoderCounters ReadEncoders() override { return {}; }
  size_t ReadUart(uint8_t* buf, size_t max) override {
    // A tick takes what 5 ms at 115200 baud bring (58 bytes) or less.
    size_t n = size - pos < 58 ? size - pos : 58;
    if (n > max) n = max;
    memcpy(buf, data + pos, n);
    pos += n;
    return n;
  }
  size_t WriteUart(const uint8_t*, size_t n) override { return n; }
  void WritePwm(int16_t r, int16_t l) override {
    if (r < -kPwmFull || r > kPwmFull || l < -kPwmFull || l > kPwmFull) __builtin_trap();
  }
  void WriteStatus(uint8_t) override {}
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FrameParser parser;
  Packet pkt;
  for (size_t i = 0; i < size; ++i) {
    parser.Push(data[i]);
    while (parser.Pop(&pkt)) {
      if (pkt.len > kMaxPayload) __builtin_trap();
      TrackerSample t;
      Setpoint s;
      TrajectoryPoint p;
      ModeCommand c;
      Telemetry m;
      (void)t.Decode(pkt);
      (void)s.Decode(pkt);
      (void)p.Decode(pkt);
      (void)c.Decode(pkt);
      (void)m.Decode(pkt);
    }
  }
  static FuzzHal hal;
  static Firmware fw;
  hal.data = data;
  hal.size = size;
  hal.pos = 0;
  fw.Init(&hal, FirmwareParams{}, Boot::kBalance);
  while (hal.pos < hal.size) fw.Step();
  fw.Step();
  return 0;
}
