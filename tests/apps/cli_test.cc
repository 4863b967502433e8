// The `twip` tool as a hostile or unlucky user meets it: exit statuses
// (README "Exit status and outputs"), options out of range, missing output
// folders, a full disk, duplicate keys, an earlier run's outputs.
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../support/shell.h"

namespace {

namespace fs = std::filesystem;
using Result = twip::testing::CommandResult;
using twip::testing::RunTwip;
using twip::testing::Shell;

constexpr int kBadInput = 1;  // README: exit status 1, bad input
constexpr int kBadModel = 2;  // README: exit status 2, bad model

std::string Temp(const std::string& name) { return ::testing::TempDir() + "twip_apps_" + name; }

bool Has(const Result& r, const std::string& text) { return r.output.find(text) != std::string::npos; }

// A short balancing run (balance_5deg.json's settings): `fields` are added to it.
std::string WriteScenario(const std::string& name, const std::string& fields = "",
                          double duration = 1.0) {
  const std::string path = Temp(name + ".json");
  std::ofstream(path) << R"({"version": 1, "model": ")" << TWIP_MJCF_DIR << R"(/scene.xml", "duration": )"
                      << duration << R"(, "seed": 7, "start": {"alpha_deg": 5}, "mode": "balancing",
  "settle_time": 0.5)" << fields << "}\n";
  return path;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(AppsCli, ParseErrorsAndUnknownCommandsExitWithBadInputAndListTheCommands) {
  Result r = RunTwip("sim --csv " + Temp("x.csv") + " --no-such-option");
  EXPECT_EQ(r.status, kBadInput) << r.output;
  EXPECT_TRUE(Has(r, "--no-such-option")) << r.output;
  r = RunTwip("frobnicate");
  EXPECT_EQ(r.status, kBadInput) << r.output;
  EXPECT_TRUE(Has(r, "unknown command 'frobnicate'")) << r.output;
  EXPECT_TRUE(Has(r, "sim, bench")) << r.output;
  EXPECT_TRUE(Has(r, "rollout")) << r.output;
  r = RunTwip("experiment frobnicate");
  EXPECT_EQ(r.status, kBadInput) << r.output;
  EXPECT_TRUE(Has(r, "its commands: setpoint, trajectory")) << r.output;
  r = RunTwip("");
  EXPECT_EQ(r.status, kBadInput) << r.output;
  EXPECT_TRUE(Has(r, "the commands: sim")) << r.output;
  r = RunTwip("--help");
  EXPECT_EQ(r.status, 0) << r.output;
  r = RunTwip("sim --model /nonexistent/scene.xml --csv " + Temp("x.csv"));
  EXPECT_EQ(r.status, kBadModel) << r.output;
}

// `--csv out/run.csv` on a fresh clone: the folder is made.
TEST(AppsCli, OutputFoldersAreCreatedAndAnUnwritableOneIsRefusedFirst) {
  const std::string dir = Temp("fresh");
  fs::remove_all(dir);
  Result r = RunTwip("sim --duration 0.01 --csv " + dir + "/a/b/run.csv");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir + "/a/b/run.csv"));
  // A file where a folder should be: refused naming the option and the path.
  std::ofstream(dir + "/file") << "x";
  r = RunTwip("sim --duration 0.01 --csv " + dir + "/file/run.csv");
  EXPECT_EQ(r.status, kBadInput) << r.output;
  EXPECT_TRUE(Has(r, "--csv")) << r.output;
  EXPECT_TRUE(Has(r, dir + "/file")) << r.output;
  // `twip trajopt` (built with CasADi) refuses at once, before its solve.
  r = RunTwip("trajopt --problem " + std::string(TWIP_MJCF_DIR) + "/../trajectory/problems/small.json --out " +
              dir + "/file/t.csv");
  EXPECT_EQ(r.status, kBadInput) << r.output;
  EXPECT_TRUE(Has(r, "--out") || Has(r, "unknown command 'trajopt'")) << r.output;
  EXPECT_FALSE(Has(r, " steps of ")) << r.output;  // the first line of the solve
}

