#include "sim/sensor_run.h"

#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <vector>

#include <nlohmann/json.hpp>

#include "plugins/encoder_sensor.h"
#include "plugins/imu_sensor.h"
#include "sim/output_file.h"
#include "sim/pc_link.h"
#include "sim/scenario_json.h"
#include "firmware/protocol.h"
#include "sim/tracker.h"
#include "sim/twin.h"

namespace twip::sim {
namespace {

int RequireSensor(const mjModel* m, const char* name, const std::string& label) {
  const int s = mj_name2id(m, mjOBJ_SENSOR, name);
  if (s < 0) {
    throw LoadError(label + ": `twip sensors` needs a sensor named '" + name +
                    "' (mjcf/twip.xml has accelerometer, gyro, encoder_R, encoder_L)");
  }
  return s;
}

std::ofstream Open(const std::filesystem::path& p, bool binary = false) {
  std::ofstream out = binary ? std::ofstream(p, std::ios::binary) : OpenOutput(p);
  if (!out) throw OutputError("cannot write " + p.string());
  out << std::setprecision(10);
  return out;
}

Pose PoseOf(const mjData* d, const TwipLayout& L) {
  return {d->time, d->qpos[L.x], d->qpos[L.y], d->qpos[L.z], d->qpos[L.theta], d->qpos[L.alpha]};
}

nlohmann::json ChipJson(const mjModel* m, const mjData* d, int s) {
  const plugins::InertialChip* chip = plugins::FindInertialChip(m, d, s);
  const mjtNum* st = d->plugin_state + m->plugin_stateadr[m->sensor_plugin[s]];
  const plugins::ChipErrors e = chip->Errors(st);
  return {{"seed", chip->Seed(st)},
          {"M", std::vector<double>(e.M.begin(), e.M.end())},
          {"K_per_mps2", std::vector<double>(e.K.begin(), e.K.end())},
          {"phase_s", e.phase},
          {"bandwidth_hz", chip->config().bandwidth},
          {"sample_rate_hz", chip->config().model.sample_rate},
          {"lsb_per_unit", chip->config().model.lsb_per_unit},
          {"register_range", {chip->config().model.reg_min, chip->config().model.reg_max}}};
}

}  // namespace

SensorRunSummary RunSensorScenario(const Scenario& sc, const std::string& dir) {
  namespace fs = std::filesystem;
  fs::create_directories(dir);
  Twin twin(sc.model);
  mjModel* m = twin.model();
  mjData* d = twin.data();
  const TwipLayout& L = twin.layout();
  ResetToStart(sc, twin);
  plugins::ReseedSensors(m, d, sc.sensor_seed);
  const int acc = RequireSensor(m, "accelerometer", sc.model);
  const int gyro = RequireSensor(m, "gyro", sc.model);
  const int enc_R = RequireSensor(m, "encoder_R", sc.model);
  const int enc_L = RequireSensor(m, "encoder_L", sc.model);
  auto out = [&](int s) { return d->sensordata + m->sensor_adr[s]; };

  std::ofstream sensors = Open(fs::path(dir) / "sensors.csv");
  std::ofstream packets = Open(fs::path(dir) / "packets.csv");
  std::ofstream serial_csv = Open(fs::path(dir) / "serial.csv");
  std::ofstream serial_bin = Open(fs::path(dir) / "serial.bin", true);
  sensors << "tick,t_tick,t,acc_x,acc_y,acc_z,gyro_x,gyro_y,gyro_z,enc_R,enc_L,"
             "f_x,f_y,f_z,w_x,w_y,w_z,phi_R,phi_L,x,y,theta,alpha,u_R,u_L\n";
  packets << "tick,t_tick,type,seq,index,x,y,theta,t_image,delay\n";
  serial_csv << "t,byte\n";

  Tracker tracker(sc.tracker);
  PcLink link(sc.link);
  firmware::FrameParser parser;
  std::vector<TrackerSample> images;
  std::vector<ByteArrival> bytes;
  SensorRunSummary sum;
  std::vector<double> delays;
  int64_t tick = 0;
  const double h = m->opt.timestep;

  // Reads at tick `k` (at the physics instant t): registers, UART bytes.
  auto read_tick = [&](double t, double t_tick, const VoltageSegment& u, const Pose& p) {
    const mjtNum* a = out(acc);
    const mjtNum* g = out(gyro);
    sensors << tick << ',' << t_tick << ',' << t;
    for (int i = 0; i < 3; ++i) sensors << ',' << a[plugins::ChipOutput::kRegisters + i];
    for (int i = 0; i < 3; ++i) sensors << ',' << g[plugins::ChipOutput::kRegisters + i];
    sensors << ',' << out(enc_R)[plugins::EncoderOutput::kRegister] << ','
            << out(enc_L)[plugins::EncoderOutput::kRegister];
    for (int i = 0; i < 3; ++i) sensors << ',' << a[plugins::ChipOutput::kTruth + i];
    for (int i = 0; i < 3; ++i) sensors << ',' << g[plugins::ChipOutput::kTruth + i];
    sensors << ',' << out(enc_R)[plugins::EncoderOutput::kTruth] << ','
            << out(enc_L)[plugins::EncoderOutput::kTruth] << ',' << p.x << ',' << p.y << ','
            << p.theta << ',' << p.alpha << ',' << u.u_R << ',' << u.u_L << '\n';
    bytes.clear();
    link.Receive(t_tick, &bytes);
    for (const ByteArrival& b : bytes) {
      serial_csv << b.t << ',' << static_cast<int>(b.byte) << '\n';
      serial_bin.put(static_cast<char>(b.byte));
      ++sum.bytes;
      parser.Feed(&b.byte, 1, [&](const firmware::Packet& f) {
        ++sum.packets_received;
        packets << tick << ',' << t_tick << ',' << static_cast<int>(f.type) << ','
                << static_cast<int>(f.seq);
        firmware::TrackerSample tp;
        if (tp.Decode(f)) {
          const double t_image = sc.tracker.sample_time * (static_cast<double>(tp.index) - sc.tracker.offset);
          packets << ',' << tp.index << ',' << tp.x << ',' << tp.y << ',' << tp.theta << ','
                  << t_image << ',' << t_tick - t_image << '\n';
          delays.push_back(t_tick - t_image);
        } else {
          packets << ",,,,,,\n";
        }
      });
    }
    ++sum.ticks;
    ++tick;
  };

  mj_forward(m, d);
  while (d->time < sc.duration - 0.5 * h) {
    const VoltageSegment u = sc.VoltagesAt(d->time);
    twin.SetVoltages(u.u_R, u.u_L);
    const Pose p0 = PoseOf(d, L);
    mj_step(m, d);  // sensordata now holds the registers at p0.t
    const Pose p1 = PoseOf(d, L);
    tracker.Collect(p0, p1, &images);
    for (size_t i = sum.images; i < images.size(); ++i) {
      const firmware::TrackerSample tp{images[i].index, static_cast<float>(images[i].x),
                                       static_cast<float>(images[i].y), static_cast<float>(images[i].theta)};
      link.Send(images[i].t + sc.tracker.latency, FrameOf(tp, static_cast<uint8_t>(i & 0xff)));
    }
    sum.images = images.size();
    // Ticks whose first physics instant at or after them is p0.t.
    while (sc.clock.TickTime(tick) <= p0.t + 1e-9) read_tick(p0.t, sc.clock.TickTime(tick), u, p0);
  }
  sum.crc_errors = parser.crc_errors();

  std::ofstream trk = Open(fs::path(dir) / "tracker.csv");
  trk << "index,t_image,x,y,theta,x_true,y_true,theta_true,t_write,lost,burst,position,t_arrival\n";
  for (size_t i = 0; i < images.size(); ++i) {
    const TrackerSample& s = images[i];
    const PacketFate& f = link.fates()[i];
    trk << s.index << ',' << s.t << ',' << s.x << ',' << s.y << ',' << s.theta << ',' << s.x_true
        << ',' << s.y_true << ',' << s.theta_true << ',' << f.t_write << ',' << (f.dropped ? 1 : 0)
        << ',' << f.burst << ',' << f.position << ',';
    if (!f.dropped && f.t_last_byte > 0) trk << f.t_last_byte;
    trk << '\n';
    if (f.dropped) ++sum.packets_lost;
  }
  CloseOutput(trk, fs::path(dir) / "tracker.csv");
  CloseOutput(sensors, fs::path(dir) / "sensors.csv");
  CloseOutput(packets, fs::path(dir) / "packets.csv");
  CloseOutput(serial_csv, fs::path(dir) / "serial.csv");
  CloseOutput(serial_bin, fs::path(dir) / "serial.bin");
  sum.delay = Summarize(delays);

  nlohmann::json j = ScenarioRunJson(sc, h);
  j["robot_clock"]["start_s"] = sc.clock.start;
  j.update(nlohmann::json{
      {"tracker", {{"sample_time_s", sc.tracker.sample_time}, {"offset", sc.tracker.offset},
                   {"noise_xy_m", sc.tracker.noise_xy}, {"noise_theta_rad", sc.tracker.noise_theta},
                   {"latency_s", sc.tracker.latency}}},
      {"sensors", {{"accelerometer", ChipJson(m, d, acc)}, {"gyro", ChipJson(m, d, gyro)}}},
      {"counts", {{"ticks", sum.ticks}, {"images", sum.images}, {"packets_lost", sum.packets_lost},
                  {"packets_received", sum.packets_received}, {"crc_errors", sum.crc_errors},
                  {"bytes", sum.bytes}}},
      {"delay_s", {{"n", sum.delay.n}, {"mean", sum.delay.mean}, {"max", sum.delay.max},
                   {"min", sum.delay.min}, {"p95", sum.delay.p95}}},
  });
  for (const auto& [name, s] : {std::pair{"encoder_R", enc_R}, std::pair{"encoder_L", enc_L}}) {
    const mjtNum* st = d->plugin_state + m->plugin_stateadr[m->sensor_plugin[s]];
    const plugins::Encoder* e = plugins::FindEncoder(m, d, s);
    j["sensors"][name] = {{"seed", static_cast<uint64_t>(st[0])}, {"radius_error", st[1]},
                          {"counts_per_rad", e->CountsPerRad(st)}, {"bits", e->config().bits}};
  }
  WriteFileAtomically(fs::path(dir) / "summary.json", j.dump(2) + "\n");
  return sum;
}

}  // namespace twip::sim
