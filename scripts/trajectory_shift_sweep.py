#!/usr/bin/env python3
"""The 5.8.5 trajectory experiment with the shift at many times (docs/controller.md).

Runs `twip experiment trajectory --trajectory FILE --shift-time T
--duration T+AFTER --no-plots --out OUT/shift_T` for each T and prints one
table row per run: the desired v_d and the dynamic set's eta_L at the shift
(CSV columns v_d_des, eta_L_dal), the range of the selected governor's
eta_S while it is active, max |e_C,d| and max |e_C,d| / sqrt(eta_S) (JSON),
when the governor lets go, how often the static set's reference equilibrium
is inside its EDoA (status_sal 0-2) and the largest V(e_C) / eta_L of the
static set while the governor is active (the thesis: "V_eT of both methods
never exceeds the limiting level set") and its ratio to the dynamic set's
largest eta_S, then a summary (with the largest overspeed v_d - v_d,des per
sqrt of that eta_S).

Usage (from the worktree, after building):
  python3 scripts/trajectory_shift_sweep.py --trajectory trajectory/reference/reference.csv \
      --times 1:76:1 --out out/shift_sweep
Standard library only.
"""
import argparse
import csv
import json
import math
import os
import statistics
import subprocess
import sys


def parse_times(text):
    try:
        parts = [float(p) for p in text.split(":")]
    except ValueError:
        sys.exit(f"--times '{text}': expected FIRST:LAST:STEP in seconds, e.g. 1:76:1")
    if len(parts) != 3 or parts[2] <= 0 or parts[1] < parts[0]:
        sys.exit(f"--times '{text}': expected FIRST:LAST:STEP with STEP > 0 and LAST >= FIRST")
    first, last, step = parts
    n = int(math.floor((last - first) / step + 1e-9)) + 1
    return [round(first + i * step, 6) for i in range(n)]


def run_one(args, t):
    out = os.path.join(args.out, f"shift_{t:g}")
    cmd = [args.twip, "experiment", "trajectory", "--trajectory", args.trajectory,
           "--shift-time", f"{t:g}", "--duration", f"{t + args.after:g}", "--no-plots",
           "--out", out]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"shift {t:g} s: '{' '.join(cmd)}' failed ({p.returncode}):\n{p.stderr}")
    m = json.load(open(os.path.join(out, "trajectory.json")))["metrics"]
    with open(os.path.join(out, "trajectory.csv")) as f:
        rows = [r for r in csv.DictReader(f) if float(r["t"]) >= t - 1e-9]
    active = [r for r in rows if r["active"] == "1"]
    eta_s = [float(r["eta_S"]) for r in active]
    sal_ratio = [float(r["V_T_sal"]) / float(r["eta_L_sal"]) for r in active]
    eta_s_dal = max((float(r["eta_S_dal"]) for r in active), default=0.0)
    overspeed = max((float(r["v_d"]) - float(r["v_d_des"]) for r in active), default=0.0)
    return {
        "t": t,
        "v_d_des": float(rows[0]["v_d_des"]),
        "eta_L": float(rows[0]["eta_L_dal"]),
        "eta_S_lo": min(eta_s, default=0.0),
        "eta_S_hi": max(eta_s, default=0.0),
        "e_C_d": m["max_e_C_d_m"],
        "per_sqrt": m["max_e_C_d_per_sqrt_eta_S_m"],
        "released": m["governor_released_after_s"],
        "tilt": m["max_tilt_deg"],
        "v_max": m["max_v_d_m_s"],
        "saturated": m["saturated_steps"],
        "V_over_eta_L": m["max_V_T_over_eta_L"],
        "active": len(active),
        "sal_in": sum(1 for r in active if r["status_sal"] in ("0", "1", "2")),
        "sal_selected": sum(1 for r in active if r["method"] == "0"),
        "sal_max_ratio": max(sal_ratio, default=0.0),
        "eta_S_dal": eta_s_dal,
        "overspeed": overspeed,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--twip", default="build/twip", help="the twip binary (default build/twip)")
    ap.add_argument("--trajectory", default="trajectory/reference/reference.csv")
    ap.add_argument("--times", default="1:76:1", help="FIRST:LAST:STEP shift times [s]")
    ap.add_argument("--after", type=float, default=8.0, help="simulated time after the shift [s]")
    ap.add_argument("--out", required=True, help="directory for the runs' CSV and JSON")
    args = ap.parse_args()
    if not os.path.isfile(args.twip) or not os.access(args.twip, os.X_OK):
        sys.exit(f"--twip '{args.twip}': not an executable (build it: cmake --build build --target twip)")
    if not os.path.isfile(args.trajectory):
        sys.exit(f"--trajectory '{args.trajectory}': no such file")
    if args.after <= 0:
        sys.exit("--after: must be > 0 s")
    results = [run_one(args, t) for t in parse_times(args.times)]
    print("| shift [s] | v_d des [m/s] | eta_L | eta_S active | max &#124;e_C,d&#124; [m] | per sqrt(eta_S) [m] "
          "| released after [s] | tilt [deg] | max v_d [m/s] | SAL e_R in EDoA / active | SAL max V/eta_L "
          "| that / max DAL eta_S |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in results:
        rel = "active" if r["released"] is None else f"{r['released']:.2f}"
        print(f"| {r['t']:g} | {r['v_d_des']:.2f} | {r['eta_L']:.2f} | {r['eta_S_lo']:.2f}-{r['eta_S_hi']:.2f} "
              f"| {r['e_C_d']:.3f} | {r['per_sqrt']:.4f} | {rel} | {r['tilt']:.1f} | {r['v_max']:.2f} "
              f"| {r['sal_in']} / {r['active']} | {r['sal_max_ratio']:.2f} "
              f"| {r['sal_max_ratio'] / r['eta_S_dal'] if r['eta_S_dal'] > 0 else float('nan'):.2f} |")
    e = [r["e_C_d"] for r in results]
    k = sorted(r["sal_max_ratio"] / r["eta_S_dal"] for r in results if r["eta_S_dal"] > 0)
    w = sorted(r["overspeed"] / math.sqrt(r["eta_S_dal"]) for r in results if r["eta_S_dal"] > 0)
    q = [r["per_sqrt"] for r in results]
    released = [r["released"] for r in results]
    print(f"\n{len(results)} runs: max |e_C,d| {min(e):.3f} to {max(e):.3f} m (median "
          f"{statistics.median(e):.3f}), below 0.15 m in {sum(1 for x in e if x < 0.15)}; per "
          f"sqrt(eta_S) {min(q):.4f} to {max(q):.4f} m; governor released within 6 s in "
          f"{sum(1 for x in released if x is not None and x <= 6.0)}, still active after "
          f"{args.after:g} s in {sum(1 for x in released if x is None)}; max V(e_C)/eta_L "
          f"{max(r['V_over_eta_L'] for r in results):.3f}; saturated steps "
          f"{sum(r['saturated'] for r in results)}; static set selected in "
          f"{sum(r['sal_selected'] for r in results)} of {sum(r['active'] for r in results)} active "
          f"samples, its V(e_C)/eta_L up to {min(r['sal_max_ratio'] for r in results):.2f}-"
          f"{max(r['sal_max_ratio'] for r in results):.2f} (per run), per largest eta_S of the dynamic "
          f"set {k[0]:.2f} to {k[-1]:.2f} (median {statistics.median(k):.2f}); largest v_d - v_d,des per "
          f"sqrt of that eta_S {w[0]:.3f} to {w[-1]:.3f} m/s (median {statistics.median(w):.3f})")


if __name__ == "__main__":
    main()
