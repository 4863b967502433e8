// What the lockstep loop of the harness calls at every 5 ms tick of the
// robot clock: a program that talks to the robot only through the HAL
// (firmware/hal.h), reading the sensor registers and the received UART bytes
// and writing PWM duties, status bits and UART bytes, as a robot's MCU
// program does. The thesis firmware (firmware/firmware.h) is one; the harness
// selects one by the scenario's "controller" field (sim/controllers.h, which
// also registers a user's own).
// MCU-style: no virtual destructor (no heap on the robot); the harness owns
// a controller through a std::shared_ptr of its own type.
#pragma once

namespace twip::firmware {

class Controller {
 public:
  // One tick: read the registers and UART bytes, write the duties (and
  // whatever else the program sends).
  virtual void Step() = 0;

 protected:
  ~Controller() = default;
};

}  // namespace twip::firmware
