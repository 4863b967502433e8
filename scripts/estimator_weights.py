#!/usr/bin/env python3
"""The CQLKF's lower weights on the twin: the lower model's one-step residual, and weight sets compared.

`residual RUN_DIR` reads a `twip run` directory's run.csv (true states, the
applied voltages) and the generated estimator header (the lower model (6.11)
A_l, B_l) and prints, per state, the RMS and mean of x[k+1] - (A_l x[k] +
B_l u_O[k]) over the armed ticks: how far the model the CQLKF predicts with
misses the twin in one 5 ms step, with u_O = u - u_F (6.10) and the currents
taken without the friction compensation's share (the model has no Coulomb
friction). These are the process noises the weights are set from
(estimator::TwinTunedInputs, docs/decisions.md).

`compare` runs each weight set (`--set NAME=JSON`, the JSON an
`estimator_weights` object of docs/scenarios.md; `current` = the generated
defaults (the preset "twin"), `table_c2` = the thesis's Table C.2 and
`previous` = the twin's weights before their rescaling, docs/decisions.md,
are built in) through
the checks the lower weights trade against each other, and prints one
markdown table per check:

- thesis: `reference_exact_clock.json` (the setting of Tables 6.1/6.2) over
  `--seeds`: per column the median and the number of seeds within the table;
- randomized: a `twip rollout` of `figure_eight.json` over `--robots` robots
  (masses, inertias, motors, radius, friction drawn, docs/scenarios.md):
  median and largest estimation errors, falls;
- 5.7.2 and 5.8.5 over seeds 1-20 and 1-11: settled / released within 6 s;
- pushes while balancing (PUSHES): rejected (the largest true tilt) or
  fallen (the true tilt when the fall detector fires, 40 deg limit);
- `spin_clock.json` (turning on the spot): largest tilt, tilt-rate and
  heading errors.

    scripts/estimator_weights.py residual RUN_DIR [--header build/estimator/generated/estimator/generated/runtime_params.h]
    scripts/estimator_weights.py compare [--set NAME=JSON ...] [--sets current,previous]
        [--seeds 1-10] [--robots 20] [--threads 2] [--twip build/twip] [--out out/estimator_weights]

Standard library only. Results are recorded in docs/estimator.md, where
tests/firmware/weights_test.cc holds those of `current` and `table_c2`.
"""
import argparse
import csv
import json
import math
import os
import re
import statistics
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HEADER = os.path.join(ROOT, "build", "estimator", "generated", "estimator", "generated",
                      "runtime_params.h")
# Table A.1 as the firmware's friction compensation uses it (controller/runtime).
R_M, D_C, N_WM, K_M, D_0, R_W, D_W = 1.5, 32.6e-3, (78 / 11) ** 2, 3.76e-3, 8.0, 0.033, 0.049
U_COULOMB = R_M * D_C / (N_WM * K_M)
STATES = ("alpha", "v_alpha", "v_d", "v_theta", "i_R", "i_L")

BUILT_IN = {
    "current": "twin",
    "table_c2": "table_c2",
    "previous": {"q_alpha": 1e-8, "q_valpha": 1e-4, "q_omega": 1e-3, "q_i": 1e-2, "r_Ed": 0.2,
                 "r_Gx": 8, "r_Gy": 8, "r_Sz": 1e4},
}
# Pushes while balancing, 3 s into balance_5deg.json: (duration [s], force [N]).
PUSHES = ((0.1, 1.0), (0.3, 1.0), (0.3, 1.25), (0.3, 1.5), (0.3, 3.0))
# Tables 6.1/6.2, RMS (summary.json's estimation.settled_rms keys).
THESIS = {"x_B_mm": 0.8, "y_B_mm": 1.0, "theta_deg": 0.44, "alpha_deg": 0.095,
          "v_alpha_dps": 0.58, "v_d_mmps": 1.9, "v_theta_dps": 1.1, "current_mA": 14}


def lower_model(header):
    """A_l (6 x 6) and B_l (6 x 2) from the generated header's kCqlkf initializer."""
    if not os.path.exists(header):
        sys.exit("estimator_weights: %s not found (build the project first)" % header)
    text = open(header).read()
    i = text.find("kCqlkf = {")
    if i < 0:
        sys.exit("estimator_weights: no kCqlkf in %s" % header)
    rows = [[float(v.rstrip("f")) for v in r.replace(" ", "").split(",") if v]
            for r in re.findall(r"\{([-0-9.e, f]+)\}", text[i:])]
    a = [r for r in rows if len(r) == 6][:6]
    b = [r for r in rows if len(r) == 2][:6]
    if len(a) != 6 or len(b) != 6:
        sys.exit("estimator_weights: %s: A_l or B_l not found in kCqlkf" % header)
    return a, b


def u_friction(w):
    return U_COULOMB * math.tanh(D_0 * w)