TEST(AppsCli, AFullDiskIsAnErrorNamingTheOutput) {
  Result r = Shell("{ " + std::string(TWIP_EXE) + " sim --duration 0.2 --csv - > /dev/full; }");
  EXPECT_EQ(r.status, kBadInput) << r.output;
  EXPECT_TRUE(Has(r, "stdout")) << r.output;
  r = RunTwip("sim --duration 0.2 --csv /dev/full");
  EXPECT_EQ(r.status, kBadInput) << r.output;
  EXPECT_TRUE(Has(r, "/dev/full")) << r.output;
  // `twip run` into a folder on a "disk" that holds 16 blocks per file (the
  // shell's file size limit; SIGXFSZ ignored, so writes fail with EFBIG):
  // the CSVs cannot be written whole, the command fails naming the first,
  // and no summary.json (complete or not) is left.
  const std::string dir = Temp("full_run");
  fs::remove_all(dir);
  const std::string scenario = WriteScenario("full_run");
  r = Shell("trap '' XFSZ; ulimit -f 16; " + std::string(TWIP_EXE) + " run --no-report --scenario " +
            scenario + " --out " + dir);
  EXPECT_EQ(r.status, kBadInput) << r.output;
  EXPECT_TRUE(Has(r, "writing " + dir + "/")) << r.output;
  EXPECT_TRUE(Has(r, ".csv failed")) << r.output;
  EXPECT_FALSE(fs::exists(dir + "/summary.json"));
  // `twip sensors` likewise: its register and packet logs are checked when closed.
  const std::string sensors = Temp("full_sensors");
  fs::remove_all(sensors);
  r = Shell("trap '' XFSZ; ulimit -f 16; " + std::string(TWIP_EXE) + " sensors --scenario " +
            std::string(TWIP_MJCF_DIR) + "/../tests/sensors/scenarios/ground_drive.json --csv " + sensors);
  EXPECT_EQ(r.status, kBadInput) << r.output;
  EXPECT_TRUE(Has(r, "writing " + sensors + "/")) << r.output;
  EXPECT_FALSE(fs::exists(sensors + "/summary.json"));
}

TEST(AppsCli, CountsSeedsAndDurationsOutOfRangeAreRefusedBeforeAnyWork) {
  const std::string scenario = WriteScenario("counts");
  const std::string out = " --out " + Temp("counts_out");
  struct Case {
    std::string args, expect;
  };
  for (const Case& c : {
           Case{"rollout --scenario " + scenario + " --count -5" + out, "--count"},
           Case{"rollout --scenario " + scenario + " --count 18446744073709551611" + out, "--count"},
           Case{"rollout --scenario " + scenario + " --count 2 --shard 1/-2" + out, "--shard"},
           Case{"rollout --scenario " + scenario + " --count 2 --keep-logs 0-18446744073709551615" + out,
                "--keep-logs"},
           Case{"rollout replay --scenario " + scenario + " --run -1" + out, "--run"},
           Case{"run --scenario " + scenario + " --seed -5" + out, "--seed"},
           Case{"run --scenario " + scenario + " --seed 9223372036854775808" + out, "--seed"},
           Case{"run --scenario " + scenario + " --duration -1" + out, "--duration"},
           Case{"run --scenario " + scenario + " --duration 0" + out, "--duration"},
           Case{"run --scenario " + scenario + " --duration nan" + out, "--duration"},
       }) {
    const Result r = RunTwip(c.args);
    EXPECT_EQ(r.status, kBadInput) << c.args << "\n" << r.output;
    EXPECT_TRUE(Has(r, c.expect)) << c.args << "\n" << r.output;
  }
  // The largest seed is taken as it is.
  const std::string dir = Temp("seed_max");
  const Result r = RunTwip("run --no-report --scenario " + scenario + " --seed 9223372036854775807 --out " + dir);
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(ReadFile(dir + "/summary.json"));
  EXPECT_EQ(j["seeds"]["master"].get<uint64_t>(), 9223372036854775807ull);
}

