#include "plugins/imu_sensor.h"

#include <cmath>
#include <cstring>
#include <string>

#include "plugins/plugin_config.h"
#include "plugins/seeded_random.h"
#include "plugins/sensor_util.h"

namespace twip::plugins {
namespace {

constexpr double kG = 9.81;             // [m/s^2] the thesis's g (c_S in 3.2.1)
constexpr double kDeg = M_PI / 180.0;   // [rad/deg]

constexpr char kAttrSeed[] = "seed";                // integer
constexpr char kAttrRate[] = "rate";                // [Hz] chip sample rate
constexpr char kAttrBandwidth[] = "bandwidth";      // [Hz] -3 dB of the low-pass
constexpr char kAttrNoise[] = "noise";              // density per axis (unit below)
constexpr char kAttrScale[] = "scale";              // 3 fixed scale errors [-]
constexpr char kAttrScaleBound[] = "scale_bound";   // [-]
constexpr char kAttrMisalign[] = "misalign";        // 3 fixed angles [deg]
constexpr char kAttrMisalignBound[] = "misalign_bound";  // [deg]
constexpr char kAttrPhase[] = "phase";              // [s] fixed sample phase
// accelerometer
constexpr char kAttrLsb[] = "lsb";                  // [g/LSB]
constexpr char kAttrRange[] = "range";              // [g] 2, 4, 8, 16
// gyro
constexpr char kAttrSensitivity[] = "sensitivity";  // [LSB/(deg/s)]
constexpr char kAttrKg[] = "kg";                    // 9 fixed g-sensitivities [(deg/s)/g]
constexpr char kAttrKgBound[] = "kg_bound";         // [(deg/s)/g]

const char* const kAccAttributes[] = {kAttrSeed,     kAttrRate,          kAttrBandwidth,
                                      kAttrNoise,    kAttrScale,         kAttrScaleBound,
                                      kAttrMisalign, kAttrMisalignBound, kAttrPhase,
                                      kAttrLsb,      kAttrRange};
const char* const kGyroAttributes[] = {kAttrSeed,     kAttrRate,          kAttrBandwidth,
                                       kAttrNoise,    kAttrScale,         kAttrScaleBound,
                                       kAttrMisalign, kAttrMisalignBound, kAttrPhase,
                                       kAttrSensitivity, kAttrKg,         kAttrKgBound};

// plugin_state layout
constexpr int kSeed = 0, kNext = 1, kTPrev = 2, kValid = 3, kSPrev = 4, kZ = 10, kReg = 13,
              kPhase = 16, kM = 17, kK = 26;
static_assert(kK + 9 == InertialChip::kStateSize);

const char* PluginName(ChipKind k) {
  return k == ChipKind::kAccelerometer ? kAccelerometerName : kGyroName;
}

ChipState LoadState(const mjtNum* s) {
  ChipState c;
  c.valid = s[kValid] != 0;
  c.next_index = s[kNext];
  c.t_prev = s[kTPrev];
  for (int i = 0; i < 6; ++i) c.s_prev[i] = s[kSPrev + i];
  for (int a = 0; a < 3; ++a) {
    c.z[a] = s[kZ + a];
    c.reg[a] = s[kReg + a];
  }
  return c;
}

void StoreState(const ChipState& c, mjtNum* s) {
  s[kValid] = c.valid ? 1 : 0;
  s[kNext] = c.next_index;
  s[kTPrev] = c.t_prev;
  for (int i = 0; i < 6; ++i) s[kSPrev + i] = c.s_prev[i];
  for (int a = 0; a < 3; ++a) {
    s[kZ + a] = c.z[a];
    s[kReg + a] = c.reg[a];
  }
}

}  // namespace

std::optional<InertialChipConfig> InertialChipConfig::FromModel(const mjModel* m, int instance,
                                                                ChipKind kind, std::string* error) {
  const int s = detail::SensorOf(m, instance);
  PluginConfig cfg(m, instance, PluginName(kind), detail::SensorLabel(m, s, instance));
  const bool acc = kind == ChipKind::kAccelerometer;
  InertialChipConfig c;
  c.kind = kind;
  c.stream = random::StreamId(std::string(PluginName(kind)) + ":" +
                              detail::SensorName(m, s, instance));
  c.seed = detail::Seed(cfg, kAttrSeed, 1);
  // Thesis 3.2.1/3.2.2: both chips sampled at 2 kHz; filters 400 Hz (ADXL345
  // BW_RATE) and 256 Hz (ITG-3050 DLPF_CFG).
  c.model.sample_rate = cfg.Number(kAttrRate, 2000.0, 0, 1e6, "Hz", true);
  c.bandwidth = cfg.Number(kAttrBandwidth, acc ? 400.0 : 256.0, 0, 1e6, "Hz", true);
  if (c.bandwidth >= 0.5 * c.model.sample_rate) {
    cfg.Fail("attribute 'bandwidth' must be below half the sample rate 'rate'");
  } else {
    c.model.filter = LowPass1::Design(c.bandwidth, c.model.sample_rate);
  }
  if (acc) {
    // Full resolution 3.9 mg/LSB (thesis 3.2.1); ADXL345 full-resolution mode has
    // 10 bits at +-2 g up to 13 bits at +-16 g.
    const double lsb = cfg.Number(kAttrLsb, 3.9e-3, 0, 1, "g/LSB", true);
    c.model.lsb_per_unit = 1.0 / (lsb * kG);
    const std::string range = cfg.Word(kAttrRange, "16", {"2", "4", "8", "16"});
    const int bits = 10 + static_cast<int>(std::lround(std::log2(std::stod(range) / 2.0)));
    c.model.reg_min = -(1 << (bits - 1));
    c.model.reg_max = (1 << (bits - 1)) - 1;
  } else {
    // 16.4 LSB per deg/s (+-2000 deg/s), int16 registers (thesis 3.2.2).
    const double sens = cfg.Number(kAttrSensitivity, 16.4, 0, 1e6, "LSB/(deg/s)", true);
    c.model.lsb_per_unit = sens / kDeg;
    c.model.reg_min = -32768;
    c.model.reg_max = 32767;
  }
  // Noise density, one-sided. ADXL345: 290 ug/sqrt(Hz) (x, y) and 430 (z)
  // (datasheet Rev. E, noise performance, Fig. 52). ITG-3050: 0.01 (deg/s)/sqrt(Hz)
  // (product specification Rev. 1.3, rate noise spectral density).
  const double noise_unit = acc ? 1e-6 * kG : kDeg;
  const auto noise = detail::Numbers(cfg, kAttrNoise, 3, 0, 1e6, acc ? "ug/sqrt(Hz)" : "(deg/s)/sqrt(Hz)");
  const Vec3 density = noise ? Vec3{(*noise)[0], (*noise)[1], (*noise)[2]}
                             : (acc ? Vec3{290, 290, 430} : Vec3{0.01, 0.01, 0.01});
  for (int a = 0; a < 3; ++a) {
    c.noise_density[a] = density[a] * noise_unit;
    // White noise of one-sided density rho sampled at f_s: variance rho^2 f_s / 2.
    c.model.noise_sigma[a] = c.noise_density[a] * std::sqrt(0.5 * c.model.sample_rate);
  }
  // Error bounds: nonlinearity +-0.5 % (ADXL345) / +-0.2 % (ITG-3050) as scale
  // errors, +-1 deg PCB misalignment (thesis 3.2.1, 3.2.2).
  c.scale_bound = cfg.Number(kAttrScaleBound, acc ? 0.005 : 0.002, 0, 0.5, "(fraction)");
  c.misalign_bound = cfg.Number(kAttrMisalignBound, 1.0, 0, 45, "deg") * kDeg;
  if (auto v = detail::Numbers(cfg, kAttrScale, 3, -0.5, 0.5, "(fraction)")) {
    c.scale = Vec3{(*v)[0], (*v)[1], (*v)[2]};
  }
  if (auto v = detail::Numbers(cfg, kAttrMisalign, 3, -45, 45, "deg")) {
    c.misalign = Vec3{(*v)[0] * kDeg, (*v)[1] * kDeg, (*v)[2] * kDeg};
  }
  const double period = 1.0 / c.model.sample_rate;
  const double phase = cfg.Number(kAttrPhase, -1.0, -1.0, 1.0, "s");
  if (phase >= period) cfg.Fail("attribute 'phase' must lie in [0, 1/rate)");
  if (phase >= 0) c.phase = phase;
  if (!acc) {
    // Linear-acceleration sensitivity +-0.1 (deg/s)/g (thesis 3.2.2, (3.114)).
    const double kg_unit = kDeg / kG;
    c.k_g_bound = cfg.Number(kAttrKgBound, 0.1, 0, 100, "(deg/s)/g") * kg_unit;
    if (auto v = detail::Numbers(cfg, kAttrKg, 9, -100, 100, "(deg/s)/g")) {
      Mat3 k;
      for (int i = 0; i < 9; ++i) k[i] = (*v)[i] * kg_unit;
      c.k_g = k;
    }
  }
  if (s < 0) {
    cfg.Fail(std::string("the plugin instance is not used by any <sensor><plugin .../>; attach it "
                         "with <plugin plugin=\"") + PluginName(kind) +
             "\" objtype=\"site\" objname=\"imu\">");
  } else if (m->sensor_objtype[s] != mjOBJ_SITE || m->sensor_objid[s] < 0) {
    cfg.Fail("the sensor must sit on a site (the chip's position and axes): "
             "objtype=\"site\" objname=\"...\"");
  }
  if (!cfg.ok()) {
    if (error) *error = cfg.error();
    return std::nullopt;
  }
  return c;
}

InertialChip* InertialChip::Create(const mjModel* m, int instance, ChipKind kind) {
  std::string error;
  auto config = InertialChipConfig::FromModel(m, instance, kind, &error);
  if (!config) {
    mju_warning("%s", error.c_str());
    return nullptr;
  }
  const int s = detail::SensorOf(m, instance);
  return new InertialChip(std::move(*config), s, m->sensor_objid[s]);
}

ChipErrors InertialChip::DrawErrors(uint64_t seed) const {
  // Always draw every error in the same order, so that fixing one attribute does
  // not change the others.
  random::Generator g(seed, config_.stream);
  Vec3 scale, angles;
  for (double& e : scale) e = g.Uniform(-config_.scale_bound, config_.scale_bound);
  for (double& a : angles) a = g.Uniform(-config_.misalign_bound, config_.misalign_bound);
  ChipErrors e;
  for (double& k : e.K) k = g.Uniform(-config_.k_g_bound, config_.k_g_bound);
  e.phase = g.Uniform() / config_.model.sample_rate;
  if (config_.scale) scale = *config_.scale;
  if (config_.misalign) angles = *config_.misalign;
  if (config_.k_g) e.K = *config_.k_g;
  if (config_.kind == ChipKind::kAccelerometer) e.K = Mat3{};
  if (config_.phase) e.phase = *config_.phase;
  e.M = MeasurementMatrix(scale, angles);
  return e;
}

void InertialChip::Reset(mjtNum* state, uint64_t seed) const {
  for (int i = 0; i < kStateSize; ++i) state[i] = 0;
  state[kSeed] = static_cast<mjtNum>(seed);
  const ChipErrors e = DrawErrors(seed);
  state[kPhase] = e.phase;
  for (int i = 0; i < 9; ++i) {
    state[kM + i] = e.M[i];
    state[kK + i] = e.K[i];
  }
}

ChipErrors InertialChip::Errors(const mjtNum* state) const {
  ChipErrors e;
  e.phase = state[kPhase];
  for (int i = 0; i < 9; ++i) {
    e.M[i] = state[kM + i];
    e.K[i] = state[kK + i];
  }
  return e;
}

ChipState InertialChip::State(const mjtNum* state) { return LoadState(state); }

std::array<double, 6> InertialChip::Signal(const mjModel* m, mjData* d) const {
  // cacc (with the gravity offset) needs the post-constraint RNE.
  if (!d->flg_rnepost) mj_rnePostConstraint(m, d);
  mjtNum acc[6], vel[6];
  // Site frame = chip frame: [angular; linear], the linear acceleration with
  // MuJoCo's -g offset and the Coriolis term, i.e. the specific force (3.106).
  mj_objectAcceleration(m, d, mjOBJ_SITE, site_, acc, 1);
  std::array<double, 6> s{};
  if (config_.kind == ChipKind::kAccelerometer) {
    for (int a = 0; a < 3; ++a) s[a] = acc[3 + a];
  } else {
    mj_objectVelocity(m, d, mjOBJ_SITE, site_, vel, 1);  // (3.111) in the chip frame
    for (int a = 0; a < 3; ++a) {
      s[a] = vel[a];
      s[3 + a] = acc[3 + a];  // for K_G (3.113)/(3.114)
    }
  }
  return s;
}

void InertialChip::Compute(const mjModel* m, mjData* d) const {
  const int instance = m->sensor_plugin[sensor_id_];
  const mjtNum* state = d->plugin_state + m->plugin_stateadr[instance];
  const std::array<double, 6> s = Signal(m, d);
  ChipState c = LoadState(state);  // a copy: compute does not commit
  AdvanceChip(config_.model, Errors(state), Seed(state), config_.stream, d->time, s, c);
  last_.valid = true;
  last_.t = d->time;
  last_.s = s;
  std::memcpy(last_.state.data(), state, sizeof(last_.state));
  last_.result = c;
  mjtNum* out = d->sensordata + m->sensor_adr[sensor_id_];
  for (int a = 0; a < 3; ++a) {
    out[ChipOutput::kRegisters + a] = c.reg[a];
    out[ChipOutput::kTruth + a] = s[a];
    if (config_.kind == ChipKind::kGyroscope) out[ChipOutput::kForce + a] = s[3 + a];
  }
}

void InertialChip::Advance(const mjModel* m, mjData* d, int instance) const {
  // Sensors disabled (<flag sensor="disable"/>, e.g. for pure-physics batch
  // runs): compute() did not run, there is no signal to sample.
  if (m->opt.disableflags & mjDSBL_SENSOR) return;
  mjtNum* state = d->plugin_state + m->plugin_stateadr[instance];
  const mjtNum* out = d->sensordata + m->sensor_adr[sensor_id_];
  // The signal of the step's mj_forward, which compute() left in sensordata;
  // mj_advance has already moved time on by one step.
  std::array<double, 6> s{};
  for (int a = 0; a < 3; ++a) {
    s[a] = out[ChipOutput::kTruth + a];
    if (config_.kind == ChipKind::kGyroscope) s[3 + a] = out[ChipOutput::kForce + a];
  }
  const double t = d->time - m->opt.timestep;
  // Bitwise comparison: the same bits in give the same samples out.
  if (last_.valid && std::memcmp(&last_.t, &t, sizeof(t)) == 0 &&
      std::memcmp(last_.s.data(), s.data(), sizeof(last_.s)) == 0 &&
      std::memcmp(last_.state.data(), state, sizeof(last_.state)) == 0) {
    StoreState(last_.result, state);
    return;
  }
  ChipState c = LoadState(state);
  AdvanceChip(config_.model, Errors(state), Seed(state), config_.stream, t, s, c);
  StoreState(c, state);
}

namespace {

template <ChipKind kKind>
void Register() {
  mjpPlugin plugin;
  mjp_defaultPlugin(&plugin);
  plugin.name = PluginName(kKind);
  plugin.capabilityflags |= mjPLUGIN_SENSOR;
  plugin.needstage = mjSTAGE_ACC;
  if (kKind == ChipKind::kAccelerometer) {
    plugin.nattribute = sizeof(kAccAttributes) / sizeof(kAccAttributes[0]);
    plugin.attributes = kAccAttributes;
  } else {
    plugin.nattribute = sizeof(kGyroAttributes) / sizeof(kGyroAttributes[0]);
    plugin.attributes = kGyroAttributes;
  }
  plugin.nstate = +[](const mjModel*, int) { return InertialChip::kStateSize; };
  plugin.nsensordata = +[](const mjModel*, int, int) { return ChipOutput::Size(kKind); };
  plugin.init = +[](const mjModel* m, mjData* d, int instance) {
    InertialChip* chip = InertialChip::Create(m, instance, kKind);
    if (!chip) return -1;
    d->plugin_data[instance] = reinterpret_cast<uintptr_t>(chip);
    chip->Reset(d->plugin_state + m->plugin_stateadr[instance], chip->config().seed);
    return 0;
  };
  plugin.destroy = +[](mjData* d, int instance) {
    delete reinterpret_cast<InertialChip*>(d->plugin_data[instance]);
    d->plugin_data[instance] = 0;
  };
  plugin.copy = +[](mjData* dest, const mjModel*, const mjData* src, int instance) {
    // The configuration is immutable; the state is copied by mj_copyData.
    if (dest->plugin_data[instance]) return;
    const auto* chip = reinterpret_cast<const InertialChip*>(src->plugin_data[instance]);
    dest->plugin_data[instance] = reinterpret_cast<uintptr_t>(new InertialChip(*chip));
  };
  plugin.reset = +[](const mjModel*, mjtNum* state, void* data, int) {
    // Back to the MJCF seed; a harness that overrides the seed sets it again
    // after a reset (ReseedSensors).
    if (const auto* chip = static_cast<const InertialChip*>(data)) {
      chip->Reset(state, chip->config().seed);
    }
  };
  plugin.compute = +[](const mjModel* m, mjData* d, int instance, int) {
    reinterpret_cast<const InertialChip*>(d->plugin_data[instance])->Compute(m, d);
  };
  plugin.advance = +[](const mjModel* m, mjData* d, int instance) {
    reinterpret_cast<const InertialChip*>(d->plugin_data[instance])->Advance(m, d, instance);
  };
  mjp_registerPlugin(&plugin);
}

}  // namespace

void InertialChip::RegisterPlugins() {
  if (!mjp_getPlugin(kAccelerometerName, nullptr)) Register<ChipKind::kAccelerometer>();
  if (!mjp_getPlugin(kGyroName, nullptr)) Register<ChipKind::kGyroscope>();
}

const InertialChip* FindInertialChip(const mjModel* m, const mjData* d, int sensor_id) {
  if (sensor_id < 0 || sensor_id >= m->nsensor || m->sensor_type[sensor_id] != mjSENS_PLUGIN) {
    return nullptr;
  }
  const int instance = m->sensor_plugin[sensor_id];
  const mjpPlugin* plugin = mjp_getPluginAtSlot(m->plugin[instance]);
  if (!plugin) return nullptr;
  const std::string name = plugin->name;
  if (name != kAccelerometerName && name != kGyroName) return nullptr;
  return reinterpret_cast<const InertialChip*>(d->plugin_data[instance]);
}

}  // namespace twip::plugins
