// The parts of twip._twip defined outside module.cc, each adding its
// functions to the module.
#pragma once

#include <nanobind/nanobind.h>

#include <cstdint>
#include <string>

#include "sim/rollout.h"

namespace twip::python {

void BindRollout(nanobind::module_& m);  // rollout_bindings.cc
void BindMujoco(nanobind::module_& m);   // mujoco_bindings.cc
void BindDesign(nanobind::module_& m);   // design_bindings.cc
void BindRender(nanobind::module_& m);   // render_bindings.cc (with render/)

// The batch's spec as `twip rollout --scenario` reads it from `text` (a
// master seed >= 0 replaces the scenario's); `data_dir` holds mjcf/.
sim::RolloutSpec Spec(const std::string& text, const std::string& path, const std::string& data_dir,
                      int64_t seed);

}  // namespace twip::python
