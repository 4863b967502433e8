// What the scenario readers (scenario.cc, run.cc, rollout.cc) share: the
// file's text as a JSON object, and the error that names file and field.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "sim/scenario.h"

namespace twip::sim {

// `text` parsed as a JSON object; a ScenarioError naming `path` otherwise.
nlohmann::json ParseScenarioObject(const std::string& text, const std::string& path);

// Throws ScenarioError("<file>: field '<field>' <msg>").
[[noreturn]] void FailField(const std::string& file, const std::string& field,
                            const std::string& msg);

}  // namespace twip::sim
