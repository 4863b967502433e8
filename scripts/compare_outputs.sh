#!/usr/bin/env bash
# Regression check for refactors: runs the same scenarios with the `twip` of a
# base revision and with the working tree's build, and compares every output.
#
#   scripts/compare_outputs.sh [--base REV] [--out DIR] [--changed FIELD ...]
#
# REV (default: origin/main if it exists, else main) is checked out as a
# detached worktree under DIR/base-tree and built there (ccache makes that
# cheap when it is close to the working tree). The working tree's own
# build/twip (TWIP_BUILD_DIR) is the "after" side; build it first.
#
# Outputs compared (scripts/compare_outputs.py): run.csv, telemetry.csv,
# trace.csv, tracker.csv byte for byte; summary.json as JSON, every value of
# the base equal to the bit (wall-clock fields aside, new fields allowed,
# the two trees' paths read as one); a 20-run rollout's summary.csv byte for
# byte. Exit 0 when everything matches, 1 with the differences listed.
# --changed FIELD: a top-level summary.json field that the change under test
# is meant to move (e.g. hold); it is left out of the comparison and named.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
base_rev=
out="$here/out/compare"
changed=()
while [ $# -gt 0 ]; do
  case "$1" in
    --base) base_rev=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --changed) changed+=(--changed "$2"); shift 2 ;;
    -h|--help) sed -n 2,18p "${BASH_SOURCE[0]}"; exit 0 ;;
    *) echo "compare_outputs: unknown argument '$1' (known: --base REV, --out DIR, --changed FIELD)" >&2; exit 1 ;;
  esac
done
if [ -z "$base_rev" ]; then
  if git -C "$here" rev-parse -q --verify origin/main >/dev/null; then base_rev=origin/main; else base_rev=main; fi
fi
after_twip="${TWIP_BUILD_DIR:-$here/build}/twip"
if [ ! -x "$after_twip" ]; then
  echo "compare_outputs: $after_twip does not exist: run scripts/build.sh first" >&2
  exit 1
fi
base_sha=$(git -C "$here" rev-parse --verify "$base_rev^{commit}") || {
  echo "compare_outputs: '$base_rev' is not a revision of $here" >&2; exit 1; }

mkdir -p "$out"
tree="$out/base-tree"
if [ -d "$tree" ] && [ "$(git -C "$tree" rev-parse HEAD 2>/dev/null)" != "$base_sha" ]; then
  git -C "$here" worktree remove --force "$tree"
fi
if [ ! -d "$tree" ]; then
  git -C "$here" worktree add --detach "$tree" "$base_sha" >/dev/null
fi
# The base builds against the same .venv (MuJoCo, CasADi) as the working tree.
[ -e "$tree/.venv" ] || ln -s "$here/.venv" "$tree/.venv"
echo "compare_outputs: building the base $base_rev ($base_sha) in $tree"
TWIP_BUILD_DIR="$tree/build" "$tree/scripts/build.sh" >"$out/base-build.log" 2>&1 || {
  tail -20 "$out/base-build.log" >&2; echo "compare_outputs: the base did not build ($out/base-build.log)" >&2; exit 1; }

# side NAME TREE TWIP: the scenarios of that tree run by that tree's tool.
side() {
  local name=$1 root=$2 twip=$3 dir="$out/$1"
  rm -rf "$dir"
  mkdir -p "$dir"
  local s
  for s in setpoint_0p3m square_2m figure_eight trajectory_shift_5_8_5; do
    "$twip" run --scenario "$root/scenarios/$s.json" --out "$dir/$s" --no-report >"$dir/$s.log" 2>&1 || {
      cat "$dir/$s.log" >&2; echo "compare_outputs: $name: twip run $s failed" >&2; return 1; }
  done
  "$twip" run --scenario "$root/scenarios/reference.json" --duration 30 --out "$dir/reference_30s" \
    --no-report >"$dir/reference_30s.log" 2>&1 || {
    cat "$dir/reference_30s.log" >&2; echo "compare_outputs: $name: twip run reference failed" >&2; return 1; }
  "$twip" rollout --scenario "$root/scenarios/setpoint_0p3m.json" --count 20 --threads 2 \
    --out "$dir/rollout" >"$dir/rollout.log" 2>&1 || {
    cat "$dir/rollout.log" >&2; echo "compare_outputs: $name: twip rollout failed" >&2; return 1; }
}
echo "compare_outputs: running the base"
side base "$tree" "$tree/build/twip"
echo "compare_outputs: running the working tree"
side after "$here" "$after_twip"
"$here/.venv/bin/python" "$here/scripts/compare_outputs.py" \
  --base "$out/base" --after "$out/after" --base-root "$tree" --after-root "$here" "${changed[@]}"
