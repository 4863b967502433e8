#!/usr/bin/env bash
# Set-up, build, then the whole test suite (CTest). .ci/run calls this.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$here/scripts/bootstrap.sh"
"$here/scripts/build.sh"
build="${TWIP_BUILD_DIR:-$here/build}"
ctest --test-dir "$build" --output-on-failure --parallel "$(nproc)" "$@"
# The Python package's tests (python/tests/, docs/python.md) against this
# build. pytest's exit code 5 (no test collected) is not a failure; any other
# non-zero is.
rc=0
(cd "$here" && PYTHONPATH="$build/python" "$here/.venv/bin/python" -m pytest -q python/tests) || rc=$?
if [ "$rc" -ne 0 ] && [ "$rc" -ne 5 ]; then exit "$rc"; fi
