// `twip sim`, `twip bench`, `twip linearize --source mujoco` and the
// others from the outside: output format, numbers against the library's,
// and errors.
#include <algorithm>
#include <complex>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../support/shell.h"
#include "model/linearize.h"
#include "sim/load.h"
#include "sim/mujoco_linearize.h"
#include "sim/robot.h"
#include "sim/twin.h"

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

// The JSON of `twip bench` is consistent in itself and with the scene: the
// scene's step, the simulated time asked for, the median one of the
// repeats' ratios, the step time the median's, one thread.
TEST(TwipCli, BenchReportsARealTimeFactor) {
  const Result r = RunTwip("bench --seconds 0.5 --repeats 3 --json", twip::testing::Stderr::kDiscard);
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output);
  twip::sim::Twin twin(std::string(TWIP_MJCF_DIR) + "/scene.xml");
  EXPECT_EQ(j["timestep"].get<double>(), twin.timestep());
  EXPECT_EQ(j["timestep"].get<double>(), 0.001);
  EXPECT_EQ(j["simulated_s"].get<double>(), 0.5);
  EXPECT_EQ(j["threads"].get<int>(), 1);
  std::vector<double> ratios = j["ratios"].get<std::vector<double>>();
  ASSERT_EQ(ratios.size(), 3u);
  for (double q : ratios) EXPECT_GT(q, 0.0);
  std::sort(ratios.begin(), ratios.end());
  const double median = j["median_realtime_factor"].get<double>();
  EXPECT_EQ(median, ratios[1]);
  EXPECT_NEAR(j["median_step_us"].get<double>(), 1e6 * twin.timestep() / median,
              1e-12 * j["median_step_us"].get<double>());
}

}  // namespace

namespace {

// `twip linearize --source mujoco --json` (docs/model.md contract): the twin's
// full state, its discrete A and B, and its continuous eigenvalues matched to
// the analytic model's: the numbers of sim::LinearizeTwin on the same model
// (the scene with linear friction, Section 3.3.1), the analytic ones of
// model::LinearizeUpright, and the 1 ms step's figures of docs/validation.md.
TEST(TwipCli, LinearizeMuJoCoSourceFollowsTheContract) {
  const Result r = RunTwip("linearize --source mujoco --json", twip::testing::Stderr::kDiscard);
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output);
  const std::string scene = std::string(TWIP_MJCF_DIR) + "/scene.xml";
  twip::sim::Twin twin(twip::sim::LoadRobotVariant(scene, twip::sim::RobotVariant(scene, {{"friction.coulomb", 0}})),
                       "scene.xml (linear friction)");
  const twip::sim::TwinLinearization lin = twip::sim::LinearizeTwin(twin);
  EXPECT_EQ(j["states"].get<std::vector<std::string>>(), lin.states);
  EXPECT_EQ(j["inputs"].get<std::vector<std::string>>(), lin.inputs);
  EXPECT_NE(std::find(lin.states.begin(), lin.states.end(), "v_wheel_L"), lin.states.end());
  EXPECT_EQ(j["physics_dt"].get<double>(), lin.dt);
  EXPECT_EQ(j["z_equilibrium"].get<double>(), lin.z_equilibrium);
  ASSERT_EQ(j["A"].size(), static_cast<size_t>(lin.A.rows()));
  ASSERT_EQ(j["B"].size(), static_cast<size_t>(lin.B.rows()));
  for (int i = 0; i < lin.A.rows(); ++i) {
    for (int k = 0; k < lin.A.cols(); ++k) EXPECT_EQ(j["A"][i][k].get<double>(), lin.A(i, k)) << i << "," << k;
    for (int k = 0; k < lin.B.cols(); ++k) EXPECT_EQ(j["B"][i][k].get<double>(), lin.B(i, k)) << i << "," << k;
  }
  ASSERT_EQ(j["continuous_eigenvalues"].size(), static_cast<size_t>(lin.eigenvalues.size()));
  for (int i = 0; i < lin.eigenvalues.size(); ++i) {
    EXPECT_EQ(j["continuous_eigenvalues"][i][0].get<double>(), lin.eigenvalues[i].real()) << i;
    EXPECT_EQ(j["continuous_eigenvalues"][i][1].get<double>(), lin.eigenvalues[i].imag()) << i;
  }
  // The matched modes: the analytic ones are the decoupled c-model's, each
  // against the twin's nearest of its subsystem.
  const twip::model::LinearSystem c =
      twip::model::LinearizeUpright(twip::model::ModelKind::kC, twip::model::Params{});
  const twip::model::DecoupledSystem dec = twip::model::Decouple(twip::model::ModelKind::kC, c);
  const Eigen::VectorXcd fw = twip::model::Eigenvalues(dec.forward.A);
  const Eigen::VectorXcd he = twip::model::Eigenvalues(dec.heading.A);
  ASSERT_EQ(j["matched"].size(), static_cast<size_t>(fw.size() + he.size()));
  // docs/validation.md at the 1 ms step, to its printed digits: currents,
  // velocities and the balancing pair (the integrators at 0).
  const std::vector<std::pair<double, double>> expected = {
      {-3667.6, 0.05}, {-3669.0, 0.05}, {-31.61, 0.005}, {-30.74, 0.005}, {-7.2100, 0.00005},
      {7.5325, 0.00005}};
  for (const auto& [value, half_digit] : expected) {
    bool found = false;
    for (const auto& m : j["matched"]) {
      const double re = m["mujoco"][0].get<double>();
      if (std::abs(re - value) <= half_digit) found = true;
    }
    EXPECT_TRUE(found) << "no matched twin eigenvalue at " << value;
  }
  for (const auto& m : j["matched"]) {
    const std::complex<double> a(m["analytic"][0].get<double>(), m["analytic"][1].get<double>());
    const Eigen::VectorXcd& sub = m["subsystem"].get<std::string>().rfind("forward", 0) == 0 ? fw : he;
    double nearest = 1e300;
    for (int i = 0; i < sub.size(); ++i) nearest = std::min(nearest, std::abs(sub[i] - a));
    EXPECT_LT(nearest, 1e-9 * (1 + std::abs(a))) << m.dump();
    // Within the cross-validation's 2 % at the 1 ms step, the current modes 1.4 % (docs/validation.md).
    EXPECT_LT(m["error"].get<double>(), 0.02) << m.dump();
  }
  // Extra modes: the 16 states less the c-model's 8, each explained.
  EXPECT_EQ(j["extra"].size(), lin.states.size() - j["matched"].size());
  for (const auto& e : j["extra"]) EXPECT_FALSE(e["explanation"].get<std::string>().empty());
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
