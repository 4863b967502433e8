// Commands run from tests: the twip executable and tools such as ffprobe,
// through /bin/sh, with their exit status and output.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace twip::testing {

struct CommandResult {
  std::string output;  // stdout, and stderr unless it was discarded
  int status = -1;     // the exit code; -1 if it could not start or did not exit normally
};

enum class Stderr { kMerge, kDiscard };

inline CommandResult Shell(const std::string& command, Stderr err = Stderr::kMerge) {
  const std::string line = command + (err == Stderr::kMerge ? " 2>&1" : " 2>/dev/null");
  CommandResult r;
  FILE* p = popen(line.c_str(), "r");
  if (!p) {
    r.output = "popen failed: " + line;
    return r;
  }
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  const int status = pclose(p);
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

#ifdef TWIP_EXE
// `build/twip ARGS` (TWIP_EXE is defined per test target in tests/CMakeLists.txt).
inline CommandResult RunTwip(const std::string& args, Stderr err = Stderr::kMerge) {
  return Shell(std::string(TWIP_EXE) + " " + args, err);
}
#endif

}  // namespace twip::testing
