// Where the `twip` tool finds its data and its Python, so that the same
// binary runs from the build tree and from an installed prefix
// (cmake --install, docs/install.md).
#pragma once

#include <string>

namespace twip::apps {

// The data folder (mjcf/, scenarios/, trajectory/reference/, scripts/):
// $TWIP_DATA_DIR if set; else <prefix>/share/twip when the tool runs as
// <prefix>/bin/twip of an installed prefix; else the source tree it was
// built from.
const std::string& DataDir();
// DataDir()/mjcf, and its scene.xml (the default model of every command).
std::string MjcfDir();
std::string DefaultScene();
// The interpreter of the plot and report scripts: $TWIP_PYTHON if set; else
// the data folder's .venv/bin/python (the source tree's, scripts/bootstrap.sh);
// else python3 on PATH.
const std::string& Python();

}  // namespace twip::apps
