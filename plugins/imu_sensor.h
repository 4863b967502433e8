// twip.accelerometer (ADXL345) and twip.gyro (ITG-3050): MuJoCo sensor plugins
// that emulate the inertial chips on the robot's PCB as the MCU reads them:
// integer output registers after misalignment, scale error, g-sensitivity,
// white noise, 2 kHz sampling, the chip's low-pass filter, quantization and
// saturation. Equations, MJCF snippet and attribute table: plugins/README.md.
//
// State (plugin_state, so mj_copyData, resets and finite differences are
// correct): seed, sample phase and index, filter states, the last signal and
// registers, and the errors drawn from the seed. The C++ object holds only the
// immutable configuration.
//
// Sampling inside a physics step: compute() (stage ACC, time t) takes the chip
// samples in (t_prev, t] on a copy of the state, with the kinematic signal
// linearly interpolated between t_prev and t, and writes the registers;
// advance() (after the step) takes the same samples and commits them.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <mujoco/mujoco.h>

#include "plugins/sensor_chain.h"

namespace twip::plugins {

inline constexpr char kAccelerometerName[] = "twip.accelerometer";
inline constexpr char kGyroName[] = "twip.gyro";

enum class ChipKind { kAccelerometer, kGyroscope };

// Layout of one chip's sensordata.
struct ChipOutput {
  static constexpr int kRegisters = 0;  // 3 register values [LSB], chip axes
  static constexpr int kTruth = 3;      // 3: the measured quantity without errors
                                        //    (specific force [m/s^2] or rate [rad/s])
  static constexpr int kForce = 6;      // gyro only, 3: specific force at the chip [m/s^2]
  static int Size(ChipKind k) { return k == ChipKind::kAccelerometer ? 6 : 9; }
};

struct InertialChipConfig {
  ChipKind kind = ChipKind::kAccelerometer;
  ChipModel model;
  uint64_t seed = 1;
  uint64_t stream = 0;             // from the sensor's name
  std::optional<Vec3> scale;       // fixed scale errors [-]; drawn when absent
  double scale_bound = 0.005;      // [-] uniform bound of drawn scale errors
  std::optional<Vec3> misalign;    // fixed misalignment angles [rad]
  double misalign_bound = 0;       // [rad]
  std::optional<Mat3> k_g;         // fixed g-sensitivity [(rad/s)/(m/s^2)]
  double k_g_bound = 0;            // [(rad/s)/(m/s^2)]
  std::optional<double> phase;     // fixed sample phase [s]
  double bandwidth = 400;          // [Hz] -3 dB of the filter
  Vec3 noise_density{};            // [unit/sqrt(Hz)] one-sided, per axis

  static std::optional<InertialChipConfig> FromModel(const mjModel* m, int instance,
                                                     ChipKind kind, std::string* error);
};

class InertialChip {
 public:
  static constexpr int kStateSize = 35;

  static InertialChip* Create(const mjModel* m, int instance, ChipKind kind);

  const InertialChipConfig& config() const { return config_; }
  int sensor_id() const { return sensor_id_; }

  // The errors of the chip drawn from `seed` (fixed attributes win).
  ChipErrors DrawErrors(uint64_t seed) const;
  // Sets seed and errors and restarts the chip (next signal starts it).
  void Reset(mjtNum* state, uint64_t seed) const;
  ChipErrors Errors(const mjtNum* state) const;
  // The chip's sampling and filter state as kept in plugin_state.
  static ChipState State(const mjtNum* state);
  uint64_t Seed(const mjtNum* state) const { return static_cast<uint64_t>(state[0]); }

  void Compute(const mjModel* m, mjData* d) const;
  void Advance(const mjModel* m, mjData* d, int instance) const;

  static void RegisterPlugins();

 private:
  InertialChip(InertialChipConfig c, int sensor_id, int site)
      : config_(std::move(c)), sensor_id_(sensor_id), site_(site) {}
  // (p, f) at the current kinematics of d.
  std::array<double, 6> Signal(const mjModel* m, mjData* d) const;

  InertialChipConfig config_;
  int sensor_id_;
  int site_;
  // The samples of the last Compute: its inputs (time, signal, the whole
  // plugin state) and the chip state it reached. Advance commits the same
  // step (same inputs, hence the same result) and takes it from here
  // instead of drawing the samples again. A cache, not state: a miss (other
  // inputs, a copied mjData) only costs the recomputation.
  struct LastCompute {
    bool valid = false;
    double t = 0;
    std::array<double, 6> s{};
    std::array<mjtNum, kStateSize> state{};
    ChipState result;
  };
  mutable LastCompute last_;
};

// The chip behind sensor `sensor_id` (null if it is not a twip.accelerometer
// or twip.gyro), for tools and tests.
const InertialChip* FindInertialChip(const mjModel* m, const mjData* d, int sensor_id);

}  // namespace twip::plugins
