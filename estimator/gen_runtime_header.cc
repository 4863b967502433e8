// twip_estimator_gen OUT: writes the estimator's runtime parameter header
// (codegen.h) of the design with TwinTunedInputs() (design.h) to OUT, only if
// its content changed.
#include "controller/codegen_text.h"
#include "estimator/codegen.h"

int main(int argc, char** argv) {
  return twip::codegen::GenerateHeaderMain(argc, argv, "twip_estimator_gen", [](std::ostream& out) {
    using namespace twip::estimator;
    WriteRuntimeHeader(out, DesignEstimator(TwinTunedInputs()));
  });
}
