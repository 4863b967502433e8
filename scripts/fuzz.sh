#!/usr/bin/env bash
# Runs the libFuzzer harnesses of fuzz/ (docs/reliability.md), each for RUNS
# inputs from its seed corpus fuzz/corpus/NAME/ with a fixed seed, one after
# the other, after building the sanitized build (scripts/build.sh --sanitize).
#   scripts/fuzz.sh [--runs N] [NAME ...]   default: 1000000 inputs, every harness
#   NAME: scenario trajectory_file plugin_config packet_parser
#   --build DIR --no-build: run the harnesses of DIR as they are (CTest's fuzz tests do)
# Prints libFuzzer's figures per harness; a crash, a sanitizer report or an
# input a harness rejects leaves the input as DIR/fuzz/NAME-crash-* (or
# -leak-, -timeout-) and stops with exit status 1.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
runs=1000000
build="${TWIP_SANITIZE_BUILD_DIR:-$here/build-sanitize}"
do_build=1
names=()
while [ $# -gt 0 ]; do
  case "$1" in
    --runs) runs=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    --no-build) do_build=0; shift ;;
    *) names+=("$1"); shift ;;
  esac
done
all=(scenario trajectory_file plugin_config packet_parser)
[ ${#names[@]} -gt 0 ] || names=("${all[@]}")
[ "$do_build" -eq 0 ] || "$here/scripts/build.sh" --sanitize
# shellcheck source=scripts/sanitize.env
source "$here/scripts/sanitize.env"
build=$(cd "$build" && pwd)
# MuJoCo writes its warnings to MUJOCO_LOG.TXT in the working folder: the build's.
mkdir -p "$build/fuzz"
cd "$build/fuzz"
for name in "${names[@]}"; do
  exe="$build/fuzz/fuzz_$name"
  if [ ! -x "$exe" ]; then
    echo "fuzz.sh: no harness $exe (harnesses: ${all[*]}; built by scripts/build.sh --sanitize)" >&2
    exit 1
  fi
  seeds=$(find "$here/fuzz/corpus/$name" -type f | sort | paste -sd, -)
  options=()
  if [ -f "$here/fuzz/$name.dict" ]; then options+=("-dict=$here/fuzz/$name.dict"); fi
  # Whole frames and the bytes of many ticks; the default (the largest seed) is too short.
  if [ "$name" = packet_parser ]; then options+=(-max_len=1024); fi
  log="$build/fuzz/$name-$runs.log"
  echo "fuzz.sh: $name, $runs inputs"
  start=$(date +%s)
  set +e
  "$exe" -runs="$runs" -seed=1 -seed_inputs="$seeds" -artifact_prefix="$build/fuzz/$name-" \
         -print_final_stats=1 "${options[@]}" > "$log" 2>&1
  status=$?
  set -e
  grep -E "^(#[0-9]+ +DONE|Done |stat::number_of_executed_units|stat::peak_rss_mb)" "$log" || true
  echo "fuzz.sh: $name: exit status $status after $(( $(date +%s) - start )) s (log: $log)"
  if [ "$status" -ne 0 ]; then
    tail -n 60 "$log"
    exit 1
  fi
done
