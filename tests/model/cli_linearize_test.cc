// The `twip linearize` contract (docs/model.md), run through the real binary.
#include <gtest/gtest.h>

#include "../support/shell.h"
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace {

// `twip <args>`: its exit code and stdout (stderr discarded).
twip::testing::CommandResult Twip(const std::string& args) {
  return twip::testing::RunTwip(args, twip::testing::Stderr::kDiscard);
}

nlohmann::json Linearize(const std::string& args) {
  const auto [out, rc] = Twip("linearize " + args + " --json");
  EXPECT_EQ(rc, 0) << args;
  return nlohmann::json::parse(out);
}

// One system object: states/inputs names, A n x n, B n x m, n eigenvalues [re, im].
void ExpectShape(const nlohmann::json& s, const std::vector<std::string>& states,
                 const std::vector<std::string>& inputs) {
  EXPECT_EQ(s["states"].get<std::vector<std::string>>(), states);
  EXPECT_EQ(s["inputs"].get<std::vector<std::string>>(), inputs);
  ASSERT_EQ(s["A"].size(), states.size());
  for (const auto& row : s["A"]) EXPECT_EQ(row.size(), states.size());
  ASSERT_EQ(s["B"].size(), states.size());
  for (const auto& row : s["B"]) EXPECT_EQ(row.size(), inputs.size());
  ASSERT_EQ(s["eigenvalues"].size(), states.size());
  for (const auto& e : s["eigenvalues"]) EXPECT_EQ(e.size(), 2u);
}

// `list` is a JSON list of [re, im].
bool HasRealEigenvalue(const nlohmann::json& list, double re, double tol) {
  for (const auto& e : list)
    if (std::abs(e[0].get<double>() - re) <= tol && e[1].get<double>() == 0.0) return true;
  return false;
}

constexpr double kTable32HalfDigit = 0.005;  // Table 3.2 prints two decimals

TEST(CliLinearizeTest, CoupledModelsFollowTheContract) {
  const auto c = Linearize("--model c");
  ExpectShape(c, {"d", "theta", "alpha", "v_alpha", "v_d", "v_theta", "i_R", "i_L"},
              {"u_R", "u_L"});
  EXPECT_TRUE(HasRealEigenvalue(c["eigenvalues"], -3721.14, kTable32HalfDigit));
  EXPECT_TRUE(HasRealEigenvalue(c["eigenvalues"], 7.53, kTable32HalfDigit));
  ExpectShape(Linearize("--model n"), {"d", "theta", "alpha", "v_alpha", "v_d", "v_theta"},
              {"u_R", "u_L"});
  const auto g = Linearize("--model g");
  ExpectShape(g, {"d", "theta", "v_d", "v_theta"}, {"u_R", "u_L"});
  EXPECT_TRUE(HasRealEigenvalue(g["eigenvalues"], -26.41, kTable32HalfDigit));
}

TEST(CliLinearizeTest, DecoupledModelsFollowTheContract) {
  const auto c = Linearize("--model c --decoupled");
  ExpectShape(c["forward"], {"d", "alpha", "v_d", "v_alpha", "i_Fw"}, {"u_Fw"});
  ExpectShape(c["heading"], {"theta", "v_theta", "i_He"}, {"u_He"});
  EXPECT_TRUE(HasRealEigenvalue(c["forward"]["eigenvalues"], -3720.62, kTable32HalfDigit));
  EXPECT_TRUE(HasRealEigenvalue(c["heading"]["eigenvalues"], -30.70, kTable32HalfDigit));
  EXPECT_NEAR(c["forward"]["flat_output_l_O"].get<double>(), 0.0644, 0.00005);  // (3.130)
  const auto n = Linearize("--model n --decoupled");
  ExpectShape(n["forward"], {"d", "alpha", "v_d", "v_alpha"}, {"u_Fw"});
  ExpectShape(n["heading"], {"theta", "v_theta"}, {"u_He"});
  const auto g = Linearize("--model g --decoupled");
  ExpectShape(g["forward"], {"d", "v_d"}, {"u_Fw"});
  ExpectShape(g["heading"], {"theta", "v_theta"}, {"u_He"});
}

TEST(CliLinearizeTest, DiscreteGivesZeroOrderHoldEigenvalues) {
  const auto d = Linearize("--model c --decoupled --discrete 0.005");
  EXPECT_EQ(d["forward"]["dt"].get<double>(), 0.005);
  // exp(7.53178 * 0.005) for the unstable tilt mode; 1 for the integrator.
  EXPECT_TRUE(HasRealEigenvalue(d["forward"]["eigenvalues"], std::exp(7.531782 * 0.005), 1e-6));
  EXPECT_TRUE(HasRealEigenvalue(d["forward"]["eigenvalues"], 1.0, 1e-9));
  EXPECT_TRUE(
      HasRealEigenvalue(d["forward"]["continuous_eigenvalues"], -3720.62, kTable32HalfDigit));
}

TEST(CliLinearizeTest, BadArgumentsFail) {
  EXPECT_NE(Twip("linearize --model x --json").status, 0);
  EXPECT_NE(Twip("linearize --model c --discrete -1 --json").status, 0);
  EXPECT_NE(Twip("linearize --source nonexistent --json").status, 0);
}

}  // namespace
