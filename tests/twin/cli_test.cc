// `twip sim` and `twip bench` from the outside: output format and errors.
#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>

#include <gtest/gtest.h>

#include "../support/shell.h"

namespace {

using Result = twip::testing::CommandResult;
using twip::testing::RunTwip;

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "twip_cli_" + name;
}

TEST(TwipCli, SimWritesTheDocumentedColumns) {
  const std::string csv = TempPath("sim.csv");
  const Result r = RunTwip("sim --duration 0.05 --voltage 1.5,-1 --csv " + csv);
  ASSERT_EQ(r.status, 0) << r.output;
  std::ifstream f(csv);
  std::string header, line;
  std::getline(f, header);
  EXPECT_EQ(header,
            "t,x,y,z,theta,alpha,wheel_R,wheel_L,v_x,v_y,v_z,v_theta,v_alpha,omega_R,omega_L,i_R,i_L,"
            "u_R,u_L");
  int rows = 0;
  std::string last;
  while (std::getline(f, line)) {
    ++rows;
    last = line;
  }
  EXPECT_EQ(rows, 51);  // t = 0 and 50 steps of 1 ms
  EXPECT_NE(last.find(",1.5,-1"), std::string::npos) << last;  // voltages as commanded
}

TEST(TwipCli, BadInputNamesTheFieldAndFails) {
  Result r = RunTwip("sim --voltage 1.5 --csv " + TempPath("x.csv"));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("--voltage"), std::string::npos) << r.output;
  r = RunTwip("sim --model /nonexistent/scene.xml --csv " + TempPath("x.csv"));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("/nonexistent/scene.xml"), std::string::npos) << r.output;
  r = RunTwip("sim --duration -1 --csv " + TempPath("x.csv"));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("--duration"), std::string::npos) << r.output;
  r = RunTwip("sim --keyframe nope --csv " + TempPath("x.csv"));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("--keyframe 'nope'"), std::string::npos) << r.output;
}

// `--out x.csv` also writes the report x.json: with `--problem x.json` that
// would replace the user's problem by the report, so it is refused before
// anything is solved or written (and `trajslice --out` its own input).
TEST(TwipCli, TrajoptRefusesToOverwriteItsInput) {
  const std::string problem = TempPath("traj_problem.json");
  const std::string text = "{\"duration\": 1.0}\n";
  std::ofstream(problem) << text;
  auto content = [](const std::string& path) {
    std::ifstream f(path);
    return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  };
  Result r = RunTwip("trajopt --problem " + problem + " --out " + TempPath("traj_problem.csv"));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("would overwrite"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("traj_problem.json"), std::string::npos) << r.output;
  EXPECT_EQ(content(problem), text);
  r = RunTwip("trajopt --problem " + problem + " --out " + TempPath("t.csv") + " --report " + problem);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("--report"), std::string::npos) << r.output;
  EXPECT_EQ(content(problem), text);
  const std::string csv = TempPath("traj_in.csv");
  std::ofstream(csv) << "t\n";
  r = RunTwip("trajslice --in " + csv + " --out " + csv);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("trajslice: --out"), std::string::npos) << r.output;
  EXPECT_EQ(content(csv), "t\n");
}

TEST(TwipCli, BenchReportsARealTimeFactor) {
  const Result r = RunTwip("bench --seconds 0.5 --repeats 1 --json");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("\"median_realtime_factor\""), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("\"timestep\": 0.001"), std::string::npos) << r.output;
}

}  // namespace

namespace {

// `twip linearize --source mujoco --json` (DESIGN.md contract): the twin's
// full state, its discrete A and B, and its continuous eigenvalues matched to
// the analytic model's; the validate command's exit status follows its checks.
TEST(TwipCli, LinearizeMuJoCoSourceFollowsTheContract) {
  const Result r = RunTwip("linearize --source mujoco --json");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* key : {"\"states\"", "\"inputs\"", "\"A\"", "\"B\"", "\"eigenvalues\"",
                          "\"continuous_eigenvalues\"", "\"matched\"", "\"extra\"", "\"explanation\""}) {
    EXPECT_NE(r.output.find(key), std::string::npos) << key;
  }
  EXPECT_NE(r.output.find("\"v_wheel_L\""), std::string::npos);
  const Result bad = RunTwip("linearize --source mujoco --model g --json");
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.output.find("--model c"), std::string::npos) << bad.output;
}

