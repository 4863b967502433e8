// JSON of controller::TrajectoryCheck, shared by `twip design --check-trajectory`
// and `twip experiment trajectory`.
#pragma once

#include <nlohmann/json.hpp>

#include "controller/reference_trajectory.h"

namespace twip::apps {

inline nlohmann::json TrajectoryCheckJson(const controller::TrajectoryCheck& c) {
  return {{"max_u_V", c.max_u},
          {"max_i_A", c.max_i},
          {"max_alpha_rad", c.max_alpha},
          {"max_v_d_m_s", c.max_v_d},
          {"max_v_theta_rad_s", c.max_v_theta},
          {"static_allocation",
           {{"u_C_V", c.sal_u_C}, {"e_i_A", c.sal_e_i}, {"e_alpha_rad", c.sal_e_alpha},
            {"table_5_4_fits", c.sal_ok}}},
          {"dynamic_allocation",
           {{"max_nu", c.max_nu},
            {"required_beta", c.required_beta},
            {"required_beta_step", c.required_beta_step},
            {"beta", c.beta},
            {"beta_sufficient", c.dal_ok}}}};
}

}  // namespace twip::apps
