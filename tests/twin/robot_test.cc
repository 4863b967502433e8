// The robot parameter table (sim/robot.h): every parameter reaches the
// compiled model and comes back from it, the nominal robot is the analytic
// model's Table A.1, a scenario's "robot" section is checked, runs with it
// and is recorded in summary.json, and rollouts draw around it.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "model/params.h"
#include "sim/robot.h"
#include "sim/rollout.h"
#include "sim/run.h"
#include "sim/scenario.h"
#include "sim/twin.h"
#include "tests/support/shell.h"
#include "tests/twin/mujoco_fixture.h"

namespace twip::testing {
namespace {

using nlohmann::json;

class RobotTest : public MuJoCoTest {};

std::string Scene() { return std::string(TWIP_MJCF_DIR) + "/scene.xml"; }

// The nominal robot of mjcf/scene.xml is the analytic model's (Table A.1 of
// model/params.h): two routes to the same numbers.
TEST_F(RobotTest, NominalRobotIsTheAnalyticModelsTableA1) {
  const sim::RobotValues v = sim::RobotValuesOf(sim::FileMjcfTargets(Scene()));
  EXPECT_EQ(v.size(), sim::RobotParameters().size());  // the twin's MJCF has every one
  const model::Params got = sim::AnalyticParams(v), want;
  auto same = [](double a, double b) { return a == b; };  // to the bit: the nominal is Table A.1
  EXPECT_PRED2(same, got.m_B, want.m_B);
  EXPECT_PRED2(same, got.l_B, want.l_B);
  EXPECT_PRED2(same, got.I_Bxx, want.I_Bxx);
  EXPECT_PRED2(same, got.I_Byy, want.I_Byy);
  EXPECT_PRED2(same, got.I_Bzz, want.I_Bzz);
  EXPECT_PRED2(same, got.m_W, want.m_W);
  EXPECT_PRED2(same, got.I_Wxx, want.I_Wxx);
  EXPECT_PRED2(same, got.I_Wyy, want.I_Wyy);
  EXPECT_PRED2(same, got.I_Wzz, want.I_Wzz);
  EXPECT_PRED2(same, got.r_W, want.r_W);
  EXPECT_PRED2(same, got.d_V, want.d_V);
  EXPECT_PRED2(same, got.d_C, want.d_C);
  EXPECT_PRED2(same, got.d_0, want.d_0);
  EXPECT_PRED2(same, got.R_M, want.R_M);
  EXPECT_PRED2(same, got.k_M, want.k_M);
  EXPECT_PRED2(same, got.k_E, want.k_E);
  EXPECT_PRED2(same, got.L_M, want.L_M);
  EXPECT_PRED2(same, got.n_WM, want.n_WM);
  EXPECT_PRED2(same, got.n_WG, want.n_WG);
  EXPECT_PRED2(same, got.u_battery, want.u_battery);
  EXPECT_PRED2(same, got.i_max, want.i_max);
}

// A gear ratio reaches the plugin and both tendons: the wheel's entry of
// MuJoCo's mass matrix (relative to the body, at rest upright) is
// I_Wyy + I_M n_WM^2 + I_G n_WG^2 (3.31) with the new ratios, on one side
// only, and the analytic model takes the mean of the two sides.
TEST_F(RobotTest, GearRatioReachesThePluginAndTheRotorAndGearTendons) {
  const model::Params p;
  const double n = 0.8 * p.n_WM;
  const double n_WG = p.n_WG * std::sqrt(0.8);
  sim::Twin twin(sim::LoadRobotVariant(Scene(), sim::RobotVariant(Scene(), {{"motor_R.gear", n}})), "geared");
  const mjModel* m = twin.model();
  mjData* d = twin.data();
  mj_forward(m, d);
  const sim::TwipLayout& L = twin.layout();
  std::vector<mjtNum> full(m->nv * m->nv);
  mj_fullM(m, d, full.data());
  auto M = [&](int qpos) { return full[qpos * m->nv + qpos]; };  // all joints scalar: dof = qpos address
  EXPECT_NEAR(M(L.wheel_R), p.I_Wyy + p.I_M * n * n + p.I_G * n_WG * n_WG, 1e-12 * M(L.wheel_R));
  EXPECT_NEAR(M(L.wheel_L), p.I_Wyy + p.I_M * p.n_WM * p.n_WM + p.I_G * p.n_WG * p.n_WG, 1e-12 * M(L.wheel_L));
  EXPECT_EQ(std::stod(mj_getPluginConfig(m, m->actuator_plugin[L.motor_R], "gear")), n);
  const sim::RobotValues v = sim::RobotValuesOf(sim::ReadMjcfTargets(m, "geared"));
  EXPECT_EQ(v.at("motor_R.gear"), n);
  const model::Params a = sim::AnalyticParams(v);
  EXPECT_DOUBLE_EQ(a.n_WM, 0.9 * p.n_WM);
  EXPECT_DOUBLE_EQ(a.n_WG, p.n_WG * std::sqrt(0.9));
}

// Each parameter set 10 % off nominal on its own: the variant compiles (the
// motors' damping follows their new constants), has the targets it was made
// for, and reads back the value asked for while every other stays nominal.
TEST_F(RobotTest, EveryParameterReachesTheModelAndComesBack) {
  const sim::MjcfTargets& file = sim::FileMjcfTargets(Scene());
  const sim::RobotValues nominal = sim::RobotValuesOf(file);
  for (const sim::RobotParameter& p : sim::RobotParameters()) {
    SCOPED_TRACE(p.name);
    const double x0 = nominal.at(p.name);
    const double v = x0 == 0 ? 1e-3 : 1.1 * x0;
    const sim::MjcfTargets want = sim::ApplyRobot(file, {{p.name, v}});
    const sim::MjcfTargets variant = sim::RobotVariant(Scene(), {{p.name, v}});
    EXPECT_FALSE(variant.empty());
    EXPECT_EQ(variant, sim::ChangedTargets(file, want));
    sim::Loaded l = sim::LoadRobotVariant(Scene(), variant);
    EXPECT_EQ(sim::ReadMjcfTargets(l.model.get(), p.name), want);
    const sim::RobotValues got = sim::RobotValuesOf(sim::ReadMjcfTargets(l.model.get(), p.name));
    for (const auto& [name, value] : got) {
      EXPECT_EQ(value, name == p.name ? v : nominal.at(name)) << name;
    }
  }
}

TEST_F(RobotTest, SectionIsCheckedNamingTheField) {
  auto error = [](const std::string& text) {
    try {
      sim::ParseRobotSection(json::parse(text), "robot.json");
    } catch (const sim::ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_TRUE(std::regex_search(error(R"({"body.mass": 2000})"),
                                std::regex("robot.json.*'robot.body.mass'.*\\(0, 100\\] kg.*2000")))
      << error(R"({"body.mass": 2000})");
  EXPECT_TRUE(std::regex_search(error(R"({"body.mass": 0})"), std::regex("'robot.body.mass'")));
  EXPECT_TRUE(std::regex_search(error(R"({"body.mas": 0.3})"),
                                std::regex("'robot.body.mas'.*not a robot parameter.*known: body.mass")));
  EXPECT_TRUE(std::regex_search(error(R"({"friction.coulomb": "a lot"})"),
                                std::regex("'robot.friction.coulomb'.*must be a number")));
  EXPECT_TRUE(std::regex_search(error(R"([1, 2])"), std::regex("'robot' must be an object")));
  EXPECT_EQ(error(R"({"body.mass": 0.308, "motor_L.resistance": 1.6})"), "");
}

std::string BalanceScenario(double duration, const std::string& robot) {
  std::ifstream f(std::string(TWIP_MJCF_DIR) + "/../scenarios/balance_5deg.json");
  json j = json::parse(f);
  j["duration"] = duration;
  j["settle_time"] = 1.0;
  if (!robot.empty()) j["robot"] = json::parse(robot);
  return j.dump();
}

// `twip run` with a heavier body: the twin runs it, summary.json records
// every parameter's value with the one set, and it still balances.
TEST_F(RobotTest, RunWithARobotSectionRecordsItsValues) {
  const std::string dir = ::testing::TempDir() + "/robot_run";
  std::filesystem::remove_all(dir);
  const sim::RunScenario rs = sim::ParseRunScenario(BalanceScenario(3, R"({"body.mass": 0.308})"),
                                                    "heavy.json", Scene(), TWIP_MJCF_DIR);
  ASSERT_EQ(rs.variant, (sim::MjcfTargets{{"body.mass", {0.308}}}));
  const sim::RunSummary s = sim::RunClosedLoop(rs, dir);
  EXPECT_FALSE(s.fell);
  std::ifstream in(dir + "/summary.json");
  const json j = json::parse(in);
  const sim::RobotValues nominal = sim::RobotValuesOf(sim::FileMjcfTargets(Scene()));
  ASSERT_EQ(j["robot"].size(), nominal.size());
  for (const auto& [name, value] : nominal) {
    EXPECT_EQ(j["robot"][name].get<double>(), name == "body.mass" ? 0.308 : value) << name;
  }
  std::filesystem::remove_all(dir);
}

// A rollout draws around the scenario's robot, not the file's.
TEST_F(RobotTest, RolloutDrawsAroundTheScenariosRobot) {
  const sim::RolloutSpec spec = sim::ParseRolloutSpec(BalanceScenario(2, R"({"body.mass": 0.308})"),
                                                      "heavy.json", Scene(), TWIP_MJCF_DIR);
  bool found = false;
  for (const sim::RandomParameter& p : spec.parameters) {
    if (p.name != "body.mass") continue;
    found = true;
    EXPECT_EQ(p.nominal, 0.308);
  }
  EXPECT_TRUE(found);
  const sim::RolloutRun run = sim::PrepareRun(spec, 3);
  sim::Loaded l = sim::LoadRobotVariant(Scene(), run.scenario.variant);
  const double mass = sim::RobotValuesOf(sim::ReadMjcfTargets(l.model.get(), "run 3")).at("body.mass");
  EXPECT_NE(mass, 0.308);
  EXPECT_LE(std::abs(mass / 0.308 - 1), 0.05);  // the default spread, 5 % around 0.308 kg
}

// `twip robot` prints the library's values; `twip run` refuses an
// out-of-range value naming the field and its range (exit 1, bad input).
TEST_F(RobotTest, CommandLineShowsAndChecksTheTable) {
  const sim::RobotValues nominal = sim::RobotValuesOf(sim::FileMjcfTargets(Scene()));
  CommandResult r = RunTwip("robot --json", Stderr::kDiscard);
  ASSERT_EQ(r.status, 0) << r.output;
  json j = json::parse(r.output);
  ASSERT_EQ(j.size(), nominal.size());
  for (const auto& [name, value] : nominal) EXPECT_EQ(j[name]["value"].get<double>(), value) << name;

  const std::string file = ::testing::TempDir() + "/robot_heavy.json";
  std::ofstream(file) << BalanceScenario(2, R"({"body.mass": 0.308})");
  r = RunTwip("robot --json --scenario " + file, Stderr::kDiscard);
  ASSERT_EQ(r.status, 0) << r.output;
  j = json::parse(r.output);
  EXPECT_EQ(j["body.mass"]["value"].get<double>(), 0.308);
  EXPECT_EQ(j["body.inertia_yy"]["value"].get<double>(), nominal.at("body.inertia_yy"));

  std::ofstream(file) << BalanceScenario(2, R"({"body.mass": 2000})");
  r = RunTwip("run --no-report --scenario " + file + " --out " + ::testing::TempDir() + "/robot_bad");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_TRUE(std::regex_search(r.output, std::regex("robot_heavy.json.*'robot.body.mass'.*\\(0, 100\\] kg")))
      << r.output;
  std::filesystem::remove(file);
}

// docs/robot.md's table names every parameter of the table, with its unit
// and the nominal value of mjcf/scene.xml (9 digits), and nothing else.
TEST_F(RobotTest, DocsTableIsTheTable) {
  std::ifstream f(std::string(TWIP_MJCF_DIR) + "/../docs/robot.md");
  ASSERT_TRUE(f) << "docs/robot.md";
  const sim::RobotValues nominal = sim::RobotValuesOf(sim::FileMjcfTargets(Scene()));
  const std::regex row("^\\| `([a-z_RL.]+)` \\| ([^|]+) \\| ([^|]+) \\|");
  std::set<std::string> seen;
  std::string line;
  while (std::getline(f, line)) {
    std::smatch m;
    if (!std::regex_search(line, m, row) || !sim::FindRobotParameter(m[1])) continue;
    const sim::RobotParameter& p = *sim::FindRobotParameter(m[1]);
    if (!seen.insert(p.name).second) continue;  // the second table names groups, not values
    EXPECT_EQ(std::string(m[2]), p.unit) << p.name;
    const double v = std::stod(m[3]);
    EXPECT_NEAR(v, nominal.at(p.name), 1e-8 * std::abs(nominal.at(p.name))) << p.name;
  }
  EXPECT_EQ(seen.size(), sim::RobotParameters().size());
}

}  // namespace
}  // namespace twip::testing
