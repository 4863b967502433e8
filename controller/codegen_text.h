// Text pieces of the generated runtime parameter headers (controller/ and
// estimator/ codegen.cc) and the main of their build-time generators.
#pragma once

#include <Eigen/Dense>
#include <functional>
#include <ostream>
#include <string>

namespace twip::codegen {

// Shortest literal that reads back as the same float (max_digits10 = 9),
// e.g. "0.5f", "3.0f".
std::string Float(double v);

// "{a, b, c}": row r of M.
std::string Row(const Eigen::MatrixXd& M, Eigen::Index r);

// "{\n<indent>  {row 0},\n...<indent>}": M row by row.
std::string Matrix(const Eigen::MatrixXd& M, const std::string& indent);

// "{a, b, c}"
std::string Vector(const Eigen::VectorXd& v);

// The main of a generator `tool OUT.h`: writes what `write` produces to OUT
// only if it differs from what OUT holds (so an unchanged design does not
// rebuild the firmware). Returns the process exit code (2 usage, 1 failure).
int GenerateHeaderMain(int argc, char** argv, const std::string& tool,
                       const std::function<void(std::ostream&)>& write);

}  // namespace twip::codegen
