#!/usr/bin/env python3
"""Where the twin's estimation and tracking errors come from: one sensor error at a time.

Runs `twip run` on a scenario (default: the reference trajectory with the
exact clock parameters, the setting of the thesis's Tables 6.1/6.2) once as
it is and once per variant in which some of the drawn sensor errors of the
plugins (plugins/README.md) are fixed to zero in a copy of mjcf/ (nothing in
mjcf/ is changed), and prints, per run, the columns of Tables 6.1/6.2
(estimate - truth, RMS and max over the armed ticks after settle_time, as
summary.json's estimation.settled_rms) and of Tables 5.1/5.2 (tracking,
summary.json's trajectory_tracking), plus regressions that name the error
sources: the tilt-rate error against the heading rate (a gyro misalignment
about the chip's z axis couples the heading rate into the tilt rate) and the
tilt error against the speed (a wheel-radius error of the encoders).

    scripts/estimation_error_sources.py [--twip build/twip]
        [--scenario scenarios/reference_exact_clock.json] [--out out/error_sources]
        [--seeds 7,1,2] [--variants all]

Standard library only. Results are recorded in docs/estimator.md.
"""
import argparse
import csv
import json
import math
import os
import shutil
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# name -> {plugin instance in mjcf/twip.xml: {config key: value}}
VARIANTS = {
    "as drawn": {},
    "encoders: radius_error 0": {
        "encoder_R": {"radius_error": "0"}, "encoder_L": {"radius_error": "0"}},
    "gyro: misalign 0": {"gyro": {"misalign": "0 0 0"}},
    "gyro: kg 0": {"gyro": {"kg": "0 0 0 0 0 0 0 0 0"}},
    "gyro: scale 0": {"gyro": {"scale": "0 0 0"}},
    "accelerometer: misalign, scale 0": {
        "accelerometer": {"misalign": "0 0 0", "scale": "0 0 0"}},
    "gyro misalign 0, encoders radius_error 0": {
        "gyro": {"misalign": "0 0 0"},
        "encoder_R": {"radius_error": "0"}, "encoder_L": {"radius_error": "0"}},
    "all of the above 0": {
        "encoder_R": {"radius_error": "0"}, "encoder_L": {"radius_error": "0"},
        "gyro": {"misalign": "0 0 0", "kg": "0 0 0 0 0 0 0 0 0", "scale": "0 0 0"},
        "accelerometer": {"misalign": "0 0 0", "scale": "0 0 0"}},
}

# Friction compensation's share of the current (summary.json adds it back, sim/run.cc).
R_M, D_C, N_WM, K_M, D_0, R_W, D_W = 1.5, 32.6e-3, (78 / 11) ** 2, 3.76e-3, 8.0, 0.033, 0.049
U_COULOMB = R_M * D_C / (N_WM * K_M)


def make_mjcf(dst, edits):
    """Copies mjcf/ to dst with `edits` added as <config> lines of the named plugin instances."""
    if os.path.exists(dst):
        shutil.rmtree(dst)
    shutil.copytree(os.path.join(ROOT, "mjcf"), dst)
    path = os.path.join(dst, "twip.xml")
    xml = open(path).read()
    for instance, keys in edits.items():
        tag = '<plugin name="%s" ' % instance
        if xml.count(tag) != 1:
            sys.exit("estimation_error_sources: mjcf/twip.xml has %d plugin instances named '%s'"
                     % (xml.count(tag), instance))
        i = xml.index(tag)
        j = xml.index(">", i) + 1
        lines = "".join('\n      <config key="%s" value="%s"/>' % kv for kv in keys.items())
        xml = xml[:j] + lines + xml[j:]
    open(path, "w").write(xml)


def scenario_for(base, mjcf_dir, dst):
    s = json.load(open(base))
    s["model"] = os.path.join(mjcf_dir, s.get("model", "scene.xml"))
    tr = s.get("trajectory")
    if isinstance(tr, dict) and "file" in tr:
        tr["file"] = os.path.abspath(os.path.join(os.path.dirname(base), tr["file"]))
    json.dump(s, open(dst, "w"), indent=1)
    return s.get("settle_time", 5.0)


def fit(xs, ys):
    """Least-squares slope and intercept of ys on xs."""
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    sxy = sum((x - mx) * (y - my) for x, y in zip(xs, ys))
    b = sxy / sxx if sxx > 0 else 0.0
    return b, my - b * mx


