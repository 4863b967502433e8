// The MJCF model loads, carries Table A.1, and bad plugin attributes fail the
// load with a message that names the attribute.
#include <cmath>
#include <cstring>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "model/params.h"
#include "plugins/dc_motor.h"
#include "plugins/motor_circuit.h"
#include "plugins/register.h"
#include "sim/twin.h"
#include "tests/twin/mujoco_fixture.h"

namespace twip::testing {
namespace {

std::string ReadFile(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

class LoadTest : public MuJoCoTest {};

TEST_F(LoadTest, SceneLoadsWithNamedParts) {
  sim::Twin twin(Mjcf("scene.xml"));
  const mjModel* m = twin.model();
  EXPECT_EQ(m->nu, 2);
  EXPECT_EQ(m->na, 2);
  EXPECT_EQ(m->nv, 7);
  // The wheel joints carry the motors' implicit back-EMF damping for the
  // scene's step, n^2 k_E k_M / R times the ramp's mean factor, and nothing else does.
  const model::Params p;
  const double b = p.n_WM * p.n_WM * p.k_E * p.k_M / p.R_M *
                   plugins::BackEmfRampFactors(p.L_M / p.R_M, m->opt.timestep).mean;
  for (int v = 0; v < m->nv; ++v) {
    const bool wheel = v == twin.layout().wheel_R || v == twin.layout().wheel_L;
    EXPECT_NEAR(m->dof_damping[v], wheel ? b : 0.0, 1e-12) << "dof " << v;
  }
  // A new step gets its own damping.
  twin.SetTimestep(2.5e-3);
  EXPECT_NEAR(m->dof_damping[twin.layout().wheel_R],
              b / plugins::BackEmfRampFactors(p.L_M / p.R_M, 1e-3).mean *
                  plugins::BackEmfRampFactors(p.L_M / p.R_M, 2.5e-3).mean,
              1e-12);
  ExpectNoDataWarnings(twin.data());
}

// The MJCF is the twin: MuJoCo's plain C API, with only the plugin library
// registered, runs the scenes as the twin does, to the bit (2 s at 1.5 V,
// and the 2.5 ms scene). Nothing is added to the model after it compiles.
TEST_F(LoadTest, PlainMuJoCoRunsTheScenesAsTheTwinDoes) {
  for (const char* scene : {"scene.xml", "scene_fast.xml"}) {
    SCOPED_TRACE(scene);
    plugins::RegisterPlugins();
    char error[1000] = "";
    mjModel* m = mj_loadXML(Mjcf(scene).c_str(), nullptr, error, sizeof error);
    ASSERT_NE(m, nullptr) << error;
    mjData* d = mj_makeData(m);
    ASSERT_NE(d, nullptr);
    sim::Twin twin(Mjcf(scene));
    ASSERT_EQ(twin.model()->nq, m->nq);
    ASSERT_EQ(twin.model()->nsensordata, m->nsensordata);
    for (int v = 0; v < m->nv; ++v) EXPECT_EQ(twin.model()->dof_damping[v], m->dof_damping[v]);
    mj_forward(m, d);
    twin.SetVoltages(1.5, 1.5);
    d->ctrl[twin.layout().motor_R] = 1.5;
    d->ctrl[twin.layout().motor_L] = 1.5;
    const int steps = static_cast<int>(std::lround(2.0 / m->opt.timestep));
    for (int k = 0; k < steps; ++k) {
      mj_step(m, d);
      twin.Step();
    }
    const mjData* t = twin.data();
    EXPECT_EQ(t->time, d->time);
    EXPECT_GT(d->qpos[twin.layout().x], 0.1);  // it drove
    auto same = [](const mjtNum* a, const mjtNum* b, int n) {
      return std::memcmp(a, b, sizeof(mjtNum) * n) == 0;
    };
    EXPECT_TRUE(same(t->qpos, d->qpos, m->nq));
    EXPECT_TRUE(same(t->qvel, d->qvel, m->nv));
    EXPECT_TRUE(same(t->act, d->act, m->na));
    EXPECT_TRUE(same(t->sensordata, d->sensordata, m->nsensordata));
    mj_deleteData(d);
    mj_deleteModel(m);
  }
}

// A model the plugin was not given the damping for is refused when its data
// is made, naming the joint and the value; 0 (explicit coupling) is accepted.
TEST_F(LoadTest, MotorJointDampingMustFitTheTimestep) {
  plugins::RegisterPlugins();
  char error[1000] = "";
  mjModel* m = mj_loadXML(Mjcf("scene.xml").c_str(), nullptr, error, sizeof error);
  ASSERT_NE(m, nullptr) << error;
  const int wheel_R = m->jnt_dofadr[mj_name2id(m, mjOBJ_JOINT, "wheel_R")];
  const int wheel_L = m->jnt_dofadr[mj_name2id(m, mjOBJ_JOINT, "wheel_L")];
  m->opt.timestep = 0.002;
  std::string warnings;
  {
    static std::string* sink;
    sink = &warnings;
    auto* previous = mju_user_warning;
    mju_user_warning = +[](const char* msg) { *sink += msg; };
    bool refused = false;
    try {  // the fixture turns MuJoCo's error into an exception
      mjData* d = mj_makeData(m);
      if (d) mj_deleteData(d);
    } catch (const std::runtime_error&) {
      refused = true;
    }
    mju_user_warning = previous;
    EXPECT_TRUE(refused);
  }
  EXPECT_TRUE(std::regex_search(warnings, std::regex("joint 'wheel_R' has damping=\"0.007214527829202833\""
                                                     ".*timestep=\"0.002\" is damping=")))
      << warnings;
  // The twin's own change of step sets the damping that step needs.
  plugins::SetBackEmfDamping(m);
  mjData* d = mj_makeData(m);
  EXPECT_NE(d, nullptr);
  if (d) mj_deleteData(d);
  m->dof_damping[wheel_R] = m->dof_damping[wheel_L] = 0;  // explicit coupling
  d = mj_makeData(m);
  EXPECT_NE(d, nullptr);
  if (d) mj_deleteData(d);
  mj_deleteModel(m);
}

// The compiled model carries the numbers of model/params.h (Table A.1).
TEST_F(LoadTest, MassesAndInertiasAreTableA1) {
  const model::Params p;
  sim::Twin twin(Mjcf("scene.xml"));
  const mjModel* m = twin.model();
  const auto& l = twin.layout();
  constexpr double kTol = 1e-12;  // decimal literals in MJCF vs C++: exact to rounding
  EXPECT_NEAR(m->body_mass[l.body], p.m_B, kTol);
  EXPECT_NEAR(m->body_ipos[3 * l.body + 2], p.l_B, kTol);
  EXPECT_NEAR(m->body_inertia[3 * l.body + 0], p.I_Bxx, kTol);
  // T_Corr (3.33) is taken off I_Byy; the tendons carry I_M and I_G.
  EXPECT_NEAR(m->body_inertia[3 * l.body + 1], p.I_Byy - 2 * (p.I_M + p.I_G), kTol);
  EXPECT_NEAR(m->body_inertia[3 * l.body + 2], p.I_Bzz, kTol);
  for (int b : {l.wheel_R_body, l.wheel_L_body}) {
    EXPECT_NEAR(m->body_mass[b], p.m_W, kTol);
    EXPECT_NEAR(std::abs(m->body_pos[3 * b + 1]), p.l_W, kTol);
    EXPECT_NEAR(m->body_inertia[3 * b + 0], p.I_Wxx, kTol);
    EXPECT_NEAR(m->body_inertia[3 * b + 1], p.I_Wyy, kTol);
    EXPECT_NEAR(m->body_inertia[3 * b + 2], p.I_Wzz, kTol);
  }
  for (int g : {l.tyre_R, l.tyre_L}) {
    EXPECT_NEAR(m->geom_size[3 * g], p.r_W, kTol);
    // Ground contact at d_W from the middle, not at l_W (Section 3.1.5).
    const int b = m->geom_bodyid[g];
    EXPECT_NEAR(std::abs(m->body_pos[3 * b + 1] + m->geom_pos[3 * g + 1]), p.d_W, kTol);
  }
  const char* tendons[] = {"rotor_R", "gear_R", "rotor_L", "gear_L"};
  const double armature[] = {p.I_M, p.I_G, p.I_M, p.I_G};
  const double wheel_coef[] = {p.n_WM, -p.n_WG, p.n_WM, -p.n_WG};
  for (int k = 0; k < 4; ++k) {
    const int t = mj_name2id(m, mjOBJ_TENDON, tendons[k]);
    ASSERT_GE(t, 0) << tendons[k];
    EXPECT_NEAR(m->tendon_armature[t], armature[k], kTol);
    ASSERT_EQ(m->tendon_num[t], 2);
    EXPECT_NEAR(m->wrap_prm[m->tendon_adr[t]], 1.0, kTol);
    EXPECT_NEAR(m->wrap_prm[m->tendon_adr[t] + 1], wheel_coef[k], 1e-12 * p.n_WM);
  }
  EXPECT_NEAR(m->opt.gravity[2], -p.g, kTol);
}

// Each bad attribute makes the load fail with a message that names it.
struct BadAttribute {
  const char* from;  // text in mjcf/twip.xml
  const char* to;    // replacement
  const char* expect;  // regex the error must match
};

class BadAttributeTest : public MuJoCoTest, public ::testing::WithParamInterface<BadAttribute> {};

// mjcf/twip.xml with what its scene adds for it (mjcf/scene.xml): the 1 ms
// step and the motors' joint damping for it.
std::string TwipWithScene() {
  std::string xml = ReadFile(std::string(TWIP_MJCF_DIR) + "/twip.xml");
  const std::string head = "<mujoco model=\"twip\">";
  xml.replace(xml.find(head), head.size(),
              head + "<option timestep=\"0.001\"/><default><default class=\"twip_motor_joint\">"
                     "<joint damping=\"0.007214527829202833\"/></default></default>");
  return xml;
}

TEST_P(BadAttributeTest, LoadFailsNamingTheAttribute) {
  const BadAttribute& bad = GetParam();
  std::string xml = TwipWithScene();
  const size_t at = xml.find(bad.from);
  ASSERT_NE(at, std::string::npos) << bad.from;
  xml.replace(at, std::string(bad.from).size(), bad.to);
  try {
    sim::LoadMjcfString(xml, "twip_bad.xml", TWIP_MJCF_DIR);
    FAIL() << "load succeeded with " << bad.to;
  } catch (const sim::LoadError& e) {
    EXPECT_TRUE(std::regex_search(e.what(), std::regex(bad.expect))) << e.what();
    EXPECT_TRUE(std::string(e.what()).find("twip_bad.xml") == 0) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Plugins, BadAttributeTest,
    ::testing::Values(
        BadAttribute{R"(key="resistance" value="1.5")", R"(key="resistance" value="-1")",
                     "motor_R.*'resistance' = -1 is out of range"},
        BadAttribute{R"(key="inductance" value="4e-4")", R"(key="inductance" value="four")",
                     "'inductance' = 'four' is not a number"},
        BadAttribute{R"(key="bridge" value="brake")", R"(key="bridge" value="slow")",
                     "'bridge' = 'slow' is not one of 'brake', 'coast'"},
        BadAttribute{R"(key="imax" value="3")", R"(key="imax" value="0")",
                     "'imax' = 0 is out of range"},
        BadAttribute{R"(value="wheel_R wheel_L")", R"(value="wheel_R wheel_X")",
                     "'joints' names 'wheel_X', which is not a joint"},
        BadAttribute{R"(key="coulomb" value="32.6e-3")", R"(key="coulomb" value="-1")",
                     "wheel_friction.*'coulomb' = -1 is out of range"},
        BadAttribute{R"(plugin="twip.dcmotor" actdim="1")", R"(plugin="twip.dcmotor" actdim="2")",
                     "actdim=\"1\""},
        BadAttribute{R"(key="vbattery" value="7.4")", R"(key="vbatery" value="7.4")",
                     "vbatery"},
        BadAttribute{R"(<joint name="wheel_R" class="twip_motor_joint" type="hinge" axis="0 1 0"/>)",
                     R"(<joint name="wheel_R" class="twip_motor_joint" type="hinge" axis="0 1 0" damping="0.01"/>)",
                     "motor_R.*joint 'wheel_R' has damping=\"0.01\".*timestep=\"0.001\" is "
                     "damping=\"0.007214527829202833\".*twip.friction's 'viscous'"},
        // The damping made for 1 ms at another step: the value that step needs.
        BadAttribute{R"(<option timestep="0.001"/>)", R"(<option timestep="0.0025"/>)",
                     "motor_R.*timestep=\"0.0025\" is damping=\"0.009643533493733649\""}));

// A robot that loads but lacks what the harness relies on is refused by the
// twin, naming what is missing: the friction plugin, the motors on their
// wheels, no other actuator, the firmware's sensor chips.
TEST_F(LoadTest, TwinRefusesARobotTheHarnessCannotRunNamingWhatIsMissing) {
  struct Case {
    std::vector<sim::MjcfEdit> edits;
    const char* expect;
  };
  const Case cases[] = {
      {{{"twip.xml", "<plugin plugin=\"twip.friction\">", "<!--"}, {"twip.xml", "</instance>\n    </plugin>", "-->"}},
       "needs an instance of the twip.friction plugin"},
      {{{"twip.xml", "name=\"motor_R\" joint=\"wheel_R\"", "name=\"motor_R\" joint=\"alpha\""}},
       "actuator 'motor_R' must drive joint 'wheel_R'"},
      {{{"twip.xml", "<actuator>", "<actuator>\n    <motor name=\"hold\" joint=\"alpha\"/>"}},
       "actuator 'hold' on joint 'alpha' is not one of the robot's motors"},
      {{{"twip.xml", "name=\"gyro\" plugin=\"twip.gyro\"", "name=\"gyro_chip\" plugin=\"twip.gyro\""}},
       "needs a twip.gyro plugin sensor named 'gyro'"},
  };
  for (const Case& c : cases) {
    try {
      sim::Twin twin(sim::LoadMjcfVariant(Mjcf("scene.xml"), c.edits), "scene.xml (edited)");
      ADD_FAILURE() << "accepted; expected: " << c.expect;
    } catch (const sim::LoadError& e) {
      EXPECT_NE(std::string(e.what()).find(c.expect), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).find("scene.xml"), 0u) << e.what();
    }
  }
}

}  // namespace
}  // namespace twip::testing