def residual(run_dir, header):
    a, b = lower_model(header)
    path = os.path.join(run_dir, "run.csv")
    if not os.path.exists(path):
        sys.exit("estimator_weights: %s not found (a `twip run --out` directory)" % path)
    rows = list(csv.DictReader(open(path)))

    def state(r):
        x = [float(r[k]) for k in STATES]
        wr = x[2] / R_W + D_W / R_W * x[3] - x[1]
        wl = x[2] / R_W - D_W / R_W * x[3] - x[1]
        x[4] -= u_friction(wr) / R_M
        x[5] -= u_friction(wl) / R_M
        return x, wr, wl

    res = [[] for _ in STATES]
    for k in range(len(rows) - 1):
        if int(rows[k]["mode"]) not in (1, 2, 4) or int(rows[k + 1]["mode"]) not in (1, 2, 4):
            continue
        x, wr, wl = state(rows[k])
        xn = state(rows[k + 1])[0]
        u = (float(rows[k]["u_R"]) - u_friction(wr), float(rows[k]["u_L"]) - u_friction(wl))
        for i in range(6):
            p = sum(a[i][j] * x[j] for j in range(6)) + b[i][0] * u[0] + b[i][1] * u[1]
            res[i].append(xn[i] - p)
    if not res[0]:
        sys.exit("estimator_weights: %s has no armed ticks" % path)
    units = ("rad", "rad/s", "m/s", "rad/s", "A", "A")
    print("| state | one-step residual RMS | mean | unit |")
    print("|---|---|---|---|")
    for i, name in enumerate(STATES):
        v = res[i]
        print("| %s | %.3g | %.2g | %s |" % (name, math.sqrt(sum(e * e for e in v) / len(v)),
                                           sum(v) / len(v), units[i]))
    print("(%d steps of %s)" % (len(res[0]), path))


def scenario(name, out, weights, tag="", **changes):
    """A copy of scenarios/NAME.json with absolute paths, the weights and changes, as out/NAMEtag.json."""
    src = os.path.join(ROOT, "scenarios", name + ".json")
    s = json.load(open(src))
    s["model"] = os.path.join(ROOT, "mjcf", s.get("model", "scene.xml"))
    tr = s.get("trajectory")
    if isinstance(tr, dict) and "file" in tr:
        tr["file"] = os.path.abspath(os.path.join(ROOT, "scenarios", tr["file"]))
    s["estimator_weights"] = weights
    s.update(changes)
    path = os.path.join(out, name + tag + ".json")
    json.dump(s, open(path, "w"), indent=1)
    return path


