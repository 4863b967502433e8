#!/usr/bin/env bash
# Configure (once) and build twip-twin in build/ (Release, warnings on).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build="${TWIP_BUILD_DIR:-$here/build}"
launcher=()
if command -v ccache >/dev/null 2>&1; then
  # Paths below the source tree hash as relative paths, so clones and
  # worktrees of the project share one compiler cache.
  cc="env;CCACHE_BASEDIR=$here;ccache"
  launcher=("-DCMAKE_C_COMPILER_LAUNCHER=$cc" "-DCMAKE_CXX_COMPILER_LAUNCHER=$cc")
fi
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S "$here" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release "${launcher[@]}"
fi
cmake --build "$build" --parallel "$(nproc)"
