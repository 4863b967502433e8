#!/usr/bin/env python3
"""Tables 5.1-style tracking errors per loop of a repeated trajectory run.

The thesis's Tables 5.1/5.2 are "one loop of the trajectory ... sliced out of
the experimental data" of a long run in which the section between two
equality points is repeated (5.4.1). This script does the same with a
`twip run` output directory of a scenario whose trajectory has `"repeat": R`
(e.g. scenarios/reference_loops.json): it reads run.csv (true state and the
firmware's desired point per tick) and summary.json, finds the start of
trajectory mode (the first tick in mode 4, the firmware's trajectory
timeline), cuts the run into the leading part, the R copies of the
repeatable section (`# repeat_k: k0 k1` of the trajectory file, rows of
dt_s) and the trailing part, and prints per piece the maximum and RMS of
true - desired of the states of Tables 5.1 and 5.2 (x_B, y_B, theta
wrapped, alpha; v_alpha, v_d, v_theta, i_R, i_L), over the ticks in
trajectory mode, next to the thesis's values.

    scripts/tracking_loops.py OUT_DIR --trajectory trajectory/reference/reference.csv
        [--json FILE]

Standard library only. Results: docs/firmware.md.
"""
import argparse
import csv
import json
import math
import sys

# Tables 5.1 and 5.2. Table 5.2 labels v_alpha and v_theta in deg/s, but its
# values (v_alpha rms 0.11 next to an alpha rms of 0.62 deg) only fit rad/s;
# they are compared as rad/s here (docs/firmware.md).
COLUMNS = [("x_mm", "x", 1e3), ("y_mm", "y", 1e3), ("theta_deg", "theta", 180 / math.pi),
           ("alpha_deg", "alpha", 180 / math.pi), ("v_alpha_rad_s", "v_alpha", 1.0),
           ("v_d_m_s", "v_d", 1.0), ("v_theta_rad_s", "v_theta", 1.0), ("i_R_A", "i_R", 1.0),
           ("i_L_A", "i_L", 1.0)]
THESIS = {"max": dict(zip([c[0] for c in COLUMNS], [17, 16, 5.4, 2.3, 0.49, 0.049, 0.88, 0.49, 0.49])),
          "rms": dict(zip([c[0] for c in COLUMNS], [7.3, 7.0, 2.1, 0.62, 0.11, 0.015, 0.14, 0.10, 0.094]))}


def repeat_section(path):
    dt, k = None, None
    with open(path) as f:
        for line in f:
            if not line.startswith("#"):
                break
            key, _, value = line[1:].partition(":")
            if key.strip() == "dt_s":
                dt = float(value)
            elif key.strip() == "repeat_k":
                k = [int(v) for v in value.split()]
    if dt is None or k is None or len(k) != 2 or not k[0] < k[1]:
        sys.exit(f"{path}: needs '# dt_s:' and '# repeat_k: k0 k1' header lines (docs/trajectory.md)")
    return dt, k[0], k[1]


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def stats(rows):
    out = {"ticks": len(rows), "max": {}, "rms": {}}
    for j, (name, _, scale) in enumerate(COLUMNS):
        v = [r[j] for r in rows]
        out["max"][name] = scale * max(abs(x) for x in v)
        out["rms"][name] = scale * math.sqrt(sum(x * x for x in v) / len(v))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out_dir")
    ap.add_argument("--trajectory", required=True, help="the trajectory file the scenario repeats")
    ap.add_argument("--json", help="write the table as JSON here too")
    a = ap.parse_args()
    dt, k0, k1 = repeat_section(a.trajectory)
    with open(f"{a.out_dir}/summary.json") as f:
        summary = json.load(f)
    ticks = []  # (t, true - desired of each column)
    with open(f"{a.out_dir}/run.csv") as f:
        reader = csv.DictReader(f)
        missing = [f"des_{c[1]}" for c in COLUMNS if f"des_{c[1]}" not in reader.fieldnames]
        if missing:
            sys.exit(f"{a.out_dir}/run.csv: no column {', '.join(missing)} (a run of an older twip)")
        for r in reader:
            if r["mode"] != "4":
                continue
            e = [float(r[c[1]]) - float(r[f"des_{c[1]}"]) for c in COLUMNS]
            e[2] = wrap(e[2])
            ticks.append((float(r["t_tick"]), *e))
    if not ticks:
        sys.exit(f"{a.out_dir}/run.csv: no tick in trajectory mode (mode 4)")
    t0 = ticks[0][0]
    period = (k1 - k0) * dt
    first = t0 + k0 * dt
    n_loops = int(math.floor((ticks[-1][0] - first) / period + 1e-9)) if ticks[-1][0] > first else 0
    pieces = [("lead (0 to k0)", t0, first)]
    for i in range(n_loops):
        pieces.append((f"loop {i + 1}", first + i * period, first + (i + 1) * period))
    pieces.append(("tail", first + n_loops * period, float("inf")))
    table = []
    for name, lo, hi in pieces:
        rows = [x[1:] for x in ticks if lo <= x[0] < hi]
        if rows:
            table.append({"piece": name, "from_s": lo, "to_s": hi if hi != float("inf") else ticks[-1][0],
                          **stats(rows)})
    print(f"{a.out_dir}: trajectory mode from {t0:.3f} s, section {period:.2f} s; "
          f"clock optimizations in the run: {summary.get('estimator', {}).get('clock_optimizations', '?')}")
    names = [c[0] for c in COLUMNS]
    print("max |e| and rms(e) per piece: " + ", ".join(names))
    for r in [{"piece": "thesis 5.1/5.2", "from_s": float("nan"), "to_s": float("nan"), **THESIS}] + table:
        print(f"{r['piece']:<15} {r['from_s']:6.1f}-{r['to_s']:6.1f} s  max " +
              " ".join(f"{r['max'][n]:.3g}" for n in names) + "  | rms " +
              " ".join(f"{r['rms'][n]:.3g}" for n in names))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(table, f, indent=1)


if __name__ == "__main__":
    main()
