#include "sim/load.h"

#include <array>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <map>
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

// damped: the joints of a variant the twin built (motor parameters changed
// from the file's) whose back-EMF damping it compiled as 0 (sim::
// LoadMjcfVariant): they get the implicit part for the new parameters
// before the plugins check it.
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
  mjModel* m = load(error.data(), static_cast<int>(error.size()));
  Loaded out;
  try {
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

namespace {

// `main` and the files it includes (<include file="..."/>), recursively.
std::set<std::string> IncludedFiles(const std::map<std::string, std::string>& files,
                                    const std::string& main) {
  std::set<std::string> out;
  std::vector<std::string> to_visit{main};
  const std::string tag = "<include file=\"";
  while (!to_visit.empty()) {
    const std::string name = to_visit.back();
    to_visit.pop_back();
    auto it = files.find(name);
    if (it == files.end() || !out.insert(name).second) continue;
    for (size_t p = it->second.find(tag); p != std::string::npos; p = it->second.find(tag, p + 1)) {
      const size_t v = p + tag.size();
      const size_t q = it->second.find('"', v);
      if (q != std::string::npos) to_visit.push_back(it->second.substr(v, q - v));
    }
  }
  return out;
}

// Sets a.attribute in the start tag a.element that follows a.anchor (see load.h),
// looking in `main` and the files it includes.
void SetAttribute(std::map<std::string, std::string>& files, const std::string& dir,
                  const std::string& main, const MjcfAttribute& a) {
  const std::string& anchor = a.anchor.empty() ? a.element : a.anchor;
  std::string* text = nullptr;
  std::string file;
  size_t at = std::string::npos;
  int found = 0;
  const std::set<std::string> used = IncludedFiles(files, main);
  for (auto& [name, t] : files) {
    if (!used.count(name)) continue;
    for (size_t p = t.find(anchor); p != std::string::npos; p = t.find(anchor, p + 1)) {
      ++found;
      text = &t;
      file = name;
      at = p;
    }
  }
  if (found != 1) {
    throw LoadError(dir + "/" + main + ": the text '" + anchor + "' must occur exactly once in it " +
                    "and the files it includes, to set attribute '" + a.attribute + "' (found " +
                    std::to_string(found) + ")");
  }
  const size_t start = text->find(a.element, at);
  const size_t end = start == std::string::npos ? start : text->find('>', start);
  if (end == std::string::npos) {
    throw LoadError(dir + "/" + file + ": no element '" + a.element + "' after '" + anchor + "'");
  }
  const std::string key = a.attribute + "=\"";
  for (size_t p = text->find(key, start); p != std::string::npos && p < end; p = text->find(key, p + 1)) {
    if (!std::isspace(static_cast<unsigned char>((*text)[p - 1]))) continue;
    const size_t v = p + key.size();
    const size_t q = text->find('"', v);
    if (q == std::string::npos || q > end) break;
    text->replace(v, q - v, a.value);
    return;
  }
  const size_t close = (*text)[end - 1] == '/' ? end - 1 : end;
  text->insert(close, " " + a.attribute + "=\"" + a.value + "\"");
}

}  // namespace

Loaded LoadMjcfVariant(const std::string& path, const std::vector<MjcfEdit>& edits,
                       const std::vector<MjcfAttribute>& attributes) {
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
  for (const MjcfAttribute& a : attributes) SetAttribute(files, dir.string(), main.filename().string(), a);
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
    // The variant's motors may have other constants than the file's: the
    // joints that carry the back-EMF damping compile with 0 (explicit, which
    // the plugin accepts) and get the value for the new constants after.
    std::vector<std::string> damped;
    Loaded out = LoadWith(
        [&](char* err, int n) -> mjModel* {
          mjSpec* spec = mj_parseXML(name.c_str(), &vfs, err, n);
          if (!spec) return nullptr;
          for (mjsElement* e = mjs_firstElement(spec, mjOBJ_ACTUATOR); e; e = mjs_nextElement(spec, e)) {
            const mjsActuator* a = mjs_asActuator(e);
            if (!a->plugin.active || a->trntype != mjTRN_JOINT) continue;
            mjsElement* je = mjs_findElement(spec, mjOBJ_JOINT, mjs_getString(a->target));
            mjsJoint* j = je ? mjs_asJoint(je) : nullptr;
            if (!j || j->damping[0] == 0) continue;
            j->damping[0] = 0;
            damped.push_back(mjs_getString(a->target));
          }
          mjModel* m = mj_compile(spec, &vfs);
          if (!m) {
            const char* e = mjs_getError(spec);
            if (e) snprintf(err, n, "%s", e);
          }
          mj_deleteSpec(spec);
          return m;
        },
        path + " (variant)", damped);
    mj_deleteVFS(&vfs);
    return out;
  } catch (...) {
    mj_deleteVFS(&vfs);
    throw;
  }
}

}  // namespace twip::sim
