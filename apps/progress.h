// The one progress line of the long commands (`twip run`, `validate`,
// `clock`, `trajopt`, `tune`, `render`, `rollout`): on a terminal, one line
// on stderr redrawn in place with a bar, the work done, the time elapsed and
// an estimate of the time left; in a pipe, a log file or CI (the CI
// environment variable set), nothing at all.
//
//   Progress p("twip run", 20.0, "s");      // 20 simulated seconds of work
//   for (...) p.Update(t);                   // work done so far, any thread
//   p.Log("a result line");                  // printed above the bar
//   p.Finish();                              // ends the line (no-op in a pipe)
//
// The estimate is linear in the work: left = elapsed * (total - done) /
// (done - first), `first` being the work done when the bar was made (a
// resumed rollout's runs do not count as this invocation's speed).
#pragma once

#include <cstdint>
#include <functional>
#include <mutex>
#include <ostream>
#include <string>

namespace twip::apps {

struct ProgressOptions {
  // Draw the line. Default: stderr is a terminal and CI is not set.
  bool terminal = DefaultTerminal();
  // Wall clock [s], monotonic; default std::chrono::steady_clock.
  std::function<double()> now;
  std::ostream* out = nullptr;  // default std::cerr
  // Redraw at most this often [s] (the last update, at done == total, is always drawn).
  double min_interval = 0.1;
  int width = 24;  // characters of the bar

  static bool DefaultTerminal();
};

// "m:ss" or "h:mm:ss"; "--:--" for a negative or non-finite time [s].
std::string FormatClock(double seconds);

class Progress {
 public:
  // `what` starts the line; `total` > 0 is the work of the whole command in
  // `unit` ("s" simulated seconds, "frames", "runs", "checks"); `done` the
  // work already done before this invocation.
  Progress(std::string what, double total, std::string unit, double done = 0, ProgressOptions options = {});
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // The work done so far (absolute) and what to say after the estimate.
  void Update(double done, const std::string& detail = "");
  // Adds `delta` to the work done (for parallel workers).
  void Add(double delta);
  // A line of output that belongs above the bar (the bar is cleared, the
  // line printed, the bar redrawn). Printed whether or not on a terminal.
  void Log(const std::string& line);
  // Draws the last state if the line does not show it yet and ends the
  // line; later updates are ignored.
  void Finish();

  bool terminal() const { return options_.terminal; }
  // The text of the line at this state (no "\r"): for tests.
  std::string Line(double done, double elapsed, const std::string& detail) const;

 private:
  void Draw(bool force);
  std::string what_, unit_;
  double total_, first_, done_;
  std::string detail_;
  ProgressOptions options_;
  std::ostream& out_;
  double t0_, last_draw_ = -1;
  size_t drawn_ = 0;  // characters of the line on screen
  double drawn_done_ = -1;  // the work the line on screen shows
  bool finished_ = false;
  std::mutex mu_;
};

}  // namespace twip::apps
