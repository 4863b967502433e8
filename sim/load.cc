#include "sim/load.h"

#include <array>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <mutex>
#include <set>

#include "plugins/dc_motor.h"
#include "plugins/register.h"

namespace twip::sim {
namespace {

// MuJoCo reports plugin and runtime problems through a global warning
// callback; collect what it says while a model loads. Loading is serialized
// (the callback is process-wide); stepping is not affected.
std::mutex g_load_mutex;
std::string* g_sink = nullptr;
void Collect(const char* msg) {
  if (!g_sink) return;
  if (!g_sink->empty()) *g_sink += "; ";
  *g_sink += msg;
}

// damped: the joints whose back-EMF damping CompileSpec compiled as 0 (a
// variant may change the motors' parameters): they get the implicit part for
// the compiled parameters before the plugins check it.
Loaded Finish(mjModel* m, const char* compile_error, const std::string& label,
              std::string& warnings, const std::vector<std::string>& damped) {
  if (!m) {
    std::string msg = compile_error;
    if (!warnings.empty()) msg += (msg.empty() ? "" : "; ") + warnings;
    throw LoadError(label + ": " + msg);
  }
  ModelPtr model(m);
  if (!damped.empty()) {
    std::vector<int> joints;
    for (const std::string& j : damped) joints.push_back(mj_name2id(m, mjOBJ_JOINT, j.c_str()));
    plugins::SetBackEmfDamping(m, joints);
  }
  DataPtr data(mj_makeData(m));
  if (!data || !warnings.empty()) {
    throw LoadError(label + ": " + (warnings.empty() ? "mj_makeData failed" : warnings));
  }
  return {std::move(model), std::move(data)};
}

template <typename LoadFn>
Loaded LoadWith(LoadFn load, const std::string& label, const std::vector<std::string>& damped = {}) {
  plugins::RegisterPlugins();
  std::lock_guard<std::mutex> lock(g_load_mutex);
  std::string warnings;
  g_sink = &warnings;
  auto* previous = mju_user_warning;
  mju_user_warning = Collect;
  std::array<char, 2048> error{};
  Loaded out;
  try {
    mjModel* m = load(error.data(), static_cast<int>(error.size()));
    out = Finish(m, error.data(), label, warnings, damped);
  } catch (...) {
    mju_user_warning = previous;
    g_sink = nullptr;
    throw;
  }
  mju_user_warning = previous;
  g_sink = nullptr;
  return out;
}

}  // namespace

Loaded LoadMjcf(const std::string& path) {
  return LoadWith(
      [&](char* err, int n) { return mj_loadXML(path.c_str(), nullptr, err, n); }, path);
}

Loaded LoadMjcfString(const std::string& xml, const std::string& label, const std::string& dir) {
  return LoadWith(
      [&](char* err, int n) {
        mjSpec* spec = mj_parseXMLString(xml.c_str(), nullptr, err, n);
        if (!spec) return static_cast<mjModel*>(nullptr);
        if (!dir.empty()) mjs_setString(spec->modelfiledir, (dir + "/").c_str());
        mjModel* m = mj_compile(spec, nullptr);
        if (!m) {
          const char* e = mjs_getError(spec);
          if (e) snprintf(err, n, "%s", e);
        }
        mj_deleteSpec(spec);
        return m;
      },
      label);
}

mjSpec* ParseMjcfSpec(const std::string& path, const mjVFS* vfs) {
  plugins::RegisterPlugins();
  std::lock_guard<std::mutex> lock(g_load_mutex);
  std::array<char, 2048> error{};
  mjSpec* spec = mj_parseXML(path.c_str(), vfs, error.data(), static_cast<int>(error.size()));
  if (!spec) throw LoadError(path + ": " + error.data());
  return spec;
}

Loaded CompileSpec(mjSpec* spec, const std::function<void(SpecUndo&)>& edit, const std::string& label,
                   const mjVFS* vfs) {
  std::vector<std::string> damped;
  return LoadWith(
      [&](char* err, int n) -> mjModel* {
        SpecUndo undo;
        auto restore = [&] {
          for (auto it = undo.rbegin(); it != undo.rend(); ++it) (*it)();
        };
        mjModel* m = nullptr;
        try {
          if (edit) edit(undo);
          // The motors' joints compile with damping 0 (explicit, which the
          // plugin accepts) and get the implicit part for the spec's motor
          // constants after (Finish).
          damped.clear();
          for (mjsElement* e = mjs_firstElement(spec, mjOBJ_ACTUATOR); e; e = mjs_nextElement(spec, e)) {
            const mjsActuator* a = mjs_asActuator(e);
            if (!a->plugin.active || a->trntype != mjTRN_JOINT) continue;
            mjsElement* je = mjs_findElement(spec, mjOBJ_JOINT, mjs_getString(a->target));
            mjsJoint* j = je ? mjs_asJoint(je) : nullptr;
            if (!j || j->damping[0] == 0) continue;
            undo.push_back([j, d = j->damping[0]] { j->damping[0] = d; });
            j->damping[0] = 0;
            damped.push_back(mjs_getString(a->target));
          }
          m = mj_compile(spec, vfs);
          if (!m) {
            const char* e = mjs_getError(spec);
            if (e) snprintf(err, n, "%s", e);
          }
        } catch (...) {
          restore();
          throw;
        }
        try {
          restore();
        } catch (...) {
          if (m) mj_deleteModel(m);
          throw;
        }
        return m;
      },
      label, damped);
}

Loaded LoadMjcfVariant(const std::string& path, const std::vector<MjcfEdit>& edits) {
  namespace fs = std::filesystem;
  const fs::path main(path);
  const fs::path dir = main.parent_path();
  std::map<std::string, std::string> files;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (entry.path().extension() != ".xml") continue;
    std::ifstream f(entry.path());
    std::stringstream text;
    text << f.rdbuf();
    files[entry.path().filename().string()] = text.str();
  }
  if (ec || !files.count(main.filename().string())) {
    throw LoadError(path + ": cannot read the file or its folder");
  }
  for (const MjcfEdit& e : edits) {
    auto it = files.find(e.file);
    if (it == files.end()) throw LoadError(path + ": no file '" + e.file + "' beside it to edit");
    const size_t at = it->second.find(e.from);
    if (at == std::string::npos || it->second.find(e.from, at + 1) != std::string::npos) {
      throw LoadError(dir.string() + "/" + e.file + ": the text '" + e.from +
                      "' must occur exactly once to be replaced");
    }
    it->second.replace(at, e.from.size(), e.to);
  }
  // The meshes the MJCF names (mjcf/meshes/*.stl), by their path relative to the folder.
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator(); ++it) {
    const std::string ext = it->path().extension().string();
    if (ext != ".stl" && ext != ".obj" && ext != ".msh") continue;
    std::ifstream f(it->path(), std::ios::binary);
    std::stringstream bytes;
    bytes << f.rdbuf();
    files[fs::relative(it->path(), dir).generic_string()] = bytes.str();
  }
  mjVFS vfs;
  mj_defaultVFS(&vfs);
  for (const auto& [name, text] : files) {
    mj_addBufferVFS(&vfs, name.c_str(), text.data(), static_cast<int>(text.size()));
  }
  const std::string name = main.filename().string();
  try {
    std::unique_ptr<mjSpec, void (*)(mjSpec*)> spec(nullptr, mj_deleteSpec);
    try {
      spec.reset(ParseMjcfSpec(name, &vfs));
    } catch (const LoadError& e) {
      throw LoadError(path + " (variant): " + std::string(e.what()).substr(name.size() + 2));
    }
    Loaded out = CompileSpec(spec.get(), nullptr, path + " (variant)", &vfs);
    mj_deleteVFS(&vfs);
    return out;
  } catch (...) {
    mj_deleteVFS(&vfs);
    throw;
  }
}

}  // namespace twip::sim
