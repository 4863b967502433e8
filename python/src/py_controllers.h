// The controllers a Python session puts into the loop (docs/python.md):
// a Python callable called at every tick with the registers and the UART
// bytes, and held terminal voltages for open-loop runs. Both talk to the
// robot only through the HAL (firmware/controller.h), as every controller.
#pragma once

#include <nanobind/nanobind.h>

#include <cstdint>

#include "firmware/controller.h"
#include "firmware/hal.h"

namespace twip::python {

// The registers as Python sees them: {"acc": (x, y, z), "gyro": (x, y, z),
// "encoder_R": n, "encoder_L": n}, raw. The GIL must be held.
nanobind::dict RegistersDict(const firmware::ImuRegisters& imu, const firmware::EncoderCounters& enc);

// f(registers, rx_bytes) -> (duty_R, duty_L) or (duty_R, duty_L, tx_bytes),
// registers as RegistersDict gives them. The GIL is held for the call
// only; an exception in f leaves Step as nanobind::python_error (the
// original exception), a bad return value as TypeError or ValueError.
class CallableController final : public firmware::Controller {
 public:
  // Both take the GIL for the reference to f: twip.run makes and frees the
  // controller in C++ with the GIL released.
  CallableController(firmware::Hal* hal, const nanobind::object& f);
  ~CallableController();
  void Step() override;

 private:
  firmware::Hal* hal_;
  nanobind::object f_;
};

// Writes the duties of terminal voltages set from Python at every tick,
// duty = round(u / u_battery * 1000) with the HAL's battery voltage: the
// voltage to the PWM's resolution of u_battery / 1000.
class VoltageController final : public firmware::Controller {
 public:
  VoltageController(firmware::Hal* hal, double u_battery) : hal_(hal), u_battery_(u_battery) {}
  // ValueError unless both are finite and within +-u_battery.
  void Set(double u_R, double u_L);
  void Step() override { hal_->WritePwm(duty_R_, duty_L_); }
  double u_battery() const { return u_battery_; }

 private:
  firmware::Hal* hal_;
  double u_battery_;
  int16_t duty_R_ = 0, duty_L_ = 0;
};

}  // namespace twip::python
