#include "sim/rollout.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <mutex>

#include <nlohmann/json.hpp>

#include "plugins/seeded_random.h"
#include "sim/controllers.h"
#include "sim/output_file.h"
#include "sim/parallel.h"
#include "sim/robot.h"
#include "sim/scenario_json.h"
#include "sim/twin.h"

namespace twip::sim {

namespace fs = std::filesystem;
using nlohmann::json;
using T = Column::Type;
using D = Distribution;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ---------------------------------------------------------------------------
// Files of a batch directory.
namespace {

struct Manifest {
  std::string scenario;
  std::string controller = kThesisFirmware;  // the runs' "controller"
  uint64_t hash = 0, master_seed = 0, count = 0;
  Shard shard;
  double duration = 0;
  std::vector<Column> columns;
  json parameters = json::array(), success = json::object();
};

const char* TypeName(T t) { return t == T::kInt ? "int64" : t == T::kBool ? "bool" : "float64"; }
T TypeOf(const std::string& s) { return s == "int64" ? T::kInt : s == "bool" ? T::kBool : T::kDouble; }
std::string Hex(uint64_t x) {
  char b[20];
  std::snprintf(b, sizeof(b), "%016llx", static_cast<unsigned long long>(x));
  return b;
}

json ToJson(const Manifest& m) {
  json cols = json::array();
  for (const Column& c : m.columns) cols.push_back({{"name", c.name}, {"unit", c.unit}, {"type", TypeName(c.type)}});
  return {{"format", "twip-rollout 1"}, {"scenario", m.scenario}, {"scenario_hash", Hex(m.hash)},
          {"master_seed", m.master_seed}, {"count", m.count},
          {"shard", {{"index", m.shard.index}, {"count", m.shard.count}}},
          {"duration_s", m.duration}, {"columns", cols}, {"parameters", m.parameters},
          {"success", m.success}, {"controller", m.controller}};
}

Manifest ReadManifest(const fs::path& dir) {
  const fs::path p = dir / "rollout.json";
  std::ifstream in(p);
  if (!in) throw std::runtime_error(p.string() + ": cannot read it (is " + dir.string() + " a rollout directory?)");
  json j;
  try {
    j = json::parse(in);
    Manifest m;
    if (j.at("format") != "twip-rollout 1") throw std::runtime_error("unknown format " + j.at("format").dump());
    m.scenario = j.at("scenario");
    m.hash = std::stoull(j.at("scenario_hash").get<std::string>(), nullptr, 16);
    m.master_seed = j.at("master_seed");
    m.count = j.at("count");
    m.shard = {j.at("shard").at("index"), j.at("shard").at("count")};
    m.duration = j.at("duration_s");
    for (const json& c : j.at("columns")) m.columns.push_back({c.at("name"), c.at("unit"), TypeOf(c.at("type"))});
    m.parameters = j.at("parameters");
    m.success = j.at("success");
    m.controller = j.value("controller", std::string(kThesisFirmware));
    return m;
  } catch (const std::exception& e) {
    throw std::runtime_error(p.string() + ": not a rollout manifest (" + e.what() + ")");
  }
}

bool SameColumns(const std::vector<Column>& a, const std::vector<Column>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i].name != b[i].name || a[i].type != b[i].type) return false;
  }
  return true;
}

// What differs between two batches (empty: the same batch, shards aside).
std::string Difference(const Manifest& a, const Manifest& b) {
  if (a.hash != b.hash) return "the scenario file's text";
  if (a.master_seed != b.master_seed) return "the master seed";
  if (a.count != b.count) return "--count (" + std::to_string(a.count) + " vs " + std::to_string(b.count) + ")";
  if (!SameColumns(a.columns, b.columns)) return "the columns (another build of twip?)";
  if (a.parameters != b.parameters) return "the randomized parameters";
  return "";
}

std::string RecordLine(const ResultRow& r) {
  json cells = json::array();
  for (double x : r.cells) {
    if (std::isnan(x)) cells.push_back(nullptr);
    else cells.push_back(x);
  }
  return json{{"index", r.index}, {"cells", cells}, {"wall_s", r.wall_time}}.dump() + "\n";
}

