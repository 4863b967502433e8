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
# A build configured before nanobind was in the venv skipped the Python
# package (python/CMakeLists.txt): configure again once it is there.
if [ ! -d "$build/python/twip" ] && [ -x "$here/.venv/bin/python" ] &&
   "$here/.venv/bin/python" -c "import nanobind" 2>/dev/null; then
  cmake -S "$here" -B "$build" >/dev/null
fi
cmake --build "$build" --parallel "$(nproc)"
# The Python package: build/python holds twip/ (the extension and the
# pure-Python files, python/CMakeLists.txt). A .pth file in the venv's
# site-packages puts it on the path, so that `.venv/bin/python -c "import twip"`
# works; only into the venv that belongs to this tree (a worktree whose .venv
# links to another checkout's leaves that checkout's pointing at its own build:
# PYTHONPATH=build/python there).
venv="$here/.venv"
if [ -d "$build/python/twip" ] && [ -x "$venv/bin/python" ] && [ ! -L "$venv" ]; then
  site=$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
  echo "$build/python" > "$site/twip_build.pth"
fi
