// A twip user's program against the installed package: three seconds of the
// closed loop from the installed balancing scenario (5 deg start). Prints the
// summary's figures; exit 1 if the robot fell or did not come upright.
#include <cmath>
#include <cstdio>
#include <string>

#include "sim/run.h"

int main() {
  using namespace twip::sim;
  const std::string mjcf = TWIP_MJCF_DIR;
  RunScenario rs = LoadRunScenario(std::string(TWIP_DATA_DIR) + "/scenarios/balance_5deg.json",
                                   mjcf + "/scene.xml", mjcf);
  rs.base.duration = 3.0;
  rs.settle_time = 2.0;
  const RunSummary r = RunClosedLoop(rs, "");
  const double deg = 180.0 / M_PI;
  std::printf("model %s\nticks %zu\nfell %d\nmax_abs_alpha_deg %.6f\nalpha_max_settled_deg %.6f\n",
              rs.base.model.c_str(), r.ticks, r.fell ? 1 : 0, r.max_abs_alpha * deg,
              r.alpha_max_settled * deg);
  return (!r.fell && r.ticks == 600 && r.alpha_max_settled * deg < 1.0) ? 0 : 1;
}
