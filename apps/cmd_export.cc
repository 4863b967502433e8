// twip export DIR --mcap: DIR/run.mcap of a closed-loop run from the files the
// run wrote (docs/mcap.md); `twip run --mcap` calls the same exporter. Here the
// folder is checked, the robot's primitives are sized from the run's model and
// the frames come from MuJoCo's kinematics at every trace row; the container
// and the messages are written by scripts/export_mcap.py (the `mcap` and
// `foxglove-sdk` packages in the .venv).
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "apps/commands.h"
#include "render/renderer.h"
#include "sim/mujoco_ptr.h"
#include "sim/output_file.h"
#include "sim/robot.h"
#include "sim/run_trace.h"
#include "sim/twin.h"

namespace twip::apps {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// What `twip run --out DIR` writes and the export reads.
constexpr const char* kRunFiles[] = {"trace.json", "trace.csv",     "tracker.csv",
                                     "run.csv",    "telemetry.csv", "summary.json"};

// The model the run simulated: the trace's model file with its variant.
sim::Twin RunTwin(const std::string& dir, const sim::TraceHeader& h) {
  if (!fs::exists(h.model)) {
    throw sim::RunLogError((fs::path(dir) / "trace.json").string() + ": field 'model' names " +
                           h.model + ", which does not exist");
  }
  return h.variant.empty() ? sim::Twin(h.model) : sim::Twin(sim::LoadRobotVariant(h.model, h.variant), h.model);
}

json Vec(const double* v, int n) { return json(std::vector<double>(v, v + n)); }

// The robot's primitives in its bodies' frames: the housing's box (the
// collision shell) and the wheels as cylinders of the contact sphere's radius
// and the visual tyre's width along the axle.
json Geometry(const mjModel* m, const sim::TwipLayout& L) {
  auto geom = [&](const char* name) {
    const int id = mj_name2id(m, mjOBJ_GEOM, name);
    if (id < 0)
      throw sim::LoadError(std::string("the model has no geom '") + name +
                           "' (mjcf/twip.xml names it)");
    return id;
  };
  const int shell = geom("shell");
  if (m->geom_type[shell] != mjGEOM_BOX)
    throw sim::LoadError("geom 'shell' is not a box (mjcf/twip.xml)");
  json g;
  const double size[3] = {2 * m->geom_size[3 * shell], 2 * m->geom_size[3 * shell + 1],
                          2 * m->geom_size[3 * shell + 2]};
  g["body_box"] = {{"pos", Vec(m->geom_pos + 3 * shell, 3)},
                   {"quat", Vec(m->geom_quat + 4 * shell, 4)},
                   {"size", Vec(size, 3)}};
  const struct {
    const char* key;
    int tyre;
    const char* visual;
    const char* rim;
  } wheels[] = {{"wheel_R", L.tyre_R, "tyre_R_visual", "wheel_R_visual"},
                {"wheel_L", L.tyre_L, "tyre_L_visual", "wheel_L_visual"}};
  for (const auto& w : wheels) {
    // The visual tyre's and rim's extent along the wheel's y (its axle): the
    // corners of their bounding boxes (geom frame) turned into the wheel's frame.
    double lo = 1e9, hi = -1e9;
    for (const int v : {geom(w.visual), geom(w.rim)}) {
      const mjtNum* aabb = m->geom_aabb + 6 * v;
      for (int c = 0; c < 8; ++c) {
        mjtNum corner[3], in_body[3];
        for (int k = 0; k < 3; ++k)
          corner[k] = aabb[k] + ((c >> k & 1) ? aabb[3 + k] : -aabb[3 + k]);
        mju_rotVecQuat(in_body, corner, m->geom_quat + 4 * v);
        const double y = in_body[1] + m->geom_pos[3 * v + 1];
        lo = std::min(lo, y);
        hi = std::max(hi, y);
      }
    }
    g[w.key] = {{"pos", Vec(m->geom_pos + 3 * w.tyre, 3)},
                {"radius", m->geom_size[3 * w.tyre]},
                {"width", hi - lo}};
  }
  g["axle_height"] = m->body_pos[3 * L.body + 2];     // the body frame's height at z = 0: the axle
  g["body_com"] = Vec(m->body_ipos + 3 * L.body, 3);  // where a push acts, in the body's frame
  g["estimate_mast"] = {render::kEstimateMast[0], render::kEstimateMast[1]};  // the video's rod [m]
  return g;
}

// One row per trace row: the body's pose in the world and the wheels' in the
// body (mj_kinematics at the row's qpos), at 17 digits.
void WriteFrames(const sim::Twin& twin, const std::vector<sim::TraceRow>& rows,
                 const fs::path& path) {
  const mjModel* m = twin.model();
  const sim::TwipLayout& L = twin.layout();
  sim::DataPtr d(mj_makeData(m));
  std::ofstream out = sim::OpenOutput(path);
  out << std::setprecision(17) << "t";
  for (const char* b : {"body", "wheel_R", "wheel_L"}) {
    for (const char* c : {"x", "y", "z", "qw", "qx", "qy", "qz"}) out << ',' << b << '_' << c;
  }
  out << '\n';
  for (const sim::TraceRow& r : rows) {
    mju_copy(d->qpos, r.qpos.data(), m->nq);
    mj_kinematics(m, d.get());
    const mjtNum* p_b = d->xpos + 3 * L.body;
    const mjtNum* q_b = d->xquat + 4 * L.body;
    out << r.t;
    for (int k = 0; k < 3; ++k) out << ',' << p_b[k];
    for (int k = 0; k < 4; ++k) out << ',' << q_b[k];
    for (int wheel : {L.wheel_R_body, L.wheel_L_body}) {
      mjtNum dp[3], p[3], q_inv[4], q[4];
      mju_sub3(dp, d->xpos + 3 * wheel, p_b);
      mju_negQuat(q_inv, q_b);
      mju_rotVecQuat(p, dp, q_inv);
      mju_mulQuat(q, q_inv, d->xquat + 4 * wheel);
      for (int k = 0; k < 3; ++k) out << ',' << p[k];
      for (int k = 0; k < 4; ++k) out << ',' << q[k];
    }
    out << '\n';
  }
  sim::CloseOutput(out, path);
}

}  // namespace