// Reads runs.jsonl; a last line without its newline (a batch killed while
// writing it) is cut off the file.
std::vector<ResultRow> ReadRecords(const fs::path& dir, const Manifest& m, bool repair) {
  const fs::path p = dir / "runs.jsonl";
  std::vector<ResultRow> rows;
  if (!fs::exists(p)) return rows;
  std::ifstream in(p, std::ios::binary);
  const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  const size_t complete = text.rfind('\n') == std::string::npos ? 0 : text.rfind('\n') + 1;
  if (complete < text.size() && repair) fs::resize_file(p, complete);
  std::set<uint64_t> seen;
  size_t line_no = 0;
  for (size_t a = 0; a < complete;) {
    const size_t b = text.find('\n', a);
    ++line_no;
    const std::string line = text.substr(a, b - a);
    a = b + 1;
    ResultRow r;
    try {
      const json j = json::parse(line);
      r.index = j.at("index");
      for (const json& c : j.at("cells")) r.cells.push_back(c.is_null() ? kNaN : c.get<double>());
      r.wall_time = j.at("wall_s");
    } catch (const std::exception& e) {
      throw std::runtime_error(p.string() + ":" + std::to_string(line_no) + ": not a run record (" + e.what() + ")");
    }
    if (r.cells.size() != m.columns.size() || r.index >= m.count || r.index % m.shard.count != m.shard.index ||
        !seen.insert(r.index).second) {
      throw std::runtime_error(p.string() + ":" + std::to_string(line_no) +
                               ": record of run " + std::to_string(r.index) +
                               " does not belong to this batch or repeats one");
    }
    rows.push_back(std::move(r));
  }
  return rows;
}

std::string Cell(double x, T type) {
  if (std::isnan(x)) return "";
  if (type != T::kDouble) return std::to_string(static_cast<long long>(x));
  return CellText(x);
}

json Stats(std::vector<double> v, const std::string& unit) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return std::isnan(x); }), v.end());
  std::sort(v.begin(), v.end());
  json j = {{"unit", unit}, {"n", v.size()}};
  if (v.empty()) return j;
  double mean = 0;
  for (double x : v) mean += x;
  mean /= double(v.size());
  double var = 0;
  for (double x : v) var += (x - mean) * (x - mean);
  j["mean"] = mean;
  j["std"] = v.size() > 1 ? std::sqrt(var / double(v.size() - 1)) : 0.0;
  j["min"] = v.front();
  for (const auto& [name, q] : {std::pair{"p05", 0.05}, {"p25", 0.25}, {"p50", 0.5}, {"p75", 0.75}, {"p95", 0.95}}) {
    j[name] = Percentile(v, q);
  }
  j["max"] = v.back();
  return j;
}

void WriteOutputs(const fs::path& dir, const Manifest& m, const std::vector<ResultRow>& rows) {
  WriteFileAtomically(dir / "summary.csv", [&](std::ostream& csv) {
    for (size_t i = 0; i < m.columns.size(); ++i) csv << (i ? "," : "") << m.columns[i].name;
    csv << "\n";
    for (const ResultRow& r : rows) {
      for (size_t i = 0; i < r.cells.size(); ++i) csv << (i ? "," : "") << Cell(r.cells[i], m.columns[i].type);
      csv << "\n";
    }
  });

  // Aggregate statistics; a pure function of the rows (the same for one run
  // and for merged shards).
  const size_t n = rows.size();
  size_t k = 0;
  json failed = json::array();
  for (const ResultRow& r : rows) {
    if (r.cells[2] != 0) ++k;
    else failed.push_back(r.index);
  }
  json agg = {{"scenario", m.scenario}, {"scenario_hash", Hex(m.hash)}, {"runs", n}, {"successes", k},
              {"success_criteria", m.success}, {"failed_runs", failed}, {"controller", m.controller}};
  if (n > 0) {
    // Wilson score interval, 95 %.
    const double z = 1.959963984540054, p = double(k) / double(n);
    const double c = (p + z * z / (2.0 * n)) / (1 + z * z / n);
    const double h = z * std::sqrt(p * (1 - p) / n + z * z / (4.0 * n * n)) / (1 + z * z / n);
    agg["success_rate"] = p;
    agg["success_rate_wilson95"] = {std::max(0.0, c - h), std::min(1.0, c + h)};
  }
  json all = json::object(), ok = json::object();
  for (size_t i = 2; i < m.columns.size(); ++i) {
    std::vector<double> v, vs;
    for (const ResultRow& r : rows) {
      v.push_back(r.cells[i]);
      if (r.cells[2] != 0) vs.push_back(r.cells[i]);
    }
    all[m.columns[i].name] = Stats(v, m.columns[i].unit);
    ok[m.columns[i].name] = Stats(vs, m.columns[i].unit);
  }
  agg["all_runs"] = all;
  agg["successful_runs"] = ok;
  WriteFileAtomically(dir / "aggregate.json", agg.dump(2) + "\n");
}

