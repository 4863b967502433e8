#!/usr/bin/env bash
# -DBUILD_TESTING=OFF configures with GoogleTest and Google Benchmark out of
# reach (CMAKE_DISABLE_FIND_PACKAGE_*), and defines no test or benchmark.
#   configure_without_tests.sh SOURCE_DIR
set -euo pipefail
src=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cmake -S "$src" -B "$tmp/build" -G Ninja -DBUILD_TESTING=OFF \
  -DCMAKE_DISABLE_FIND_PACKAGE_GTest=ON -DCMAKE_DISABLE_FIND_PACKAGE_benchmark=ON \
  >"$tmp/configure.log" 2>&1 || { cat "$tmp/configure.log"; exit 1; }
if [ -d "$tmp/build/tests" ] || [ -d "$tmp/build/bench" ]; then
  echo "BUILD_TESTING=OFF still configured tests/ or bench/"; exit 1
fi
targets=$(ninja -C "$tmp/build" -t targets all)  # whole, not piped into grep -q (pipefail)
grep -q '^twip:' <<<"$targets" || { echo "no twip target"; exit 1; }
echo "configured without GoogleTest and Google Benchmark"
