// libFuzzer harness: the MJCF configuration of the twip plugins
// (plugins/README.md), parsed when a model is compiled and its data made.
// Each input line "INSTANCE KEY=VALUE" sets one <config> of a small rig
// (two wheels on hinges, a body with a site) that carries every plugin once:
// INSTANCE is motor (twip.dcmotor on wheel_R), friction (twip.friction),
// accelerometer, gyro (twip.accelerometer, twip.gyro on the site) or encoder
// (twip.encoder on wheel_R); other lines are skipped. The rig goes through the
// twin's loader (sim::LoadMjcfString) and, when it loads, steps with the motor
// driven. Clean: a model, or sim::LoadError. Anything else (another
// exception, a sanitizer report, a non-finite state after steps of a model
// that loaded) aborts: a finding.
#include <mujoco/mujoco.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <map>
#include <sstream>
#include <string>

#include "sim/load.h"

namespace {

using Config = std::map<std::string, std::string>;

// The value as an XML attribute between double quotes.
std::string Escape(const std::string& v) {
  std::string out;
  for (const char c : v) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        if (static_cast<unsigned char>(c) >= 0x20 && c != 0x7f) out += c;
    }
  }
  return out;
}

std::string Configs(const Config& c) {
  std::string xml;
  for (const auto& [k, v] : c)
    xml += "<config key=\"" + Escape(k) + "\" value=\"" + Escape(v) + "\"/>";
  return xml;
}

std::string Rig(std::map<std::string, Config>& c) {
  return "<mujoco><option timestep=\"0.001\"/><size memory=\"64K\"/><extension>"
         "<plugin plugin=\"twip.dcmotor\"/><plugin plugin=\"twip.accelerometer\"/>"
         "<plugin plugin=\"twip.gyro\"/><plugin plugin=\"twip.encoder\"/>"
         "<plugin plugin=\"twip.friction\"><instance name=\"friction\">" +
         Configs(c["friction"]) +
         "</instance></plugin></extension><worldbody>"
         "<body name=\"body\"><joint name=\"alpha\" type=\"hinge\" axis=\"0 1 0\"/>"
         "<inertial pos=\"0 0 0.05\" mass=\"0.3\" diaginertia=\"1e-3 1e-3 1e-3\"/>"
         "<site name=\"imu\" pos=\"0 0 0.05\"/>"
         "<body name=\"wheel_R\" pos=\"0 -0.05 0\"><joint name=\"wheel_R\" type=\"hinge\" axis=\"0 "
         "1 0\"/>"
         "<inertial pos=\"0 0 0\" mass=\"0.02\" diaginertia=\"1e-5 1e-5 1e-5\"/></body>"
         "<body name=\"wheel_L\" pos=\"0 0.05 0\"><joint name=\"wheel_L\" type=\"hinge\" axis=\"0 "
         "1 0\"/>"
         "<inertial pos=\"0 0 0\" mass=\"0.02\" diaginertia=\"1e-5 1e-5 1e-5\"/></body>"
         "</body></worldbody><actuator>"
         "<plugin name=\"motor\" joint=\"wheel_R\" plugin=\"twip.dcmotor\" actdim=\"1\" "
         "ctrlrange=\"-7.4 7.4\">" +
         Configs(c["motor"]) +
         "</plugin></actuator><sensor>"
         "<plugin name=\"accelerometer\" plugin=\"twip.accelerometer\" objtype=\"site\" "
         "objname=\"imu\">" +
         Configs(c["accelerometer"]) +
         "</plugin><plugin name=\"gyro\" plugin=\"twip.gyro\" objtype=\"site\" objname=\"imu\">" +
         Configs(c["gyro"]) +
         "</plugin><plugin name=\"encoder\" plugin=\"twip.encoder\" objtype=\"joint\" "
         "objname=\"wheel_R\">" +
         Configs(c["encoder"]) + "</plugin></sensor></mujoco>";
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::map<std::string, Config> config;
  for (const char* i : {"motor", "friction", "accelerometer", "gyro", "encoder"}) config[i];
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  std::string line;
  while (std::getline(in, line)) {
    const size_t space = line.find(' '),
                 eq = line.find('=', space == std::string::npos ? 0 : space);
    if (space == std::string::npos || eq == std::string::npos) continue;
    auto it = config.find(line.substr(0, space));
    if (it == config.end()) continue;
    it->second[line.substr(space + 1, eq - space - 1)] = line.substr(eq + 1);
  }
  const std::string xml = Rig(config);
  twip::sim::Loaded l;
  try {
    l = twip::sim::LoadMjcfString(xml, "fuzz.xml");
  } catch (const twip::sim::LoadError&) {
    return 0;
  }
  const mjModel* m = l.model.get();
  mjData* d = l.data.get();
  d->ctrl[0] = 7.4;
  for (int k = 0; k < 20; ++k) mj_step(m, d);
  for (int i = 0; i < m->nq; ++i) {
    if (!std::isfinite(d->qpos[i])) std::abort();
  }
  for (int i = 0; i < m->nsensordata; ++i) {
    if (!std::isfinite(d->sensordata[i])) std::abort();
  }
  return 0;
}
