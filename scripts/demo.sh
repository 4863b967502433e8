#!/usr/bin/env bash
# Set-up, build, then the main job into out/demo/:
#  - `twip demo`, the default maneuver with the full loop: the firmware,
#    compiled for the host, in lockstep with the MuJoCo twin (sensor chips,
#    tracker and delayed link), balancing and driving a 2 m square of set
#    points (scenarios/square_2m.json, 40 s, the command governor at every
#    step): at the top of out/demo/ the video run.mp4 (c-model ghost,
#    estimate, tracker poses, path and set points, a legend), report.html
#    (one file: verdict, figures, plots, the video) and run.mcap (Foxglove,
#    PlotJuggler); beside them run.csv, telemetry.csv, summary.json, the
#    trace, report.md and its plots;
#  - the cross-validation against the analytic model, with its plots and report.md;
#  - open-loop maneuvers (a fall from 1 degree, on-ground driving with a turn)
#    and the physics throughput.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$here/scripts/bootstrap.sh"
"$here/scripts/build.sh"
build="${TWIP_BUILD_DIR:-$here/build}"
out="$here/out/demo"
mkdir -p "$out" "$out/validate"
"$build/twip" demo --out "$out"
"$build/twip" validate --out "$out/validate" > "$out/validate/table.txt" 2>&1 || {
  cat "$out/validate/table.txt"; exit 1; }
"$build/twip" sim --model "$here/mjcf/scene.xml" --alpha0 1 --duration 1.5 --voltage 0,0 \
  --every 5 --csv "$out/fall.csv"
"$build/twip" sim --model "$here/mjcf/scene_ground.xml" --keyframe lying --duration 3 \
  --voltage 4,2 --every 5 --csv "$out/ground_turn.csv"
"$build/twip" bench --seconds 10 --repeats 3 --json > "$out/bench.json"
echo "demo: wrote $out/ (closed loop: run.mp4, report.html, run.mcap), $out/validate/ (table, plots, report.html),"
echo "      $out/fall.csv, $out/ground_turn.csv, $out/bench.json"