TEST(TwipCli, ValidatePrintsTheTableAndPasses) {
  const std::string dir = TempPath("validate");
  const Result r = RunTwip("validate --out " + dir);
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("all checks pass"), std::string::npos) << r.output;
  // What twip printed before it started the plot scripts comes before their
  // lines, also into a pipe or a file (its output is flushed first).
  const size_t table = r.output.find("wrote " + dir + "/validation.json");
  const size_t plot = r.output.find(".png");
  ASSERT_NE(table, std::string::npos) << r.output;
  EXPECT_LT(table, plot) << r.output;
  std::ifstream json(dir + "/validation.json");
  EXPECT_TRUE(json.good());
  std::ifstream series(dir + "/switch_off.csv");
  std::string header;
  std::getline(series, header);
  EXPECT_EQ(header, "t,alpha_model,alpha_mujoco,v_d_model,v_d_mujoco,x_model,x_mujoco");
  // The plots are PNG files (their signature), one per time series.
  for (const char* name : {"switch_off", "ground_pulses", "balancing_pulses", "closed_loop_step"}) {
    std::ifstream png(dir + "/" + name + ".png", std::ios::binary);
    char sig[8] = {};
    png.read(sig, 8);
    EXPECT_EQ(std::string(sig + 1, 3), "PNG") << name;
  }
  // The report (scripts/validate_report.py): the checks and every plot.
  std::ifstream report(dir + "/report.md");
  const std::string text((std::istreambuf_iterator<char>(report)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("all checks pass"), std::string::npos) << text;
  for (const char* name : {"switch_off", "ground_pulses", "balancing_pulses", "closed_loop_step"}) {
    EXPECT_NE(text.find(std::string("](") + name + ".png)"), std::string::npos) << name;
  }
}

}  // namespace

// `twip design --check-trajectory`: (5.71) and the static limits of a
// trajectory file; `twip experiment trajectory --write-trajectory` writes one.
TEST(TwipCli, CheckTrajectoryReadsAFileAndNamesBadLines) {
  const std::string traj = TempPath("eight.csv");
  Result r = RunTwip("experiment trajectory --duration 0.5 --write-trajectory " + traj);
  ASSERT_EQ(r.status, 0) << r.output;
  r = RunTwip("design --check-trajectory " + traj);
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("\"required_beta\""), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("\"beta_sufficient\": true"), std::string::npos) << r.output;
  const std::string bad = TempPath("bad_traj.csv");
  std::ofstream(bad) << "# twip trajectory 1\n# dt_s: 0.005\n"
                        "k,t,x_B,y_B,theta,alpha,v_alpha,v_d,v_theta,i_R,i_L,u_R,u_L\n0,0,0\n";
  r = RunTwip("design --check-trajectory " + bad);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find(bad + ":4: expected 13 columns"), std::string::npos) << r.output;
}

// `twip experiment ... --out DIR`: samples, figures of merit and the plots
// like Figs. 5.5/5.6 and 5.8/5.9.
TEST(TwipCli, ExperimentWritesSamplesMetricsAndPlots) {
  const std::string dir = TempPath("experiment");
  for (const std::string& args : {std::string("setpoint --duration 4"),
                                  std::string("trajectory --duration 2")}) {
    const Result r = RunTwip("experiment " + args + " --out " + dir);
    ASSERT_EQ(r.status, 0) << r.output;
    const std::string name = args.substr(0, args.find(' '));
    std::ifstream json(dir + "/" + name + ".json");
    EXPECT_TRUE(json.good()) << name;
    std::ifstream csv(dir + "/" + name + ".csv");
    std::string header;
    std::getline(csv, header);
    EXPECT_EQ(header.rfind("t,x,y,theta,d,", 0), 0u) << header;
    EXPECT_NE(header.find("V_T_dal,eta_L_dal,eta_S_dal,status_dal"), std::string::npos) << header;
    for (const char* plot : {"_states", "_governor"}) {
      std::ifstream png(dir + "/" + name + plot + ".png", std::ios::binary);
      char sig[8] = {};
      png.read(sig, 8);
      EXPECT_EQ(std::string(sig + 1, 3), "PNG") << name << plot;
    }
  }
  const Result bad = RunTwip("experiment setpoint --target 1,2");
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.output.find("--target"), std::string::npos) << bad.output;
}
