#!/usr/bin/env bash
# Throughput of `twip rollout` on 1 and 2 worker threads, measured in one
# invocation, alternating, REPEATS times each (medians and their ratio), with
# the machine's load average before and after. Besides the wall-clock rate it
# reports the CPU time of the batch (user + sys, all threads, as `twip rollout`
# prints it) per simulated second: equal for 1 and 2
# threads when the workers share nothing, whatever else the machine runs; the
# wall-clock ratio needs a second idle core. Results: docs/performance.md.
#   scripts/rollout_scaling.sh [SCENARIO] [COUNT] [REPEATS]
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
scenario=${1:-$here/scenarios/setpoint_0p3m.json}
count=${2:-12}
repeats=${3:-3}
twip=${TWIP:-$here/build/twip}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "scenario $scenario, $count runs per batch, $repeats batches per thread count"
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
declare -A rates cpus
for r in $(seq 1 "$repeats"); do
  for t in 1 2; do
    line=$("$twip" rollout --scenario "$scenario" --count "$count" --threads "$t" --out "$tmp/b_${t}_$r" 2>&1 |
           grep '^twip rollout:')
    rate=$(sed -E 's/.* ([0-9.e+-]+) sim-s\/s.*/\1/' <<<"$line")
    sim=$(sed -E 's/.*; ([0-9.e+-]+) s simulated.*/\1/' <<<"$line")
    cpu=$(sed -E 's/.* ([0-9.e+-]+) s CPU.*/\1/' <<<"$line" | awk -v s="$sim" '{printf "%.5f", $1 / s}')
    echo "threads $t, batch $r: $rate sim-s/s, $cpu CPU s per sim s"
    rates[$t]+="$rate "
    cpus[$t]+="$cpu "
  done
done
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
median() { tr ' ' '\n' <<<"$1" | grep . | sort -g | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }
m1=$(median "${rates[1]}")
m2=$(median "${rates[2]}")
c1=$(median "${cpus[1]}")
c2=$(median "${cpus[2]}")
awk -v a="$m1" -v b="$m2" -v c="$c1" -v d="$c2" 'BEGIN {
  printf "median: 1 thread %.1f sim-s/s, 2 threads %.1f sim-s/s, wall-clock scaling %.2fx (efficiency %.0f %%)\n", a, b, b / a, 50 * b / a
  printf "median CPU s per sim s: 1 thread %.5f, 2 threads %.5f: CPU-bound scaling on 2 free cores %.2fx\n", c, d, 2 * c / d
  printf "thesis tuning workload 168 x 300 s = 50400 s: %.0f s on 1 thread, %.0f s on 2 threads\n", 50400 / a, 50400 / b
}'
