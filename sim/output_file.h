// Writing result files so that a full disk or a missing folder is never
// silent: every stream is checked when it is closed, and small results
// (summary.json) are written whole or not at all (a temporary file in the
// same folder, renamed over the target). Errors name the file.
#pragma once

#include <unistd.h>

#include <cerrno>
#include <concepts>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <stdexcept>
#include <string>

namespace twip::sim {

class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// `path` opened for writing, numbers at `precision` significant digits;
// throws OutputError naming it (and why) if it cannot be.
inline std::ofstream OpenOutput(const std::filesystem::path& path, int precision = 6) {
  errno = 0;
  std::ofstream out(path);
  if (!out) {
    throw OutputError("cannot write " + path.string() + (errno ? std::string(": ") + std::strerror(errno) : ""));
  }
  out.precision(precision);
  return out;
}

// Flushes and closes `out`, written to `path`; throws OutputError naming the
// file if any write or the close failed (a full disk, a file size limit).
inline void CloseOutput(std::ofstream& out, const std::filesystem::path& path) {
  errno = 0;
  out.flush();
  const bool flushed = static_cast<bool>(out);
  const int err = errno;
  out.close();
  if (!flushed || out.fail()) {
    throw OutputError("writing " + path.string() + " failed" +
                      (err ? std::string(": ") + std::strerror(err) : std::string(" (disk full?)")));
  }
}

// Flushes a stream that is not a file (std::cout); throws OutputError naming
// `what` if any write to it failed (`twip sim --csv - > /dev/full`).
inline void FlushOutput(std::ostream& out, const std::string& what) {
  errno = 0;
  out.flush();
  if (!out) {
    throw OutputError("writing " + what + " failed" +
                      (errno ? std::string(": ") + std::strerror(errno) : std::string(" (disk full?)")));
  }
}

// Writes `path` atomically with `write`, which writes the whole file to the
// stream it is given: into a temporary file beside it, which replaces `path`
// only once it is complete (a large table streamed, not held in memory).
// Throws OutputError naming `path`.
template <class Write>
  requires std::invocable<Write&, std::ostream&>
void WriteFileAtomically(const std::filesystem::path& path, Write&& write) {
  std::filesystem::path tmp = path;
  tmp += ".tmp." + std::to_string(::getpid());
  try {
    std::ofstream out = OpenOutput(tmp);
    write(static_cast<std::ostream&>(out));
    CloseOutput(out, tmp);
  } catch (const OutputError& e) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw OutputError("writing " + path.string() + " failed: " + e.what());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    const std::string why = ec.message();
    std::filesystem::remove(tmp, ec);
    throw OutputError("writing " + path.string() + " failed: cannot rename the temporary file: " + why);
  }
}

// Writes `text` to `path` atomically (as above).
inline void WriteFileAtomically(const std::filesystem::path& path, const std::string& text) {
  WriteFileAtomically(path, [&](std::ostream& out) { out << text; });
}

}  // namespace twip::sim
