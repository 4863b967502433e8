// libFuzzer harness: bytes as a scenario file (docs/scenarios.md) through
// both readers, sim::ParseScenario (`twip sensors`) and sim::ParseRunScenario
// (`twip run`, which also reads the trajectory file, the robot section's MJCF
// and designs the estimator a scenario names). The file stands in
// scenarios/ of the source tree, so its relative paths resolve as those of
// the committed scenarios do. Clean: a scenario, or sim::ScenarioError; for
// ParseRunScenario also sim::LoadError, when the model file a "robot" section
// needs does not load (the tool's exit status 2, "bad model", naming that
// file). Anything else (another exception, a sanitizer report) aborts: a finding.
#include "sim/scenario.h"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "sim/load.h"
#include "sim/run_scenario.h"

namespace {

const std::string kMjcfDir = TWIP_SOURCE_DIR "/mjcf";
const std::string kPath = TWIP_SOURCE_DIR "/scenarios/fuzz.json";
const std::string kDefaultModel = kMjcfDir + "/scene_fast.xml";

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const twip::sim::Scenario s = twip::sim::ParseScenario(text, kPath, kDefaultModel, kMjcfDir);
    if (!(s.duration > 0) || s.voltages.empty() || s.voltages.front().t != 0) std::abort();
  } catch (const twip::sim::ScenarioError&) {
  }
  try {
    const twip::sim::RunScenario r =
        twip::sim::ParseRunScenario(text, kPath, kDefaultModel, kMjcfDir);
    if (!(r.base.duration > 0) || !std::isfinite(r.settle_time)) std::abort();
  } catch (const twip::sim::ScenarioError&) {
  } catch (const twip::sim::LoadError&) {
  }
  return 0;
}
