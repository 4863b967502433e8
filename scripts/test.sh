#!/usr/bin/env bash
# Set-up, build, then the whole test suite (CTest). .ci/run calls this.
#   scripts/test.sh [CTEST OPTIONS]
#   scripts/test.sh --sanitize [CTEST OPTIONS]: the same in the AddressSanitizer
#     + UBSan build with clang (build-sanitize/, scripts/build.sh --sanitize),
#     the fuzz tests included, without the tests of tests/sanitize_skip.txt
#     (docs/reliability.md).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$here/scripts/bootstrap.sh"
if [ "${1:-}" = "--sanitize" ]; then
  shift
  "$here/scripts/build.sh" --sanitize
  build="${TWIP_SANITIZE_BUILD_DIR:-$here/build-sanitize}"
  # shellcheck source=scripts/sanitize.env
  source "$here/scripts/sanitize.env"
  # The fuzz harnesses belong to this build: without them CI fails here.
  for h in scenario trajectory_file plugin_config packet_parser; do
    [ -x "$build/fuzz/fuzz_$h" ] || { echo "test.sh: fuzz harness $build/fuzz/fuzz_$h not built" >&2; exit 1; }
  done
  skip=$(grep -v '^#' "$here/tests/sanitize_skip.txt" | sed 's/ *#.*//' | grep -v '^$' | paste -sd'|' -)
  ctest --test-dir "$build" --output-on-failure --parallel "$(nproc)" -E "^($skip)\$" "$@"
  exit
fi
"$here/scripts/build.sh"
build="${TWIP_BUILD_DIR:-$here/build}"
ctest --test-dir "$build" --output-on-failure --parallel "$(nproc)" "$@"
# The Python package's tests (python/tests/, docs/python.md) against this
# build. pytest's exit code 5 (no test collected) is not a failure; any other
# non-zero is.
rc=0
(cd "$here" && PYTHONPATH="$build/python" "$here/.venv/bin/python" -m pytest -q python/tests) || rc=$?
if [ "$rc" -ne 0 ] && [ "$rc" -ne 5 ]; then exit "$rc"; fi
