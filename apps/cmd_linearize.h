// twip linearize: the linearized TWIP models as JSON (the contract of docs/model.md).
//
//   twip linearize --model c|n|g [--decoupled] [--discrete SECONDS] --json
//
// prints one JSON object with `states`, `inputs`, `A`, `B` (row-major nested
// arrays) and `eigenvalues` (list of [re, im]); with --decoupled, `forward`
// and `heading` sub-objects of that shape. The analytic source (default,
// `--source model`) is model/linearize.h; other sources (the MuJoCo twin)
// register themselves with RegisterLinearizeSource before the command runs.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "model/linearize.h"

namespace twip::apps {

void AddLinearizeCommand(CLI::App& app);

// What the user asked for; a source returns the JSON object to print.
struct LinearizeRequest {
  std::string model = "c";  // c, n or g
  bool decoupled = false;
  double discrete_dt = 0.0;  // [s] 0: continuous time
};
using LinearizeSource = std::function<nlohmann::json(const LinearizeRequest&)>;

// Adds (or replaces) a `--source NAME` handler, e.g. "mujoco".
void RegisterLinearizeSource(const std::string& name, LinearizeSource source);

// A matrix as row-major nested arrays; eigenvalues as a list of [re, im].
nlohmann::json MatrixToJson(const Eigen::MatrixXd& M);
nlohmann::json EigenvaluesToJson(const Eigen::VectorXcd& ev);

// The contract's object for one linear system: states, inputs, A, B,
// eigenvalues (of A: continuous or, when sys.dt > 0, discrete), dt.
nlohmann::json LinearSystemToJson(const model::LinearSystem& sys);

// The analytic source: what `--source model` prints.
nlohmann::json AnalyticLinearization(const LinearizeRequest& request);

}  // namespace twip::apps