void ExportMcap(const std::string& who, const std::string& dir) {
  for (const char* name : kRunFiles) {
    const fs::path p = fs::path(dir) / name;
    if (!fs::is_regular_file(p)) {
      throw sim::RunLogError(
          p.string() + ": missing; '" + dir +
          "' is not the --out folder of a `twip run` (it writes " +
          "trace.json, trace.csv, tracker.csv, run.csv, telemetry.csv and summary.json)");
    }
  }
  const sim::TraceHeader h = sim::ReadTraceHeader(dir);
  const std::vector<sim::TraceRow> rows = sim::ReadTrace(dir, h);
  sim::ReadTrackerLog(dir);  // its errors name the line and the column
  const sim::Twin twin = RunTwin(dir, h);
  if (twin.model()->nq != h.nq || twin.model()->nv != h.nv) {
    throw sim::RunLogError(
        (fs::path(dir) / "trace.json").string() + ": nq " + std::to_string(h.nq) + ", nv " +
        std::to_string(h.nv) + ", but the model " + h.model + " has " +
        std::to_string(twin.model()->nq) + ", " + std::to_string(twin.model()->nv));
  }
  const std::string python = Python();
  if (!fs::exists(python)) {
    std::cerr << who << ": " << python
              << " is missing: scripts/bootstrap.sh installs it with the mcap and "
              << "foxglove-sdk packages\n";
    throw ExitStatus{1};
  }
  // Written beside the result and renamed into place: run.mcap is whole or absent.
  const fs::path out = fs::path(dir) / "run.mcap";
  const std::string stem = ".run.mcap." + std::to_string(::getpid());
  const fs::path part = fs::path(dir) / (stem + ".part");
  const fs::path frames = fs::path(dir) / (stem + ".frames.csv");
  std::error_code ec;
  try {
    WriteFrames(twin, rows, frames);
    const std::string cmd = "'" + python + "' '" + DataDir() + "/scripts/export_mcap.py' '" + dir +
                            "' '" + part.string() + "' '" + frames.string() + "' '" +
                            Geometry(twin.model(), twin.layout()).dump() + "'";
    if (RunChild(cmd) != 0) {
      std::cerr << who << ": the MCAP export failed: " << cmd << "\n";
      throw ExitStatus{1};
    }
    fs::rename(part, out);
  } catch (...) {
    fs::remove(frames, ec);
    fs::remove(part, ec);
    throw;
  }
  fs::remove(frames, ec);
  std::cerr << who << ": " << rows.size() << " ticks -> " << out.string() << "\n";
}

void AddExportCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("export",
                                 "Export a closed-loop run's folder: --mcap writes DIR/run.mcap "
                                 "(Foxglove, PlotJuggler; docs/mcap.md)");
  auto dir = std::make_shared<std::string>();
  auto mcap = std::make_shared<bool>(false);
  cmd->add_option("DIR", *dir, "The --out folder of `twip run`")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_flag("--mcap", *mcap, "Write DIR/run.mcap")->required();
  cmd->callback([dir] { ExportMcap("twip export", *dir); });
}

}  // namespace twip::apps
