#include "apps/paths.h"

#include <cstdlib>
#include <filesystem>
#include <system_error>

namespace twip::apps {
namespace fs = std::filesystem;
namespace {

// The folder of the running executable, from /proc/self/exe; empty if unknown.
fs::path ExecutableDir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

std::string FindDataDir() {
  if (const char* env = std::getenv("TWIP_DATA_DIR"); env && *env) return env;
  // An installed tool: <prefix>/bin/twip beside <prefix>/share/twip.
  const fs::path exe_dir = ExecutableDir();
  if (!exe_dir.empty()) {
    const fs::path share = exe_dir.parent_path() / "share" / "twip";
    std::error_code ec;
    if (fs::exists(share / "mjcf" / "scene.xml", ec)) return share.string();
  }
  return TWIP_SOURCE_DIR;  // the build tree's tool: its source tree
}

}  // namespace

const std::string& DataDir() {
  static const std::string dir = FindDataDir();
  return dir;
}

std::string MjcfDir() { return DataDir() + "/mjcf"; }

std::string DefaultScene() { return MjcfDir() + "/scene.xml"; }

const std::string& Python() {
  static const std::string python = [] {
    if (const char* env = std::getenv("TWIP_PYTHON"); env && *env) return std::string(env);
    const fs::path venv = fs::path(DataDir()) / ".venv" / "bin" / "python";
    std::error_code ec;
    return fs::exists(venv, ec) ? venv.string() : std::string("python3");
  }();
  return python;
}

}  // namespace twip::apps
