// Loading an MJCF file into a model and data, with every MuJoCo warning or
// error turned into one message that names the file (and, for a plugin, the
// attribute and the fix).
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "sim/mujoco_ptr.h"

namespace twip::sim {

class LoadError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Loaded {
  ModelPtr model;
  DataPtr data;
};

// Registers the twip plugins, compiles `path` and makes its data.
// Throws LoadError: "<path>: <MuJoCo's or the plugin's message>".
Loaded LoadMjcf(const std::string& path);
// The same from an XML string (tests); `label` stands for the file name;
// files the XML names (meshes) are found relative to `dir` if not empty.
Loaded LoadMjcfString(const std::string& xml, const std::string& label = "<string>",
                      const std::string& dir = "");

// A variant of the MJCF file `path` with text replaced in it or in the files it
// includes from its folder (e.g. the friction plugin's coulomb value in
// twip.xml), compiled from memory: nothing is written to disk. Each edit must
// match exactly once; throws LoadError naming the file and the text otherwise.
struct MjcfEdit {
  std::string file;  // file name inside the folder of `path`, e.g. "twip.xml"
  std::string from, to;
};
// An attribute set on one element: the start tag that begins with `element`
// (e.g. `<config key="resistance"` or `<inertial`), the first one at or after
// the one occurrence of `anchor` (e.g. `name="motor_R"`) in `path` and the
// files it includes; `anchor` empty: `element` itself must occur exactly once. The
// attribute's value is replaced, or the attribute is added. Throws LoadError
// naming the file and the text when the anchor or element is not found once.
struct MjcfAttribute {
  std::string anchor, element, attribute, value;
};
Loaded LoadMjcfVariant(const std::string& path, const std::vector<MjcfEdit>& edits,
                       const std::vector<MjcfAttribute>& attributes = {});

}  // namespace twip::sim