Manifest ManifestOf(const RolloutSpec& spec, const BatchOptions& o) {
  Manifest m;
  m.scenario = spec.file;
  m.controller = spec.nominal.controller;
  m.hash = spec.hash;
  m.master_seed = spec.nominal.base.seed;
  m.count = o.count;
  m.shard = o.shard;
  m.duration = spec.nominal.base.duration;
  m.columns = SummaryColumns(spec);
  for (const RandomParameter& p : spec.parameters) {
    const char* kind = p.dist.kind == D::Kind::kNormal ? "normal" : "uniform";
    json d = {{"name", p.name}, {"column", ParameterColumn(p.name)}, {"unit", p.unit}, {"nominal", p.nominal}, {"dist", kind}};
    if (p.dist.mode == D::Mode::kRelative) d["rel"] = p.dist.spread;
    else if (p.dist.mode == D::Mode::kAbsolute) d["abs"] = p.dist.spread;
    else d["range"] = {p.dist.lo, p.dist.hi};
    m.parameters.push_back(d);
  }
  m.success = {{"setpoint_error_max_m", spec.success.setpoint_error_max},
               {"hold_max_m", spec.success.hold_max}, {"not_fallen", true}};
  return m;
}

// Appends one line to a file, flushed to the disk before returning. Holds
// an exclusive lock on it (flock), so that two processes never write one
// batch (e.g. a requeued cluster job while the old one still runs).
class Appender {
 public:
  explicit Appender(const fs::path& p) : path_(p.string()) {
    fd_ = ::open(path_.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) throw std::runtime_error("cannot open " + path_ + ": " + std::strerror(errno));
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      ::close(fd_);
      fd_ = -1;
      throw std::runtime_error(path_ + " is in use by another process (a twip rollout still running on this "
                               "batch?): wait for it or stop it first");
    }
  }
  ~Appender() {
    if (fd_ >= 0) ::close(fd_);
  }
  Appender(const Appender&) = delete;
  Appender& operator=(const Appender&) = delete;
  void Write(const std::string& line) {
    size_t done = 0;
    while (done < line.size()) {
      const ssize_t w = ::write(fd_, line.data() + done, line.size() - done);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) throw std::runtime_error("cannot write " + path_ + ": " + std::strerror(errno));
      done += static_cast<size_t>(w);
    }
    ::fdatasync(fd_);
  }

 private:
  std::string path_;
  int fd_ = -1;
};

}  // namespace

namespace {
double CpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
}  // namespace

std::string BatchManifestText(const RolloutSpec& spec, const BatchOptions& o) {
  return ToJson(ManifestOf(spec, o)).dump(2) + "\n";
}

