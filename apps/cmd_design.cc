// twip design: the controller design of thesis Chapter 5 (Sections 5.4, 5.5)
// as one JSON object: K (2 x 8, c-d state order, u_C = K e_C), the decoupled
// discrete models, the LQRY gains and, per parameter set of Tables 5.3/5.4,
// the DoA results P, eta0, L.
#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "apps/cmd_linearize.h"
#include "apps/commands.h"
#include "sim/output_file.h"
#include "apps/trajectory_check_json.h"
#include "controller/codegen.h"
#include "controller/design.h"
#include "controller/doa.h"
#include "controller/reference_trajectory.h"
#include "trajectory/trajectory_file.h"
#include "model/linearize.h"

namespace twip::apps {
namespace {

nlohmann::json DesignJson(const controller::ControllerDesign& d) {
  const controller::LqryInputs& in = d.inputs;
  nlohmann::json j;
  j["inputs"] = {{"dt", in.dt},         {"C_Fw", MatrixToJson(in.C_Fw)}, {"Q_Fw", in.Q_Fw},
                 {"R_Fw", in.R_Fw},     {"C_He", MatrixToJson(in.C_He)}, {"Q_He", in.Q_He},
                 {"R_He", in.R_He}};
  j["states"] = d.coupled.states;
  j["inputs_u"] = d.coupled.inputs;
  j["K"] = MatrixToJson(d.K);
  j["K_Fw"] = MatrixToJson(d.K_Fw);
  j["K_He"] = MatrixToJson(d.K_He);
  j["dare_residual"] = {{"forward", d.dare_residual_Fw}, {"heading", d.dare_residual_He}};
  j["coupled"] = LinearSystemToJson(d.coupled);
  j["forward"] = LinearSystemToJson(d.forward);
  j["heading"] = LinearSystemToJson(d.heading);
  j["closed_loop_eigenvalues"] = EigenvaluesToJson(model::Eigenvalues(d.ClosedLoop()));
  return j;
}

nlohmann::json DoaJson(const controller::DoaResult& r) {
  const controller::DoaLimits& l = r.limits;
  // Half-width of the EDoA along each state (order of "states"): the largest
  // |e_C,j| on V(e_C) = eta0 is sqrt(eta0 (P^-1)_jj); on V = eta it scales
  // with sqrt(eta / eta0).
  std::vector<double> extent;
  for (Eigen::Index j = 0; j < r.Q.rows(); ++j) extent.push_back(std::sqrt(r.eta0 * r.Q(j, j)));
  return {{"name", l.name},
          {"limits", {{"u_C", l.u_C}, {"e_alpha", l.e_alpha}, {"e_i", l.e_i},
                      {"beta", l.beta}, {"k_S", l.k_S}}},
          {"P", MatrixToJson(r.P)},
          {"eta0", r.eta0},
          {"L", MatrixToJson(r.L)},
          {"L_d", MatrixToJson(r.L_d)},
          {"log_det_Q", r.log_det_Q},
          {"extent_eta0", extent},
          {"solver", {{"name", "SDPA"}, {"phase", r.sdp.phase}, {"iterations", r.sdp.iterations},
                      {"primal_error", r.sdp.primal_error}, {"dual_error", r.sdp.dual_error}}},
          {"checks", {{"decay_lmi_min_eig_rel", r.decay_lmi_min_eig},
                      {"decay_max_ratio", r.decay_max_ratio},
                      {"one_minus_beta", 1.0 - l.beta},
                      {"limit_max_ratio", r.limit_max_ratio}}}};
}

}  // namespace

void AddDesignCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("design", "Controller design (LQRY gains, discrete models, DoA)");
  auto json = std::make_shared<bool>(false);
  auto header = std::make_shared<std::string>();
  cmd->add_flag("--json", *json, "Print JSON (the only format so far)");
  cmd->add_option("--header", *header,
                  "Also write the runtime parameter header (what the build generates) to FILE");
  auto check = std::make_shared<std::string>();
  cmd->add_option("--check-trajectory", *check,
                  "Only check a trajectory file (docs/trajectory.md) against the allocations of "
                  "Section 5.8: static limits (5.48)-(5.50) and the decay rate (5.71) dynamic "
                  "allocation needs; 'figure-eight' checks the analytic reference. Exit 1 if "
                  "either does not fit.");
  cmd->callback([=] {
    if (!header->empty()) PrepareOutputFile("--header", *header);
    (void)json;  // keeps the flag's storage alive as long as the callback (CLI11 writes into it)
    const controller::ControllerDesign d = controller::DesignController();
    if (!check->empty()) {
      trajectory::Trajectory r;
      try {
        r = *check == "figure-eight" ? controller::GenerateFigureEight(d)
                                     : trajectory::ReadTrajectoryCsv(*check);
      } catch (const std::runtime_error& e) {
        throw CLI::ValidationError("--check-trajectory", e.what());
      }
      controller::TrajectoryCheck c;
      try {
        controller::AllocationLimits a;
        a.dt = d.inputs.dt;
        c = controller::CheckTrajectory(r, controller::TrajectoryStaticDoaLimits(),
                                        controller::TrajectoryDynamicDoaLimits(), a);
      } catch (const std::invalid_argument& e) {
        throw CLI::ValidationError("--check-trajectory", e.what());
      }
      nlohmann::json out = {{"trajectory", r.name.empty() ? *check : r.name},
                            {"rows", r.rows()},
                            {"dt", r.dt},
                            {"check", TrajectoryCheckJson(c)}};
      std::cout << out.dump(2) << "\n";
      if (!c.sal_ok || !c.dal_ok) throw ExitStatus{1};
      return;
    }
    nlohmann::json j = DesignJson(d);
    j["doa"] = nlohmann::json::array();
    std::vector<controller::DoaResult> doa;
    for (const controller::DoaLimits& l : controller::ThesisDoaLimits()) {
      doa.push_back(controller::EstimateDoa(d, l));
      j["doa"].push_back(DoaJson(doa.back()));
    }
    if (!header->empty()) {
      std::ostringstream text;
      controller::WriteRuntimeHeader(text, d, doa);
      sim::WriteFileAtomically(*header, text.str());
    }
    std::cout << j.dump(2) << "\n";
  });
}

}  // namespace twip::apps
