// Loading an MJCF file into a model and data, with every MuJoCo warning or
// error turned into one message that names the file (and, for a plugin, the
// attribute and the fix).
#pragma once

#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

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

// The MJCF file `path` parsed into an mjSpec (the caller deletes it with
// mj_deleteSpec), or LoadError naming the file; files it includes are read
// from `vfs` if given.
mjSpec* ParseMjcfSpec(const std::string& path, const mjVFS* vfs = nullptr);

// What undoes an edit of a spec, in the reverse order of the edits.
using SpecUndo = std::vector<std::function<void()>>;
// Compiles `spec` and makes its data, with the errors of LoadMjcf under
// `label`. Under the loader's lock, `edit` (if given) changes the spec and
// records how to undo each change; the undo runs after the compile, also on
// an error: a spec shared between loads (a model file's, sim/robot.h) is
// edited by one load at a time and left as it was. The motors' joints compile
// with damping 0 and get the back-EMF's implicit part for the spec's motor
// constants after compiling (a variant may change them;
// plugins::SetBackEmfDamping). Files the spec names are read from `vfs` if
// given.
Loaded CompileSpec(mjSpec* spec, const std::function<void(SpecUndo&)>& edit, const std::string& label,
                   const mjVFS* vfs = nullptr);

// The MJCF file `path` with text replaced in it or in the files it includes
// from its folder, compiled from memory (nothing is written to disk): models
// of another structure than the file's, e.g. those the twin must refuse
// (tests). A variant of the robot's values is sim::LoadRobotVariant
// (sim/robot.h). Each edit must match exactly once; throws LoadError naming
// the file and the text otherwise.
struct MjcfEdit {
  std::string file;  // file name inside the folder of `path`, e.g. "twip.xml"
  std::string from, to;
};
Loaded LoadMjcfVariant(const std::string& path, const std::vector<MjcfEdit>& edits);

}  // namespace twip::sim