def twip(args, cmd):
    p = subprocess.run([args.twip] + cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit("estimator_weights: %s failed:\n%s" % (" ".join(cmd), p.stderr[-2000:]))


def run(args, scen, seed, out):
    twip(args, ["run", "--scenario", scen, "--seed", str(seed), "--out", out, "--no-report"])
    return json.load(open(os.path.join(out, "summary.json")))


def compare(args):
    sets = {}
    for n in [x for x in args.sets.split(",") if x]:
        if n not in BUILT_IN:
            sys.exit("estimator_weights: --sets: unknown '%s' (built in: %s)" % (n, ", ".join(BUILT_IN)))
        sets[n] = BUILT_IN[n]
    for spec in args.set:
        name, _, js = spec.partition("=")
        try:
            sets[name] = json.loads(js)
        except json.JSONDecodeError as e:
            sys.exit("estimator_weights: --set %s: not a JSON object (%s)" % (name, e))
    lo, _, hi = args.seeds.partition("-")
    seeds = list(range(int(lo), int(hi or lo) + 1))
    pool = ThreadPoolExecutor(args.threads)
    results = {}
    for name, w in sets.items():
        out = os.path.join(os.path.abspath(args.out), name)
        os.makedirs(out, exist_ok=True)
        thesis = scenario("reference_exact_clock", out, w)
        s572 = scenario("setpoint_5_7_2", out, w)
        s585 = scenario("trajectory_shift_5_8_5", out, w)
        pushes = [scenario("balance_5deg", out, w, "_push%d" % i, duration=6.0, pushes=[[3.0, d, f, 0.0]])
                  for i, (d, f) in enumerate(PUSHES)]
        spin = scenario("spin_clock", out, w)
        fig8 = scenario("figure_eight", out, w)
        jobs = {("thesis", s): (thesis, s) for s in seeds}
        jobs.update({("572", s): (s572, s) for s in range(1, 21)})
        jobs.update({("585", s): (s585, s) for s in range(1, 12)})
        jobs.update({("push%d" % i, 7): (p, 7) for i, p in enumerate(pushes)})
        jobs[("spin", 7)] = (spin, 7)
        futs = {k: pool.submit(run, args, sc, sd, os.path.join(out, "%s_%d" % k))
                for k, (sc, sd) in jobs.items()}
        ro = os.path.join(out, "rollout")
        twip(args, ["rollout", "--scenario", fig8, "--count", str(args.robots), "--threads",
                    str(args.threads), "--out", ro])
        r = {k: f.result() for k, f in futs.items()}
        r["rollout"] = list(csv.DictReader(open(os.path.join(ro, "summary.csv"))))
        results[name] = r
        print("estimator_weights: %s done" % name, file=sys.stderr)

    print("\nThe setting of Tables 6.1/6.2 (`reference_exact_clock.json`), seeds %d-%d: median RMS "
          "(seeds within the table)\n" % (seeds[0], seeds[-1]))
    cols = list(THESIS)
    print("| weights | " + " | ".join(cols) + " |")
    print("|---" * (len(cols) + 1) + "|")
    print("| thesis | " + " | ".join("%g" % THESIS[c] for c in cols) + " |")
    for name, r in results.items():
        e = [r[("thesis", s)]["estimation"]["settled_rms"] for s in seeds]
        print("| %s | " % name + " | ".join(
            "%.3g (%d)" % (statistics.median(x[c] for x in e), sum(x[c] <= THESIS[c] for x in e))
            for c in cols) + " |")
    print("\nRandomized robots (`figure_eight.json`, %d robots): median / largest RMS after settle_time\n"
          % args.robots)
    rc = [("est_pos_rms_settled_m", 1e3, "position mm"), ("est_theta_rms_settled_deg", 1, "theta deg"),
          ("est_alpha_rms_settled_deg", 1, "alpha deg"), ("est_v_d_rms_settled_mps", 1e3, "v_d mm/s"),
          ("est_i_rms_settled_A", 1e3, "currents mA")]
    print("| weights | falls | " + " | ".join(c[2] for c in rc) + " |")
    print("|---" * (len(rc) + 2) + "|")
    for name, r in results.items():
        rows = r["rollout"]
        cells = []
        for col, f, _ in rc:
            v = [float(x[col]) * f for x in rows if x[col] not in ("", "nan")]
            cells.append("%.3g / %.3g" % (statistics.median(v), max(v)))
        print("| %s | %d | %s |" % (name, sum(int(x["fell"]) for x in rows), " | ".join(cells)))
    print("\nControl through the firmware, the push and the spin\n")
    print("| weights | 5.7.2 settled within 6 s (of 20), median, max [s] | 5.8.5 released within 6 s "
          "(of 11), median, max [s] | 3 N push: true tilt at the fall detection [deg] | "
          "spin: max tilt [deg], tilt-rate, heading error RMS |")
    print("|---|---|---|---|---|")
    for name, r in results.items():
        a = [r[("572", s)]["setpoint_settled_after_s"] for s in range(1, 21)]
        a = [x if x is not None and x >= 0 else math.inf for x in a]
        b = [r[("585", s)]["trajectory_shift"]["governor_released_after_s"] for s in range(1, 12)]
        b = [x if x is not None and x >= 0 else math.inf for x in b]
        p3, sp = r[("push%d" % PUSHES.index((0.3, 3.0)), 7)], r[("spin", 7)]
        e = sp["estimation"]["settled_rms"]
        print("| %s | %d, %.2f, %.2f | %d, %.3f, %.3f | %s | %.1f, %.2f deg/s, %.2f deg |" % (
            name, sum(x <= 6 for x in a), statistics.median(a), max(a), sum(x <= 6 for x in b),
            statistics.median(b), max(b),
            "%.1f" % p3["alpha_at_fall_deg"] if p3["firmware_fall"] else "no fall",
            sp["max_abs_alpha_deg"], e["v_alpha_dps"], e["theta_deg"]))
    print("\nPushes while balancing (`balance_5deg.json`, 3 s in)\n")
    print("| push | " + " | ".join(results) + " |")
    print("|---" * (len(results) + 1) + "|")
    for i, (d, f) in enumerate(PUSHES):
        cells = []
        for r in results.values():
            p = r[("push%d" % i, 7)]
            cells.append("fell, detected at a true tilt of %.1f deg" % p["alpha_at_fall_deg"] if p["fell"]
                         else "rejected, largest tilt %.1f deg" % p["max_abs_alpha_deg"])
        print("| %g N x %g s | %s |" % (f, d, " | ".join(cells)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("residual")
    r.add_argument("run_dir")
    r.add_argument("--header", default=HEADER)
    c = sub.add_parser("compare")
    c.add_argument("--set", action="append", default=[], help="NAME=JSON estimator_weights object")
    c.add_argument("--sets", default="current,previous", help="built-in sets to include")
    c.add_argument("--seeds", default="1-10")
    c.add_argument("--robots", type=int, default=20)
    c.add_argument("--threads", type=int, default=2)
    c.add_argument("--twip", default=os.path.join(ROOT, "build", "twip"))
    c.add_argument("--out", default=os.path.join(ROOT, "out", "estimator_weights"))
    a = ap.parse_args()
    if a.cmd == "residual":
        residual(a.run_dir, a.header)
    else:
        if not os.path.exists(a.twip):
            sys.exit("estimator_weights: %s not found (build the twip target)" % a.twip)
        compare(a)


if __name__ == "__main__":
    main()