def tables(run_dir, settle):
    rows = list(csv.DictReader(open(os.path.join(run_dir, "run.csv"))))
    err = {k: [] for k in ("x_B", "y_B", "theta", "alpha", "v_alpha", "v_d", "v_theta", "i")}
    vth, vd, eva, ea = [], [], [], []
    w_prev = {"R": 0.0, "L": 0.0}
    for r in rows:
        g = {k: float(v) for k, v in r.items()}
        # u_F of the voltage applied since the last tick: the last tick's wheel speeds.
        w_last = dict(w_prev)
        for side, sgn in (("R", 1), ("L", -1)):
            w_prev[side] = g["est_v_d"] / R_W + sgn * D_W / R_W * g["est_v_theta"] - g["est_v_alpha"]
        if int(r["mode"]) not in (1, 2, 4) or float(r["t_tick"]) < settle:
            continue
        err["x_B"].append(g["est_x"] - g["x"])
        err["y_B"].append(g["est_y"] - g["y"])
        err["theta"].append(math.remainder(g["est_theta"] - g["theta"], 2 * math.pi))
        for k in ("alpha", "v_alpha", "v_d", "v_theta"):
            err[k].append(g["est_" + k] - g[k])
        for side in ("R", "L"):
            err["i"].append(g["est_i_" + side] + U_COULOMB * math.tanh(D_0 * w_last[side]) / R_M
                            - g["i_" + side])
        vth.append(g["v_theta"])
        vd.append(g["v_d"])
        eva.append(g["est_v_alpha"] - g["v_alpha"])
        ea.append(g["est_alpha"] - g["alpha"])
    rms = {k: math.sqrt(sum(e * e for e in v) / len(v)) for k, v in err.items()}
    mx = {k: max(abs(e) for e in v) for k, v in err.items()}
    s = json.load(open(os.path.join(run_dir, "summary.json")))
    return rms, mx, s["trajectory_tracking"], fit(vth, eva)[0], fit(vd, ea)[0]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--twip", default=os.path.join(ROOT, "build", "twip"))
    ap.add_argument("--scenario", default=os.path.join(ROOT, "scenarios", "reference_exact_clock.json"))
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "error_sources"))
    ap.add_argument("--seeds", default="", help="comma-separated seeds (default: the scenario's)")
    ap.add_argument("--variants", default="all", help="'all' or comma-separated indices into the list")
    a = ap.parse_args()
    if not os.path.exists(a.twip):
        sys.exit("estimation_error_sources: %s not found (build the twip target)" % a.twip)
    if not os.path.exists(a.scenario):
        sys.exit("estimation_error_sources: scenario %s not found" % a.scenario)
    names = list(VARIANTS)
    if a.variants != "all":
        names = [names[int(i)] for i in a.variants.split(",")]
    seeds = [s for s in a.seeds.split(",") if s] or [None]
    os.makedirs(a.out, exist_ok=True)
    deg = 180 / math.pi
    print("| run | seed | x_B mm | y_B mm | theta deg | alpha deg | v_alpha deg/s | v_d mm/s | "
          "v_theta deg/s | currents mA | max x_B, y_B mm | max theta, alpha deg | "
          "max v_alpha deg/s, v_d mm/s, v_theta deg/s, currents mA | "
          "tracking max x, y mm, theta deg | tracking rms x, y mm, theta deg | "
          "v_alpha err per heading rate | alpha err per speed rad/(m/s) |")
    print("|---" * 17 + "|")
    for vi, name in enumerate(names):
        for seed in seeds:
            tag = "v%d" % list(VARIANTS).index(name) + ("_s%s" % seed if seed else "")
            mjcf = os.path.join(os.path.abspath(a.out), "mjcf_" + tag)
            make_mjcf(mjcf, VARIANTS[name])
            scen = os.path.join(os.path.abspath(a.out), tag + ".json")
            settle = scenario_for(os.path.abspath(a.scenario), mjcf, scen)
            run_dir = os.path.join(a.out, tag)
            cmd = [a.twip, "run", "--scenario", scen, "--out", run_dir, "--no-report"]
            if seed:
                cmd += ["--seed", seed]
            p = subprocess.run(cmd, capture_output=True, text=True)
            if p.returncode != 0:
                sys.exit("estimation_error_sources: %s failed:\n%s" % (" ".join(cmd), p.stderr))
            rms, mx, tr, k_va, k_a = tables(run_dir, settle)
            print("| %s | %s | %.2f | %.2f | %.2f | %.3f | %.2f | %.2f | %.2f | %.1f | %.1f, %.1f | "
                  "%.2f, %.2f | %.2f, %.1f, %.2f, %.0f | %.1f, %.1f, %.2f | %.2f, %.2f, %.2f | %.4f | %.4f |" % (
                      name, seed or "scenario", rms["x_B"] * 1e3, rms["y_B"] * 1e3,
                      rms["theta"] * deg, rms["alpha"] * deg, rms["v_alpha"] * deg,
                      rms["v_d"] * 1e3, rms["v_theta"] * deg, rms["i"] * 1e3,
                      mx["x_B"] * 1e3, mx["y_B"] * 1e3, mx["theta"] * deg, mx["alpha"] * deg,
                      mx["v_alpha"] * deg, mx["v_d"] * 1e3, mx["v_theta"] * deg, mx["i"] * 1e3,
                      tr["max"]["x_mm"], tr["max"]["y_mm"], tr["max"]["theta_deg"],
                      tr["rms"]["x_mm"], tr["rms"]["y_mm"], tr["rms"]["theta_deg"], k_va, k_a))
            sys.stdout.flush()


if __name__ == "__main__":
    main()
