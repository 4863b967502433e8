// What every command shares about its outputs and child processes: output
// folders are made and probed before any long work, and what the tool has
// printed reaches its stdout and stderr before a child process writes there.
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>

#include "apps/commands.h"
#include "sim/output_file.h"
#include "sim/run_files.h"
#include "sim/run_scenario.h"

namespace twip::apps {

namespace {

// `dir` and its parents created if missing; CLI::ValidationError naming `option` if it cannot be.
void MakeFolder(const std::string& option, const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) {
    throw CLI::ValidationError(option, "cannot create the folder '" + dir.string() + "'" +
                                           (ec ? ": " + ec.message() : ": a file of that name exists"));
  }
}

}  // namespace

void PrepareOutputDir(const std::string& option, const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  MakeFolder(option, dir);
  // Creating a file is what the command will do: a read-only folder fails here.
  const fs::path probe = fs::path(dir) / (".twip_write_probe." + std::to_string(::getpid()));
  bool ok = false;
  {
    std::ofstream f(probe);
    ok = static_cast<bool>(f << "probe\n" << std::flush);
  }
  fs::remove(probe, ec);
  if (!ok) throw CLI::ValidationError(option, "cannot write in the folder '" + dir + "'");
}

void PrepareOutputFile(const std::string& option, const std::string& path) {
  namespace fs = std::filesystem;
  if (path == "-") return;
  const fs::path p(path);
  std::error_code ec;
  if (fs::is_directory(p, ec)) throw CLI::ValidationError(option, "'" + path + "' is a folder, not a file");
  if (fs::exists(p, ec)) {
    if (::access(path.c_str(), W_OK) != 0) throw CLI::ValidationError(option, "cannot write '" + path + "'");
    return;
  }
  MakeFolder(option, p.parent_path().empty() ? fs::path(".") : p.parent_path());
  // The file itself, created and removed again: the folder takes new files.
  const bool ok = static_cast<bool>(std::ofstream(p));
  fs::remove(p, ec);
  if (!ok) throw CLI::ValidationError(option, "cannot write '" + path + "'");
}

void PrepareRunDir(const std::string& dir) {
  PrepareOutputDir("--out", dir);
  try {
    sim::RemoveRunOutputs(dir);
  } catch (const sim::OutputError& e) {
    throw CLI::ValidationError("--out", e.what());
  }
}

std::optional<uint64_t> ParseUnsigned(const std::string& text, uint64_t max) {
  if (text.empty() || text.size() > 20) return std::nullopt;
  uint64_t v = 0;
  for (char c : text) {
    if (c < '0' || c > '9') return std::nullopt;
    const uint64_t digit = static_cast<uint64_t>(c - '0');
    if (v > (max - digit) / 10) return std::nullopt;  // v * 10 + digit > max
    v = v * 10 + digit;
  }
  return v;
}

CLI::Validator UnsignedValidator(uint64_t min, uint64_t max) {
  return CLI::Validator(
      [min, max](std::string& text) -> std::string {
        const std::optional<uint64_t> v = ParseUnsigned(text, max);
        if (v && *v >= min) return "";
        return "must be an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "] (got '" +
               text + "')";
      },
      "INT in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
}

CLI::Validator SeedValidator() {
  return UnsignedValidator(0, static_cast<uint64_t>(std::numeric_limits<int64_t>::max()));
}

CLI::Validator PositiveSeconds(double max) {
  std::ostringstream range;
  range << "(0, " << max << "] s";
  return CLI::Validator(
      [max, r = range.str()](std::string& text) -> std::string {
        double v = 0;
        size_t used = 0;
        try {
          v = std::stod(text, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used == text.size() && std::isfinite(v) && v > 0 && v <= max) return "";
        return "must be a number of seconds in " + r + " (got '" + text + "')";
      },
      "in " + range.str());
}

std::string ReadScenarioText(const std::string& path, int64_t seed, double duration) {
  std::ifstream in(path);
  if (!in) throw sim::ScenarioError(path + ": cannot read the scenario file");
  std::stringstream s;
  s << in.rdbuf();
  return sim::OverrideScenarioText(s.str(), path, seed, duration);
}

int RunChild(const std::string& command) {
  std::cout << std::flush;
  std::cerr << std::flush;
  std::fflush(nullptr);
  return std::system(command.c_str());
}

}  // namespace twip::apps
