// The MuJoCo twin linearized by finite differences (mjd_transitionFD) around its
// upright equilibrium, and its modes matched to the analytic model's
// (Section 3.3; cross-validation check 1 of docs/validation.md).
#pragma once

#include <complex>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Dense>

#include "sim/twin.h"

namespace twip::sim {

struct TwinLinearization {
  double dt = 0;                     // [s] physics step: A, B are discrete
  std::vector<std::string> states;   // qpos names, "v_" + qvel names, then i_R, i_L
  std::vector<std::string> inputs;   // u_R, u_L
  Eigen::MatrixXd A, B;              // x[k+1] = A x[k] + B u[k] (deviations)
  Eigen::VectorXcd eigenvalues;      // continuous time: log(z) / dt
  Eigen::MatrixXcd eigenvectors;     // columns, of A
  double z_equilibrium = 0;          // [m] settled axle height offset (contact)
};

// Settles the upright robot (zero input) for `settle` seconds, zeroes velocities
// and currents, and differentiates one step with central differences.
TwinLinearization LinearizeTwin(Twin& twin, double settle = 0.3);

// `twip linearize --source mujoco`: the twin of `scene` (an MJCF laid out as
// mjcf/scene.xml) with linear friction, the friction plugin's Coulomb term 0
// as the analytic linearization assumes (Section 3.3.1), linearized.
TwinLinearization LinearizeTwinLinearFriction(const std::string& scene);

// The transition over `period` with the input held (ZOH): k = period / lin.dt
// physics steps, A_k = A^k, B_k = sum_j A^j B. Throws std::invalid_argument
// unless period is a multiple of lin.dt.
std::pair<Eigen::MatrixXd, Eigen::MatrixXd> HeldOver(const TwinLinearization& lin, double period);

struct ModeMatch {
  std::string label;            // e.g. "forward 4 (balancing, unstable)"
  std::complex<double> analytic;
  std::complex<double> mujoco;
  double error = 0;             // |mujoco - analytic| / |analytic| (absolute for 0)
  std::string dominant_state;   // largest entry of the MuJoCo eigenvector
};

struct ModeComparison {
  std::vector<ModeMatch> matched;
  std::vector<ModeMatch> extra;  // MuJoCo modes without an analytic counterpart
};

// Matches each analytic eigenvalue, labelled "forward ..." or "heading ...",
// to the nearest unused MuJoCo eigenvalue of the same subsystem (relative
// distance; MuJoCo modes are classed by whether the wheels move alike or in
// opposition); zero eigenvalues match any unused MuJoCo integrator mode.
ModeComparison MatchModes(const TwinLinearization& lin,
                          const std::vector<std::pair<std::string, std::complex<double>>>& analytic);

// A short description of an extra mode from its dominant state, for reports.
std::string ExplainExtraMode(const ModeMatch& extra);

}  // namespace twip::sim
