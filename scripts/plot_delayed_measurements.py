#!/usr/bin/env python3
"""Figs. 6.1 and 6.8 of the thesis from two runs: x_B with the tracker's delayed samples.

For a run of baseline (a) (each tracker packet used at its arrival, Fig.
6.1) and one of the CQLKF (each packet at its image's local step, Fig. 6.8)
of the same scenario, plots over a time window the true x_B, the estimated
x_B and the tracker's samples twice: at the time the image was taken
(asterisks) and at the time its packet reached the robot (circles), as the
thesis's figures do. Reads each run's run.csv (t, x, est_x) and tracker.csv
(t, x, t_arrival).

    .venv/bin/python scripts/plot_delayed_measurements.py --at-arrival DIR_A --cqlkf DIR_C
        [--from 12.0] [--to 14.0] --out docs/img/fig61_fig68.png

Without --from/--to the window is the 2 s of the CQLKF run in which the
true speed is highest on average.
"""
import argparse
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path):
    if not os.path.exists(path):
        sys.exit("plot_delayed_measurements: %s not found (a `twip run --out` directory)" % path)
    with open(path) as f:
        return list(csv.DictReader(f))


def fastest_window(run, length):
    t = [float(r["t"]) for r in run]
    v = [math.hypot(float(r["x"]) - float(p["x"]), float(r["y"]) - float(p["y"])) for p, r in zip(run, run[1:])]
    dt = t[1] - t[0]
    n = max(1, int(round(length / dt)))
    best, at, s = -1.0, 0, sum(v[:n])
    for i in range(len(v) - n):
        if s > best:
            best, at = s, i
        s += v[i + n] - v[i]
    return t[at], t[at] + length, best / length


def panel(ax, run, trk, t0, t1, title):
    rows = [r for r in run if t0 <= float(r["t"]) <= t1]
    t = [float(r["t"]) for r in rows]
    ax.plot(t, [1e3 * float(r["x"]) for r in rows], color="black", lw=1.2, label="true x_B")
    ax.plot(t, [1e3 * float(r["est_x"]) for r in rows], color="tab:blue", lw=1.2, label="estimated x_B")
    img = [r for r in trk if r["t_arrival"] not in ("", "-1") and t0 <= float(r["t"]) <= t1]
    ax.plot([float(r["t"]) for r in img], [1e3 * float(r["x"]) for r in img], "*", color="tab:orange",
            ms=6, label="tracker, at the image")
    arr = [r for r in img if float(r["t_arrival"]) <= t1]
    ax.plot([float(r["t_arrival"]) for r in arr], [1e3 * float(r["x"]) for r in arr], "o", mfc="none",
            color="tab:red", ms=5, label="tracker, at arrival")
    err = [1e3 * (float(r["est_x"]) - float(r["x"])) for r in rows]
    ax.set_title("%s: x_B estimate - truth rms %.1f mm in this window" % (
        title, math.sqrt(sum(e * e for e in err) / len(err))))
    ax.set_ylabel("x_B [mm]")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--at-arrival", required=True, help="run directory of baseline (a)")
    ap.add_argument("--cqlkf", required=True, help="run directory of the CQLKF")
    ap.add_argument("--from", dest="t0", type=float)
    ap.add_argument("--to", dest="t1", type=float)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    run_a, trk_a = read(os.path.join(a.at_arrival, "run.csv")), read(os.path.join(a.at_arrival, "tracker.csv"))
    run_c, trk_c = read(os.path.join(a.cqlkf, "run.csv")), read(os.path.join(a.cqlkf, "tracker.csv"))
    if a.t0 is None or a.t1 is None:
        t0, t1, v = fastest_window(run_c, 2.0)
        print("window %.2f-%.2f s (mean speed %.2f m/s)" % (t0, t1, v))
    else:
        t0, t1 = a.t0, a.t1
    fig, axes = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    panel(axes[0], run_a, trk_a, t0, t1, "baseline (a), each packet at arrival (Fig. 6.1)")
    panel(axes[1], run_c, trk_c, t0, t1, "CQLKF, each packet at its image's step (Fig. 6.8)")
    axes[1].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)
    print("wrote %s" % a.out)


if __name__ == "__main__":
    main()