BatchResult RunBatch(const RolloutSpec& spec, const BatchOptions& o) {
  if (o.count == 0 || o.count > kMaxRuns) {
    throw std::invalid_argument("--count N needs 1 <= N <= " + std::to_string(kMaxRuns) + " (got " +
                                std::to_string(o.count) + ")");
  }
  if (o.shard.count == 0 || o.shard.index >= o.shard.count) {
    throw std::invalid_argument("--shard I/N needs 0 <= I < N (got " + std::to_string(o.shard.index) + "/" +
                                std::to_string(o.shard.count) + ")");
  }
  if (!o.keep_logs.empty() && o.out_dir.empty()) throw std::invalid_argument("keep_logs needs an output directory");
  const auto wall0 = std::chrono::steady_clock::now();
  const double cpu0 = CpuSeconds();
  const Manifest manifest = ManifestOf(spec, o);
  BatchResult result;
  result.columns = manifest.columns;
  std::vector<ResultRow> rows;
  std::unique_ptr<Appender> log;
  if (!o.out_dir.empty()) {
    const fs::path dir(o.out_dir);
    fs::create_directories(dir);
    if (fs::exists(dir / "rollout.json")) {
      const Manifest old = ReadManifest(dir);
      std::string diff = Difference(old, manifest);
      if (diff.empty() && (old.shard.index != o.shard.index || old.shard.count != o.shard.count)) diff = "--shard";
      if (!diff.empty()) {
        throw std::runtime_error(o.out_dir + " holds another batch (" + diff + " differs, see its rollout.json): "
                                 "choose another --out, or delete it to start again");
      }
      log = std::make_unique<Appender>(dir / "runs.jsonl");  // locked before it is read and repaired
      rows = ReadRecords(dir, manifest, true);
    } else {
      if (fs::exists(dir / "runs.jsonl")) {
        throw std::runtime_error(o.out_dir + " has runs.jsonl but no rollout.json: not resuming over it");
      }
      WriteFileAtomically(dir / "rollout.json", BatchManifestText(spec, o));
      log = std::make_unique<Appender>(dir / "runs.jsonl");
    }
  }
  result.resumed = rows.size();
  std::set<uint64_t> done;
  for (const ResultRow& r : rows) done.insert(r.index);
  std::vector<uint64_t> pending;
  uint64_t total = 0;
  for (uint64_t i = o.shard.index; i < o.count; i += o.shard.count) {
    ++total;
    if (!done.count(i)) pending.push_back(i);
  }
  if (!pending.empty()) CheckRunModel(spec, PrepareRun(spec, pending.front()));

  std::mutex mu;  // the log, the rows, the result and the progress
  BatchProgress progress;
  progress.total = total;
  progress.done = progress.resumed = rows.size();
  if (o.progress) o.progress(progress);
  ParallelFor(pending.size(), o.threads, [&](size_t k) {
    const RolloutRun run = PrepareRun(spec, pending[k]);
    std::string logs;
    if (o.keep_logs.count(run.index)) {
      char name[32];
      std::snprintf(name, sizeof(name), "run_%06llu", static_cast<unsigned long long>(run.index));
      logs = (fs::path(o.out_dir) / "logs" / name).string();
    }
    const RunSummary s = RunClosedLoop(run.scenario, logs);
    ResultRow row = MakeRow(spec, run, s);
    std::lock_guard<std::mutex> lock(mu);
    if (log) log->Write(RecordLine(row));
    rows.push_back(std::move(row));
    ++result.ran;
    result.sim_time += run.scenario.base.duration;
    ++progress.done;
    progress.sim_time = result.sim_time;
    progress.elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    if (o.progress) o.progress(progress);
  });

  std::sort(rows.begin(), rows.end(), [](const ResultRow& a, const ResultRow& b) { return a.index < b.index; });
  result.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  result.cpu_time = CpuSeconds() - cpu0;
  if (!o.out_dir.empty()) WriteOutputs(o.out_dir, manifest, rows);
  result.rows = std::move(rows);
  return result;
}

BatchResult MergeBatches(const std::vector<std::string>& dirs, const std::string& out_dir) {
  if (dirs.empty()) throw std::invalid_argument("rollout merge needs at least one directory");
  const fs::path out(out_dir);
  if (fs::exists(out / "rollout.json") || fs::exists(out / "runs.jsonl")) {
    throw std::runtime_error(out_dir + " already holds a batch: merge into a new directory");
  }
  Manifest first = ReadManifest(dirs[0]);
  std::map<uint64_t, ResultRow> all;
  for (const std::string& d : dirs) {
    const Manifest m = ReadManifest(d);
    const std::string diff = Difference(first, m);
    if (!diff.empty()) throw std::runtime_error(d + " is part of another batch than " + dirs[0] + " (" + diff + " differs)");
    for (ResultRow& r : ReadRecords(d, m, false)) {
      auto it = all.find(r.index);
      if (it == all.end()) {
        all.emplace(r.index, std::move(r));
      } else if (std::memcmp(it->second.cells.data(), r.cells.data(), r.cells.size() * sizeof(double)) != 0) {
        throw std::runtime_error("run " + std::to_string(r.index) + " differs between the shards given");
      }
    }
  }
  std::string missing;
  size_t n_missing = 0;
  for (uint64_t i = 0; i < first.count; ++i) {
    if (all.count(i)) continue;
    if (++n_missing <= 10) missing += (missing.empty() ? "" : ", ") + std::to_string(i);
  }
  if (n_missing > 0) {
    throw std::runtime_error("rollout merge: " + std::to_string(n_missing) + " of " + std::to_string(first.count) +
                             " runs are in none of the directories (first: " + missing +
                             "); run or resume the shards that hold them");
  }
  BatchResult result;
  result.columns = first.columns;
  for (auto& [i, r] : all) result.rows.push_back(std::move(r));
  first.shard = {0, 1};
  fs::create_directories(out);
  WriteFileAtomically(out / "rollout.json", ToJson(first).dump(2) + "\n");
  WriteFileAtomically(out / "runs.jsonl", [&](std::ostream& lines) {
    for (const ResultRow& r : result.rows) lines << RecordLine(r);
  });
  WriteOutputs(out, first, result.rows);
  return result;
}

}  // namespace twip::sim
