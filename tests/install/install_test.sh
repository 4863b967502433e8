#!/usr/bin/env bash
# cmake --install into a temporary prefix, then what a user of the package
# does with it: the installed tool runs a scenario from its own share/twip
# (not the source tree), and a consumer project finds the package, links
# twip::twip and runs three seconds of closed loop with it.
#   install_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
prefix="$tmp/prefix"
cmake --install "$build" --prefix "$prefix" >"$tmp/install.log"

# The installed tool finds its data beside itself, from any folder.
cd "$tmp"
"$prefix/bin/twip" run --scenario "$prefix/share/twip/scenarios/balance_5deg.json" --duration 6 \
  --out "$tmp/run" --no-report 2>"$tmp/run.log" || { cat "$tmp/run.log"; exit 1; }
model=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["model"])' "$tmp/run/summary.json")
case "$model" in
  "$prefix/share/twip/mjcf/"*) echo "installed twip ran $model" ;;
  *) echo "installed twip used $model, not its prefix's MJCF"; exit 1 ;;
esac

# The consumer project: configure, build, run.
cmake -S "$src/tests/install/consumer" -B "$tmp/consumer" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -Dtwip_DIR="$prefix/lib/cmake/twip" >"$tmp/configure.log" 2>&1 || { cat "$tmp/configure.log"; exit 1; }
cmake --build "$tmp/consumer" >"$tmp/build.log" 2>&1 || { cat "$tmp/build.log"; exit 1; }
"$tmp/consumer/consumer" | tee "$tmp/consumer.txt"
grep -q "^model $prefix/share/twip/mjcf/scene.xml$" "$tmp/consumer.txt"