TEST(AppsCli, ScenarioErrorsNameTheField) {
  struct Case {
    std::string text, expect;
  };
  const std::string model = std::string(R"("model": ")") + TWIP_MJCF_DIR + R"(/scene.xml")";
  for (const Case& c : {
           Case{"{" + model + R"(, "duration": 2, "duration": 3})", "field 'duration' is given twice"},
           Case{"{" + model + R"(, "duration": 2, "tracker": {"latency": 0.01, "latency": 0.02}})",
                "field 'tracker.latency' is given twice"},
           Case{"{" + model + R"(, "duration": 3, "tracker": {"sample_time": 1e-6}})",
                "field 'tracker.sample_time' must lie in [0.001, 1] s"},
           Case{"{" + model + R"(, "duration": 3, "link": {"baud": 1}})", "field 'link.baud' must lie in"},
           Case{"{" + model + R"(, "duration": 3, "settle_time": 3})", "field 'settle_time' leaves 0 s"},
           Case{"{" + model + R"(, "duration": 3, "setpoint": []})", "field 'setpoint' is not known here"},
       }) {
    const std::string path = Temp("bad.json");
    std::ofstream(path) << c.text;
    const Result r = RunTwip("run --scenario " + path + " --out " + Temp("bad_out"));
    EXPECT_EQ(r.status, kBadInput) << c.text << "\n" << r.output;
    EXPECT_TRUE(Has(r, path + ": " + c.expect)) << c.text << "\n" << r.output;
  }
  // The unknown-field message lists what `twip run` reads, not the open-loop input.
  std::ofstream(Temp("bad.json")) << "{" + model + R"(, "duration": 3, "setpoint": []})";
  const Result r = RunTwip("run --scenario " + Temp("bad.json") + " --out " + Temp("bad_out"));
  for (const char* field : {"setpoints", "mode", "pushes", "settle_time", "firmware", "trajectory",
                            "estimator_weights", "tracker", "link", "duration"}) {
    EXPECT_TRUE(Has(r, std::string(field))) << field << "\n" << r.output;
  }
  EXPECT_FALSE(Has(r, "input")) << r.output;
}

// An earlier run's outputs do not stay beside the new run's; the user's own
// files do. A run with its report, then one whose model fails to load (so it
// stops right after preparing the folder): what is left is the user's.
TEST(AppsCli, RunRemovesAnEarlierRunsOutputsOnly) {
  const std::string dir = Temp("rerun");
  fs::remove_all(dir);
  Result r = RunTwip("run --scenario " + WriteScenario("rerun") + " --out " + dir);
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_TRUE(fs::exists(dir + "/report.md")) << r.output;
  std::ofstream(dir + "/notes.txt") << "mine\n";
  std::ofstream(dir + "/plots/mine.png") << "mine\n";
  std::ofstream(dir + "/run.mp4") << "an earlier run's video\n";
  std::ofstream(Temp("broken.xml")) << "<mujoco><worldbody><body/></worldbody></mujoco>\n";
  const std::string broken = Temp("broken_run.json");
  std::ofstream(broken) << R"({"model": ")" << Temp("broken.xml") << R"(", "duration": 1})";
  r = RunTwip("run --no-report --scenario " + broken + " --out " + dir);
  EXPECT_EQ(r.status, kBadModel) << r.output;
  std::set<std::string> left;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) left.insert(fs::relative(e.path(), dir).string());
  }
  EXPECT_EQ(left, (std::set<std::string>{"notes.txt", "plots/mine.png"}));
  // A run over it again: its outputs, the user's files, no temporary file.
  r = RunTwip("run --no-report --scenario " + WriteScenario("rerun") + " --out " + dir);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir + "/summary.json"));
  EXPECT_TRUE(fs::exists(dir + "/notes.txt"));
  for (const auto& e : fs::directory_iterator(dir)) {
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
  }
}

// The progress line (apps/progress.h) of the long commands: on a terminal
// (script(1) gives the command one), not in a pipe, not with CI set. The
// piped output has no byte of it: no carriage return, no "elapsed".
TEST(AppsCli, ProgressShowsOnATerminalOnlyNeverInAPipeOrUnderCI) {
  const std::string scenario = WriteScenario("progress");  // 1 s
  const std::string out = Temp("progress");
  fs::remove_all(out);
  const std::vector<std::string> commands = {
      "run --no-report --scenario " + scenario + " --out " + out + "/run",
      "render --duration 0.2 --width 64 --height 48 --fps 10 --out " + out + "/render",
      "render --run " + out + "/run --width 64 --height 48 --fps 10 --out " + out + "/render_run",
      "rollout --scenario " + scenario + " --count 2 --threads 1 --out " + out + "/rollout",
      "clock --scenario " + scenario + " --variants noisy --no-plots --out " + out + "/clock",
      "tune --scenario " + scenario + " --robots 1 --iterations 0 --out " + out + "/tune"};
  for (const std::string& c : commands) {
    const Result r = RunTwip(c);
    ASSERT_EQ(r.status, 0) << c << "\n" << r.output;
    EXPECT_EQ(r.output.find('\r'), std::string::npos) << c << "\n" << r.output;
    EXPECT_FALSE(Has(r, "elapsed")) << c << "\n" << r.output;
  }
  // On a terminal: the line with its estimate; with CI set: none.
  const std::string run = std::string(TWIP_EXE) + " run --no-report --scenario " + scenario + " --out " + out + "/tty";
  Result r = Shell("env -u CI script -qec '" + run + "' /dev/null");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(Has(r, "twip run [")) << r.output;
  EXPECT_TRUE(Has(r, "/1 s, ")) << r.output;
  EXPECT_TRUE(Has(r, " left")) << r.output;
  r = Shell("env CI=true script -qec '" + run + "' /dev/null");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_FALSE(Has(r, "elapsed")) << r.output;
}

}  // namespace
