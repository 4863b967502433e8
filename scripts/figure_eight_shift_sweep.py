#!/usr/bin/env python3
"""The 5.8.5 shift on analytic figure eights through the firmware (docs/controller.md).

For every combination of size A (half_width; half_height A/2), mean speed
(the period is the eight's length over it), orientation and shift time,
writes a scenario from --scenario (default scenarios/trajectory_shift_5_8_5.json)
with its trajectory replaced by
  {"t": 3, "figure_eight": {"half_width": A, "half_height": A/2, "period": P,
   "ramp": RAMP, "duration": T_SHIFT + AFTER + 4}, "offset": {"theta_deg": ROT},
   "shift": {"t": T_SHIFT, "x": 1.5, "y": 1.5}}
(the robot starting on the eight's start heading ROT + 45 deg), runs
`twip run --scenario S --out OUT/NAME --no-report` and prints one row per run
from summary.json's `trajectory_shift`: when the governor lets go, max
|e_C,d|, max V(e_C) / eta_L of the allocation used, the tilt, saturated ticks,
whether the robot fell, and (from run.csv) the median angle between the
robot's heading and the line of sight to its desired point over the last
8 s while the governor is active and the point more than 0.5 m away. Eights whose reference goes beyond the trajectory
limits of Section 4.2 are refused by `twip run` (exit 1); they are counted
with the limit named. Then a summary.

Usage (from the worktree, after building; about 1 min for the default grid):
  python3 scripts/figure_eight_shift_sweep.py --out out/eight_sweep
Standard library only.
"""
import argparse
import csv
import itertools
import json
import math
import os
import statistics
import subprocess
import sys


def floats(text, name):
    try:
        return [float(v) for v in text.split(",")]
    except ValueError:
        sys.exit(f"--{name} '{text}': expected comma-separated numbers")


def eight_length(a, b, n=4000):
    # Length of the lemniscate of Gerono x = a sin s, y = b sin 2s.
    length, px, py = 0.0, 0.0, 0.0
    for k in range(n + 1):
        s = 2.0 * math.pi * k / n
        x, y = a * math.sin(s), b * math.sin(2.0 * s)
        if k:
            length += math.hypot(x - px, y - py)
        px, py = x, y
    return length


