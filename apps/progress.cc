#include "apps/progress.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>

namespace twip::apps {
namespace {

// Work in its unit: whole numbers as such (runs, frames), else one decimal (seconds).
std::string Amount(double v) {
  char b[32];
  if (v == std::floor(v) && std::abs(v) < 1e15) std::snprintf(b, sizeof(b), "%.0f", v);
  else std::snprintf(b, sizeof(b), "%.1f", v);
  return b;
}

}  // namespace

bool ProgressOptions::DefaultTerminal() {
  const char* ci = std::getenv("CI");
  return isatty(STDERR_FILENO) != 0 && (ci == nullptr || *ci == '\0');
}

std::string FormatClock(double s) {
  if (!std::isfinite(s) || s < 0) return "--:--";
  const long t = std::lround(s);
  char b[32];
  if (t >= 3600) std::snprintf(b, sizeof(b), "%ld:%02ld:%02ld", t / 3600, t / 60 % 60, t % 60);
  else std::snprintf(b, sizeof(b), "%ld:%02ld", t / 60, t % 60);
  return b;
}

Progress::Progress(std::string what, double total, std::string unit, double done, ProgressOptions options)
    : what_(std::move(what)),
      unit_(std::move(unit)),
      total_(total),
      first_(done),
      done_(done),
      options_(std::move(options)),
      out_(options_.out ? *options_.out : std::cerr) {
  if (!options_.now) {
    options_.now = [] {
      return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
    };
  }
  t0_ = options_.now();
}

Progress::~Progress() { Finish(); }

std::string Progress::Line(double done, double elapsed, const std::string& detail) const {
  const double frac = total_ > 0 ? std::clamp(done / total_, 0.0, 1.0) : 1.0;
  const int fill = static_cast<int>(options_.width * frac);
  const double ran = done - first_;
  const double left = done >= total_ ? 0.0 : ran > 0 && elapsed > 0 ? elapsed * (total_ - done) / ran : -1.0;
  std::ostringstream s;
  s << what_ << " [" << std::string(fill, '#') << std::string(options_.width - fill, '.') << "] " << Amount(done)
    << "/" << Amount(total_) << " " << unit_ << ", " << FormatClock(elapsed) << " elapsed, " << FormatClock(left)
    << " left";
  if (!detail.empty()) s << ", " << detail;
  return s.str();
}

void Progress::Draw(bool force) {
  if (!options_.terminal || finished_) return;
  const double t = options_.now();
  if (!force && last_draw_ >= 0 && t - last_draw_ < options_.min_interval) return;
  last_draw_ = t;
  const std::string line = Line(done_, t - t0_, detail_);
  // Spaces over what is left of a longer previous line.
  const size_t pad = drawn_ > line.size() ? drawn_ - line.size() : 0;
  out_ << "\r" << line << std::string(pad, ' ') << std::flush;
  drawn_ = line.size();
  drawn_done_ = done_;
}

void Progress::Update(double done, const std::string& detail) {
  std::lock_guard<std::mutex> l(mu_);
  done_ = done;
  detail_ = detail;
  Draw(done_ >= total_);
}

void Progress::Add(double delta) {
  std::lock_guard<std::mutex> l(mu_);
  done_ += delta;
  Draw(done_ >= total_);
}

void Progress::Log(const std::string& line) {
  std::lock_guard<std::mutex> l(mu_);
  if (options_.terminal && drawn_ > 0 && !finished_) {
    out_ << "\r" << std::string(drawn_, ' ') << "\r";
    drawn_ = 0;
  }
  out_ << line << "\n";
  if (!finished_) Draw(true);
  out_ << std::flush;
}

void Progress::Finish() {
  std::lock_guard<std::mutex> l(mu_);
  if (finished_) return;
  if (options_.terminal && (drawn_ == 0 || drawn_done_ != done_)) Draw(true);  // the state at the end
  if (options_.terminal && drawn_ > 0) out_ << "\n" << std::flush;
  finished_ = true;
}

}  // namespace twip::apps
