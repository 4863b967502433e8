#include "controller/codegen_text.h"

#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

namespace twip::codegen {

std::string Float(double v) {
  std::ostringstream s;
  s << std::setprecision(9) << static_cast<float>(v);
  std::string t = s.str();
  if (t.find_first_of(".eEn") == std::string::npos) t += ".0";
  return t + "f";
}

std::string Row(const Eigen::MatrixXd& M, Eigen::Index r) {
  std::string out = "{";
  for (Eigen::Index c = 0; c < M.cols(); ++c) out += (c ? ", " : "") + Float(M(r, c));
  return out + "}";
}

std::string Matrix(const Eigen::MatrixXd& M, const std::string& indent) {
  std::string out = "{\n";
  for (Eigen::Index r = 0; r < M.rows(); ++r) out += indent + "  " + Row(M, r) + ",\n";
  return out + indent + "}";
}

std::string Vector(const Eigen::VectorXd& v) {
  std::string out = "{";
  for (Eigen::Index i = 0; i < v.size(); ++i) out += (i ? ", " : "") + Float(v(i));
  return out + "}";
}

int GenerateHeaderMain(int argc, char** argv, const std::string& tool,
                       const std::function<void(std::ostream&)>& write) {
  if (argc != 2) {
    std::cerr << "usage: " << tool << " OUT.h\n";
    return 2;
  }
  try {
    std::ostringstream text;
    write(text);
    std::ifstream old(argv[1]);
    std::stringstream have;
    have << old.rdbuf();
    if (old && have.str() == text.str()) return 0;
    std::ofstream out(argv[1]);
    out << text.str();
    if (!out) {
      std::cerr << tool << ": cannot write " << argv[1] << "\n";
      return 1;
    }
  } catch (const std::exception& e) {
    std::cerr << tool << ": " << e.what() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace twip::codegen
