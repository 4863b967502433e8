// twip_estimator_gen OUT: writes the estimator's runtime parameter header
// (codegen.h) of the design with TwinTunedInputs() (design.h) to OUT, only if its content changed.
#include <fstream>
#include <iostream>
#include <sstream>

#include "estimator/codegen.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: twip_estimator_gen OUT.h\n";
    return 2;
  }
  try {
    std::ostringstream text;
    twip::estimator::WriteRuntimeHeader(
        text, twip::estimator::DesignEstimator(twip::estimator::TwinTunedInputs()));
    std::ifstream old(argv[1]);
    std::stringstream have;
    have << old.rdbuf();
    if (old && have.str() == text.str()) return 0;
    std::ofstream out(argv[1]);
    out << text.str();
    if (!out) {
      std::cerr << "twip_estimator_gen: cannot write " << argv[1] << "\n";
      return 1;
    }
  } catch (const std::exception& e) {
    std::cerr << "twip_estimator_gen: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
