// What the scenario readers (scenario.cc, run_scenario.cc, rollout.cc,
// robot.cc) share: the file's text as a JSON object, the error that names
// file and field, and the one field reader every section goes through.
#pragma once

#include <cmath>
#include <cstdint>
#include <set>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "sim/scenario.h"

namespace twip::sim {

// `text` parsed as a JSON object; a ScenarioError naming `path` otherwise:
// not JSON, a key twice in one object, or nested deeper than kMaxScenarioDepth.
inline constexpr int kMaxScenarioDepth = 32;
nlohmann::json ParseScenarioObject(const std::string& text, const std::string& path);

// Whether `path` names an existing file or folder; false, not an exception,
// when the system cannot look it up (a name too long, a folder not readable).
bool PathExists(const std::string& path);

// Throws ScenarioError("<file>: field '<field>' <msg>").
[[noreturn]] void FailField(const std::string& file, const std::string& field,
                            const std::string& msg);

// What a run's summary says of its scenario: file, model, duration, physics
// step, seeds, robot clock (summary.json of `twip run` and `twip sensors`).
inline nlohmann::json ScenarioRunJson(const Scenario& sc, double timestep) {
  return {{"scenario", sc.file},
          {"model", sc.model},
          {"duration_s", sc.duration},
          {"timestep_s", timestep},
          {"seeds", {{"master", sc.seed}, {"sensors", sc.sensor_seed}, {"tracker", sc.tracker.seed},
                     {"link", sc.link.seed}}},
          {"robot_clock", {{"period_s", sc.clock.nominal_period}, {"ppm", sc.clock.ppm}}}};
}

// "[lo, hi] unit" ("(lo, hi]" when lo is excluded).
inline std::string RangeText(double lo, double hi, const char* unit, bool lo_open = false) {
  std::ostringstream s;
  s << (lo_open ? "(" : "[") << lo << ", " << hi << "]";
  if (*unit) s << " " << unit;
  return s.str();
}

// The finite number v in the range, or a ScenarioError naming file and field.
inline double CheckNumber(const std::string& file, const std::string& field, const nlohmann::json& v,
                          double lo, double hi, const char* unit, bool lo_open = false) {
  if (!v.is_number()) FailField(file, field, "must be a number (got " + v.dump() + ")");
  const double x = v.get<double>();
  if (!std::isfinite(x) || x < lo || x > hi || (lo_open && x == lo)) {
    std::ostringstream got;
    got << x;
    FailField(file, field, "must lie in " + RangeText(lo, hi, unit, lo_open) + " (got " + got.str() + ")");
  }
  return x;
}

// Reads the fields of one JSON object, naming `prefix.key` in errors, and
// rejects keys it was not asked for (RejectUnknown, listing every known one).
class FieldReader {
 public:
  // `form`: the object's fields as the error for a non-object shows them.
  FieldReader(const nlohmann::json& j, std::string file, std::string prefix, const std::string& form = "")
      : j_(j), file_(std::move(file)), prefix_(std::move(prefix)) {
    if (!j_.is_object()) {
      Fail(prefix_.empty() ? "the file" : "field '" + prefix_ + "'",
           form.empty() ? "must be a JSON object" : "must be an object " + form);
    }
  }
  std::string Name(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }
  const std::string& file() const { return file_; }
  [[noreturn]] void Fail(const std::string& what, const std::string& msg) const {
    throw ScenarioError(file_ + ": " + what + " " + msg);
  }
  [[noreturn]] void FailField(const std::string& key, const std::string& msg) const {
    Fail("field '" + Name(key) + "'", msg);
  }
  // Marks `key` as known; whether the object has it.
  bool Has(const std::string& key) {
    known_.insert(key);
    return j_.contains(key);
  }
  const nlohmann::json& At(const std::string& key) {
    known_.insert(key);
    return j_.at(key);
  }
  double Number(const std::string& key, double def, double lo, double hi, const char* unit,
                bool lo_open = false) {
    if (!Has(key)) return def;
    return CheckNumber(key, At(key), lo, hi, unit, lo_open);
  }
  double Required(const std::string& key, double lo, double hi, const char* unit, bool lo_open) {
    if (!Has(key)) FailField(key, std::string("is required (a number in ") + RangeText(lo, hi, unit, lo_open) + ")");
    return CheckNumber(key, At(key), lo, hi, unit, lo_open);
  }
  // An integer number in [lo, hi].
  int64_t Integer(const std::string& key, int64_t def, int64_t lo, int64_t hi, const char* unit) {
    if (!Has(key)) return def;
    const double x = CheckNumber(key, At(key), static_cast<double>(lo), static_cast<double>(hi), unit);
    if (x != std::floor(x)) FailField(key, std::string("must be an integer") + (*unit ? " (" : "") + unit + (*unit ? ")" : ""));
    return static_cast<int64_t>(x);
  }
  uint64_t Seed(const std::string& key, uint64_t def) {
    if (!Has(key)) return def;
    const nlohmann::json& v = At(key);
    if (!v.is_number_integer() || v.get<int64_t>() < 0) {
      FailField(key, "must be a non-negative integer (got " + v.dump() + ")");
    }
    return v.get<uint64_t>();
  }
  std::string Text(const std::string& key, const std::string& def) {
    if (!Has(key)) return def;
    const nlohmann::json& v = At(key);
    if (!v.is_string()) FailField(key, "must be a string (got " + v.dump() + ")");
    return v.get<std::string>();
  }
  // Call last: any key not read is a typo or an unsupported field.
  void RejectUnknown() const {
    for (auto it = j_.begin(); it != j_.end(); ++it) {
      if (known_.count(it.key())) continue;
      std::string list;
      for (const auto& k : known_) list += (list.empty() ? "" : ", ") + k;
      Fail("field '" + Name(it.key()) + "'", "is not known here (known: " + list + ")");
    }
  }
  double CheckNumber(const std::string& key, const nlohmann::json& v, double lo, double hi, const char* unit,
                     bool lo_open = false) const {
    return sim::CheckNumber(file_, Name(key), v, lo, hi, unit, lo_open);
  }

 private:
  const nlohmann::json& j_;
  std::string file_, prefix_;
  std::set<std::string> known_;
};

}  // namespace twip::sim