def line_of_sight_offset(run_csv, last=8.0):
    # Median |angle to the desired point - heading| [deg]; None if no such tick.
    with open(run_csv) as f:
        rows = list(csv.DictReader(f))
    t_end = float(rows[-1]["t"])
    off = []
    for r in rows:
        if float(r["t"]) < t_end - last or r["governor"] == "0":
            continue
        dx, dy = float(r["des_x"]) - float(r["x"]), float(r["des_y"]) - float(r["y"])
        if math.hypot(dx, dy) > 0.5:
            a = math.atan2(dy, dx) - float(r["theta"])
            off.append(abs(math.degrees(math.remainder(a, 2.0 * math.pi))))
    return statistics.median(off) if off else None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="scenarios/trajectory_shift_5_8_5.json")
    ap.add_argument("--sizes", default="1,1.5,2", help="half widths A [m]")
    ap.add_argument("--speeds", default="0.3,0.4,0.45,0.5", help="mean speeds [m/s]")
    ap.add_argument("--rotations", default="-45,45,135,-135", help="offset.theta_deg")
    ap.add_argument("--shift-times", default="1,4,6", help="shift.t [s after the start]")
    ap.add_argument("--ramp", type=float, default=3.0)
    ap.add_argument("--after", type=float, default=16.0, help="simulated time after the shift [s]")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--twip", default="build/twip")
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    try:
        base = json.load(open(args.scenario))
    except (OSError, ValueError) as e:
        sys.exit(f"{args.scenario}: {e}")
    os.makedirs(args.out, exist_ok=True)
    rows, refused = [], []
    grid = itertools.product(floats(args.sizes, "sizes"), floats(args.speeds, "speeds"),
                             floats(args.rotations, "rotations"),
                             floats(args.shift_times, "shift-times"))
    for a, speed, rot, t_shift in grid:
        period = round(eight_length(a, a / 2) / speed, 2)
        s = dict(base)
        s["seed"] = args.seed
        s["duration"] = t_shift + args.after
        s["start"] = {"alpha_deg": 0, "theta_deg": rot + 45}
        s["trajectory"] = {
            "t": 3, "figure_eight": {"half_width": a, "half_height": a / 2, "period": period,
                                     "ramp": args.ramp, "duration": t_shift + args.after + 4},
            "offset": {"theta_deg": rot}, "shift": {"t": t_shift, "x": 1.5, "y": 1.5}}
        name = f"A{a:g}_v{speed:g}_rot{rot:g}_t{t_shift:g}"
        path = os.path.join(args.out, name + ".json")
        with open(path, "w") as f:
            json.dump(s, f, indent=1)
        out = os.path.join(args.out, name)
        p = subprocess.run([args.twip, "run", "--scenario", path, "--out", out, "--no-report"],
                           capture_output=True, text=True)
        label = f"A {a:g} m, {speed:g} m/s (period {period:g} s), rot {rot:g} deg, shift at {t_shift:g} s"
        if p.returncode != 0:
            why = p.stderr.strip().splitlines()[-1] if p.stderr.strip() else f"exit {p.returncode}"
            if "beyond the trajectory limit" not in why:
                sys.exit(f"{label}: twip run failed ({p.returncode}): {why}")
            refused.append((label, why[why.find("Section 4.2: ") + 13:why.find("; a longer")]))
            continue
        d = json.load(open(os.path.join(out, "summary.json")))
        t = d["trajectory_shift"]
        rows.append({"label": label, "released": t["governor_released_after_s"],
                     "e_C_d": t["max_e_C_d_m"], "V_eta_L": t["max_V_over_eta_L"],
                     "tilt": t["max_alpha_deg"], "saturated": t["saturated_ticks"],
                     "fell": d["fell"], "los": line_of_sight_offset(os.path.join(out, "run.csv"))})
    print("| eight | released after [s] | max |e_C,d| [m] | max V/eta_L | tilt [deg] | saturated "
          "| fell | line of sight off heading, last 8 s [deg] |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        rel = f"{r['released']:.3f}" if r["released"] >= 0 else "active"
        los = f"{r['los']:.0f}" if r["los"] is not None else "-"
        print(f"| {r['label']} | {rel} | {r['e_C_d']:.3f} | {r['V_eta_L']:.2f} | {r['tilt']:.1f} "
              f"| {r['saturated']} | {r['fell']} | {los} |")
    for label, why in refused:
        print(f"refused: {label}: {why}")
    if not rows:
        return
    e = [r["e_C_d"] for r in rows]
    print(f"\n{len(rows)} runs, {len(refused)} eights refused; max |e_C,d| {min(e):.3f} to "
          f"{max(e):.3f} m (median {statistics.median(e):.3f}), below 0.15 m in "
          f"{sum(v < 0.15 for v in e)}; released within 6 s in "
          f"{sum(0 <= r['released'] <= 6 for r in rows)}, still active at the end in "
          f"{sum(r['released'] < 0 for r in rows)}; all three of 5.8.5 (within 6 s, "
          f"below 0.15 m, V <= eta_L) in "
          f"{sum(0 <= r['released'] <= 6 and r['e_C_d'] < 0.15 and r['V_eta_L'] <= 1 for r in rows)}; "
          f"V above eta_L in {sum(r['V_eta_L'] > 1 for r in rows)}; fell in "
          f"{sum(bool(r['fell']) for r in rows)}; saturated in {sum(r['saturated'] > 0 for r in rows)}")
    los = [r["los"] for r in rows if r["released"] < 0 and r["los"] is not None]
    if los:
        print(f"still active: line of sight off heading over the last 8 s, median per run "
              f"{min(los):.0f} to {max(los):.0f} deg (median {statistics.median(los):.0f})")


if __name__ == "__main__":
    main()
