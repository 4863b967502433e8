#include "apps/cmd_linearize.h"

#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>

#include "model/params.h"

namespace twip::apps {
namespace {

std::map<std::string, LinearizeSource>& Sources() {
  static std::map<std::string, LinearizeSource> sources = {{"model", AnalyticLinearization}};
  return sources;
}

// Human-readable form of one system (without --json).
void PrintSystem(std::ostream& os, const std::string& title, const nlohmann::json& s) {
  os << title << " ("
     << (s.value("dt", 0.0) > 0.0 ? "discrete, dt = " + std::to_string(s["dt"].get<double>()) + " s"
                                  : std::string("continuous"))
     << ")\n  states: ";
  for (const auto& n : s["states"]) os << n.get<std::string>() << " ";
  os << "\n  inputs: ";
  for (const auto& n : s["inputs"]) os << n.get<std::string>() << " ";
  os << "\n  A =\n";
  for (const auto& row : s["A"]) {
    os << "   ";
    for (const auto& v : row) os << " " << std::setw(14) << std::setprecision(6) << v.get<double>();
    os << "\n";
  }
  os << "  B =\n";
  for (const auto& row : s["B"]) {
    os << "   ";
    for (const auto& v : row) os << " " << std::setw(14) << std::setprecision(6) << v.get<double>();
    os << "\n";
  }
  os << "  eigenvalues:";
  for (const auto& e : s["eigenvalues"]) {
    os << " " << std::setprecision(6) << e[0].get<double>();
    if (e[1].get<double>() != 0.0)
      os << (e[1].get<double>() > 0 ? "+" : "") << e[1].get<double>() << "j";
  }
  os << "\n";
}

}  // namespace

void RegisterLinearizeSource(const std::string& name, LinearizeSource source) {
  Sources()[name] = std::move(source);
}

nlohmann::json MatrixToJson(const Eigen::MatrixXd& M) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index j = 0; j < M.cols(); ++j) row.push_back(M(i, j));
    rows.push_back(row);
  }
  return rows;
}

nlohmann::json EigenvaluesToJson(const Eigen::VectorXcd& ev) {
  nlohmann::json out = nlohmann::json::array();
  for (Eigen::Index i = 0; i < ev.size(); ++i) out.push_back({ev(i).real(), ev(i).imag()});
  return out;
}

nlohmann::json LinearSystemToJson(const model::LinearSystem& sys) {
  nlohmann::json j;
  j["states"] = sys.states;
  j["inputs"] = sys.inputs;
  j["A"] = MatrixToJson(sys.A);
  j["B"] = MatrixToJson(sys.B);
  j["eigenvalues"] = EigenvaluesToJson(model::Eigenvalues(sys.A));
  j["dt"] = sys.dt;
  return j;
}

nlohmann::json AnalyticLinearization(const LinearizeRequest& request) {
  const model::ModelKind kind = model::ParseModelKind(request.model);
  const model::Params params;  // Table A.1
  const model::LinearSystem continuous = model::LinearizeUpright(kind, params);
  auto finish = [&](const model::LinearSystem& s) {
    nlohmann::json j = LinearSystemToJson(
        request.discrete_dt > 0.0 ? model::DiscretizeZoh(s, request.discrete_dt) : s);
    if (request.discrete_dt > 0.0) {
      j["continuous_eigenvalues"] = EigenvaluesToJson(model::Eigenvalues(s.A));
    }
    return j;
  };
  nlohmann::json out;
  out["source"] = "model";
  out["model"] = request.model;
  out["equilibrium"] = kind == model::ModelKind::kG ? "at rest on the ground (alpha = pi/2)"
                                                    : "upright at rest (alpha = 0)";
  out["friction"] = "linear (d_V only; Coulomb term compensated, thesis Section 3.3.1)";
  if (!request.decoupled) {
    out.update(finish(continuous));
    return out;
  }
  const model::DecoupledSystem d = model::Decouple(kind, continuous);
  out["forward"] = finish(d.forward);
  out["heading"] = finish(d.heading);
  if (kind != model::ModelKind::kG) {
    // (3.130) [m], and the zeros of y = d + l_O alpha (3.125) at multiples of
    // it: the rows of Table 3.3 are 0, 0.999, 1, 1.001 and 2 times l_O.
    const double l_O = model::FlatOutputLength(d.forward);
    out["forward"]["flat_output_l_O"] = l_O;
    nlohmann::json zeros = nlohmann::json::array();
    for (double factor : {0.0, 0.999, 1.0, 1.001, 2.0}) {
      const Eigen::VectorXcd z = model::TransmissionZeros(
          d.forward.A, d.forward.B,
          model::ForwardOutputRow(static_cast<int>(d.forward.A.rows()), factor * l_O),
          Eigen::MatrixXd::Zero(1, 1));
      zeros.push_back({{"l_O", factor * l_O},
                       {"zeros", EigenvaluesToJson(z)},
                       {"cheap_lqr_ise_lower_bound", model::CheapLqrIseLowerBound(z)}});
    }
    out["forward"]["output_zeros"] = zeros;  // continuous-time forward subsystem
  }
  out["coupling_residual"] = d.coupling_residual;
  return out;
}

void AddLinearizeCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "linearize", "Linearized TWIP model at the equilibrium (thesis Section 3.3) as A, B");
  auto request = std::make_shared<LinearizeRequest>();
  auto source = std::make_shared<std::string>("model");
  auto json = std::make_shared<bool>(false);
  cmd->add_option("--model", request->model, "c (with currents), n (without), g (on the ground)")
      ->check(CLI::IsMember({"c", "n", "g"}))
      ->capture_default_str();
  cmd->add_flag("--decoupled", request->decoupled,
                "Forward and heading subsystems, inputs u_Fw = u_R + u_L, u_He = u_R - u_L");
  cmd->add_option("--discrete", request->discrete_dt,
                  "Zero-order-hold discretization with this sample time [s], e.g. 0.005")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--source", *source, "model (analytic) or a registered source such as mujoco")
      ->capture_default_str();
  cmd->add_flag("--json", *json, "Print one JSON object (the scripting contract)");
  cmd->callback([=] {
    const auto it = Sources().find(*source);
    if (it == Sources().end()) {
      std::string known;
      for (const auto& [name, fn] : Sources()) known += (known.empty() ? "" : ", ") + name;
      throw CLI::ValidationError("--source",
                                 "unknown source '" + *source + "' (known: " + known + ")");
    }
    const nlohmann::json result = it->second(*request);
    if (*json) {
      std::cout << result.dump(2) << "\n";
      return;
    }
    if (result.contains("forward")) {
      PrintSystem(std::cout, "forward", result["forward"]);
      PrintSystem(std::cout, "heading", result["heading"]);
    } else {
      PrintSystem(std::cout, result.value("model", std::string("model")) + "-d-model", result);
    }
  });
}

}  // namespace twip::apps
