#include "py_controllers.h"

#include <cmath>
#include <string>

namespace twip::python {
namespace nb = nanobind;

namespace {

int16_t Duty(nb::handle v, const char* which) {
  double d = 0;
  if (PyLong_Check(v.ptr()) || PyIndex_Check(v.ptr())) {
    d = static_cast<double>(nb::cast<long long>(nb::int_(v)));
  } else if (PyFloat_Check(v.ptr()) || nb::hasattr(v, "__float__")) {
    d = nb::cast<double>(nb::float_(v));
  } else {
    throw nb::type_error(("the controller returned a non-number " + std::string(which) +
                          ": return (duty_R, duty_L[, tx_bytes]) with duties in [-1000, 1000]")
                             .c_str());
  }
  if (!std::isfinite(d) || std::abs(d) > firmware::kPwmFull) {
    throw nb::value_error(("the controller returned " + std::string(which) + " = " + std::to_string(d) +
                           ": duties are in [-1000, 1000] (clip them)")
                              .c_str());
  }
  return static_cast<int16_t>(std::lround(d));
}

// Item i of a sequence.
nb::object Item(const nb::object& seq, size_t i) {
  PyObject* p = PySequence_GetItem(seq.ptr(), static_cast<Py_ssize_t>(i));
  if (!p) throw nb::python_error();
  return nb::steal(p);
}

}  // namespace

nb::dict RegistersDict(const firmware::ImuRegisters& imu, const firmware::EncoderCounters& enc) {
  nb::dict regs;
  regs["acc"] = nb::make_tuple(imu.acc[0], imu.acc[1], imu.acc[2]);
  regs["gyro"] = nb::make_tuple(imu.gyro[0], imu.gyro[1], imu.gyro[2]);
  regs["encoder_R"] = enc.right;
  regs["encoder_L"] = enc.left;
  return regs;
}

CallableController::CallableController(firmware::Hal* hal, const nb::object& f) : hal_(hal) {
  nb::gil_scoped_acquire gil;
  f_ = f;
}

CallableController::~CallableController() {
  nb::gil_scoped_acquire gil;
  f_.reset();
}

void CallableController::Step() {
  const firmware::ImuRegisters imu = hal_->ReadImu();
  const firmware::EncoderCounters enc = hal_->ReadEncoders();
  std::string rx;
  uint8_t buf[256];
  for (size_t n; (n = hal_->ReadUart(buf, sizeof buf)) > 0;) rx.append(reinterpret_cast<char*>(buf), n);
  int16_t duty_R = 0, duty_L = 0;
  std::string tx;
  {
    nb::gil_scoped_acquire gil;
    const nb::object out = f_(RegistersDict(imu, enc), nb::bytes(rx.data(), rx.size()));
    if (!nb::isinstance<nb::tuple>(out) && !nb::isinstance<nb::list>(out)) {
      throw nb::type_error("the controller must return (duty_R, duty_L) or (duty_R, duty_L, tx_bytes)");
    }
    const size_t n = nb::len(out);
    if (n != 2 && n != 3) {
      throw nb::type_error(("the controller returned " + std::to_string(n) +
                            " values: return (duty_R, duty_L) or (duty_R, duty_L, tx_bytes)")
                               .c_str());
    }
    duty_R = Duty(Item(out, 0), "duty_R");
    duty_L = Duty(Item(out, 1), "duty_L");
    const nb::object t = n == 3 ? Item(out, 2) : nb::none();
    if (!t.is_none()) {
      if (PyBytes_Check(t.ptr())) {
        tx.assign(PyBytes_AS_STRING(t.ptr()), static_cast<size_t>(PyBytes_GET_SIZE(t.ptr())));
      } else if (PyByteArray_Check(t.ptr())) {
        tx.assign(PyByteArray_AS_STRING(t.ptr()), static_cast<size_t>(PyByteArray_GET_SIZE(t.ptr())));
      } else {
        throw nb::type_error("the controller's tx_bytes must be bytes or bytearray (or None)");
      }
    }
  }
  hal_->WritePwm(duty_R, duty_L);
  if (!tx.empty()) hal_->WriteUart(reinterpret_cast<const uint8_t*>(tx.data()), tx.size());
}

void VoltageController::Set(double u_R, double u_L) {
  for (const auto& [name, u] : {std::pair{"u_R", u_R}, std::pair{"u_L", u_L}}) {
    if (!std::isfinite(u) || std::abs(u) > u_battery_) {
      throw nb::value_error((std::string("set_voltages: ") + name + " = " + std::to_string(u) +
                             " V is outside the battery's +-" + std::to_string(u_battery_) + " V")
                                .c_str());
    }
  }
  duty_R_ = static_cast<int16_t>(std::lround(u_R / u_battery_ * firmware::kPwmFull));
  duty_L_ = static_cast<int16_t>(std::lround(u_L / u_battery_ * firmware::kPwmFull));
}

}  // namespace twip::python
