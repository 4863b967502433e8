// twip_controller_gen OUT: writes the runtime parameter header (codegen.h)
// of the default design to OUT, only if its content changed (so an
// unchanged design does not rebuild the firmware).
#include "controller/codegen.h"
#include "controller/codegen_text.h"

int main(int argc, char** argv) {
  return twip::codegen::GenerateHeaderMain(argc, argv, "twip_controller_gen", [](std::ostream& out) {
    using namespace twip::controller;
    const ControllerDesign d = DesignController();
    std::vector<DoaResult> doa;
    for (const DoaLimits& l : ThesisDoaLimits()) doa.push_back(EstimateDoa(d, l));
    WriteRuntimeHeader(out, d, doa);
  });
}
