#include "sim/load.h"

#include <array>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <mutex>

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

Loaded Finish(mjModel* m, const char* compile_error, const std::string& label,
              std::string& warnings) {
  if (!m) {
    std::string msg = compile_error;
    if (!warnings.empty()) msg += (msg.empty() ? "" : "; ") + warnings;
    throw LoadError(label + ": " + msg);
  }
  ModelPtr model(m);
  DataPtr data(mj_makeData(m));
  if (!data || !warnings.empty()) {
    throw LoadError(label + ": " + (warnings.empty() ? "mj_makeData failed" : warnings));
  }
  return {std::move(model), std::move(data)};
}

template <typename LoadFn>
Loaded LoadWith(LoadFn load, const std::string& label) {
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
    out = Finish(m, error.data(), label, warnings);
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
    Loaded out = LoadWith(
        [&](char* err, int n) { return mj_loadXML(name.c_str(), &vfs, err, n); }, path + " (variant)");
    mj_deleteVFS(&vfs);
    return out;
  } catch (...) {
    mj_deleteVFS(&vfs);
    throw;
  }
}

}  // namespace twip::sim
