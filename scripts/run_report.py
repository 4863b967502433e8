#!/usr/bin/env python3
"""Report of a closed-loop run of `twip run --out DIR`: DIR/report.md and its plots.

Reads DIR/summary.json, run.csv (truth, what the firmware applied and
estimated), trace.csv and trace.json (full-precision state, applied voltages,
governor values, set points), tracker.csv (tracker images and their packets)
and writes DIR/report.md with DIR/plots/*.png:
  states.png      x, y, theta, alpha, v_d: truth, estimate, set point
  errors.png      control errors to the set point (distance, heading) and tilt
  inputs.png      terminal voltages and armature currents with their limits
  governor.png    command governor status; V(e), V(e_C) against eta_S, eta_L (5.25, 5.6)
  estimation.png  estimate minus ground truth
  delays.png      tracker packet delays (image to last byte at the robot)
  power.png       power flows (Fig. 3.4): P_in, P_diss,fric, P_diss,res, P_conv (3.99)-(3.102)
Run by `twip run` (and `twip report DIR`); by hand:
    .venv/bin/python scripts/run_report.py DIR
"""
import csv
import json
import math
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

MODES = {0: "idle", 1: "balancing", 2: "set point", 3: "fallen"}
GOVERNOR = {0: "inactive", 1: "temporary", 2: "reference only", 3: "outside DoA"}
DEG = 180.0 / math.pi


def fail(msg):
    raise SystemExit(f"run_report.py: {msg}")


def read_csv(path):
    if not path.exists():
        fail(f"{path}: missing; is {path.parent} the --out folder of `twip run`?")
    with path.open() as f:
        rows = list(csv.reader(f))
    if len(rows) < 2:
        fail(f"{path}: no data rows")
    header = rows[0]
    try:
        data = np.array([[float(v) for v in r] for r in rows[1:] if r], dtype=float)
    except ValueError as e:
        fail(f"{path}: a value is not a number ({e}); rerun `twip run`")
    if data.shape[1] != len(header):
        fail(f"{path}: rows do not have the {len(header)} columns of the header")
    return {name: data[:, i] for i, name in enumerate(header)}


def wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def shade_modes(ax, t, mode):
    """Background bands per firmware mode (none with another controller: nan)."""
    if np.all(np.isnan(mode)):
        return
    colors = {0: "#dddddd", 1: None, 2: "#e6f0ff", 3: "#ffd9d9"}
    start = 0
    for k in range(1, len(t) + 1):
        if k == len(t) or mode[k] != mode[start]:
            c = colors.get(int(mode[start]))
            if c:
                ax.axvspan(t[start], t[k - 1], color=c, lw=0, zorder=0)
            start = k


def save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_states(run, tr, out):
    t = run["t"]
    fig, ax = plt.subplots(5, 1, figsize=(9, 11), sharex=True)
    for a in ax:
        shade_modes(a, t, run["mode"])
    sp_on = tr["mode"] == 2
    for a, name, label in ((ax[0], "x", "x [m]"), (ax[1], "y", "y [m]")):
        a.plot(t, run[name], label="truth", color="tab:blue")
        a.plot(t, run["est_" + name], label="estimate", color="tab:green", ls="--", lw=1)
        a.plot(tr["t"], np.where(sp_on, tr["sp_" + name], np.nan), label="set point", color="tab:red", lw=1.2)
        a.set_ylabel(label)
    ax[2].plot(t, run["theta"] * DEG, label="truth", color="tab:blue")
    ax[2].plot(t, run["est_theta"] * DEG, label="estimate", color="tab:green", ls="--", lw=1)
    ax[2].plot(tr["t"], np.where(sp_on, tr["sp_theta"] * DEG, np.nan), label="set point", color="tab:red")
    ax[2].set_ylabel("theta [deg]")
    ax[3].plot(t, run["alpha"] * DEG, label="truth", color="tab:blue")
    ax[3].plot(t, run["est_alpha"] * DEG, label="estimate", color="tab:green", ls="--", lw=1)
    ax[3].axhline(0, color="tab:red", lw=1, label="desired")
    ax[3].set_ylabel("alpha [deg]")
    ax[4].plot(t, run["v_d"], label="truth", color="tab:blue")
    ax[4].plot(t, run["est_v_d"], label="estimate", color="tab:green", ls="--", lw=1)
    ax[4].set_ylabel("v_d [m/s]")
    ax[4].set_xlabel("t [s]  (bands: blue set point, grey idle, red fallen)")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(loc="best", fontsize=7)
    fig.suptitle("States against the desired values")
    save(fig, out)


def plot_errors(run, tr, out):
    t = tr["t"]
    sp = tr["mode"] == 2
    x, y, th = tr["qpos_%d" % LAYOUT["x"]], tr["qpos_%d" % LAYOUT["y"]], tr["qpos_%d" % LAYOUT["theta"]]
    dist = np.where(sp, np.hypot(tr["sp_x"] - x, tr["sp_y"] - y), np.nan)
    head = np.where(sp, wrap(tr["sp_theta"] - th) * DEG, np.nan)
    fig, ax = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    for a in ax:
        shade_modes(a, t, tr["mode"])
    ax[0].plot(t, dist, color="tab:red")
    ax[0].set_ylabel("|set point - axle| [m]")
    ax[1].plot(t, head, color="tab:red")
    ax[1].set_ylabel("heading error [deg]")
    ax[2].plot(run["t"], -run["alpha"] * DEG, color="tab:red")
    ax[2].set_ylabel("tilt error -alpha [deg]")
    ax[2].set_xlabel("t [s]")
    for a in ax:
        a.grid(alpha=0.3)
    fig.suptitle("Control errors (ground truth; set-point errors in set-point mode)")
    save(fig, out)


def plot_inputs(tr, motor, out):
    t = tr["t"]
    fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    ax[0].step(t, tr["u_R"], where="post", label="u_R", lw=1)
    ax[0].step(t, tr["u_L"], where="post", label="u_L", lw=1)
    for s in (1, -1):
        ax[0].axhline(s * motor["u_battery"], color="k", ls=":", lw=1)
    ax[0].set_ylabel("terminal voltage [V]")
    ax[0].set_title(f"limits: +-u_battery = {motor['u_battery']} V, +-i_max = {motor['i_max']} A", fontsize=9)
    ax[1].plot(t, tr["i_R"], label="i_R", lw=1)
    ax[1].plot(t, tr["i_L"], label="i_L", lw=1)
    for s in (1, -1):
        ax[1].axhline(s * motor["i_max"], color="k", ls=":", lw=1)
    ax[1].set_ylabel("armature current [A]")
    ax[1].set_xlabel("t [s]")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(loc="best", fontsize=7)
    fig.suptitle("Inputs (applied PWM voltages) and currents with their limits")
    save(fig, out)


def plot_governor(tr, out):
    t = tr["t"]
    fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True, gridspec_kw={"height_ratios": [1, 2]})
    ax[0].step(t, tr["governor"], where="post", color="tab:purple")
    ax[0].set_yticks(list(GOVERNOR), list(GOVERNOR.values()), fontsize=8)
    ax[0].set_ylim(-0.5, 3.5)
    ax[0].set_ylabel("status")
    active = tr["eta_L"] > 0
    if active.any():
        for name, label, c in (("V_D", "V(e), to the set point", "tab:blue"),
                               ("V_T", "V(e_C), to the temporary equilibrium", "tab:green")):
            ax[1].semilogy(t, np.where(active & (tr[name] > 0), tr[name], np.nan), label=label, color=c, lw=1)
        ax[1].semilogy(t, np.where(active, tr["eta_S"], np.nan), "k--", lw=1, label="eta_S (safe level)")
        ax[1].semilogy(t, np.where(active, tr["eta_L"], np.nan), "k:", lw=1, label="eta_L (limiting level)")
        ax[1].legend(loc="best", fontsize=7)
    else:
        ax[1].text(0.5, 0.5, "the governor did not run (no set-point mode)", ha="center",
                   transform=ax[1].transAxes)
    ax[1].set_ylabel("Lyapunov value")
    ax[1].set_xlabel("t [s]")
    for a in ax:
        a.grid(alpha=0.3)
    fig.suptitle("Command governor (Section 5.6): status, Lyapunov values against the level sets")
    save(fig, out)


def plot_estimation(run, out):
    t = run["t"]
    armed = (run["mode"] == 1) | (run["mode"] == 2)
    fig, ax = plt.subplots(4, 1, figsize=(9, 9), sharex=True)
    pairs = ((ax[0], (run["est_alpha"] - run["alpha"]) * DEG, "alpha [deg]"),
             (ax[1], run["est_v_d"] - run["v_d"], "v_d [m/s]"),
             (ax[2], wrap(run["est_theta"] - run["theta"]) * DEG, "theta [deg]"))
    for a, e, label in pairs:
        a.plot(t, np.where(armed, e, np.nan), color="tab:orange", lw=1)
        a.set_ylabel("error " + label)
    ax[3].plot(t, np.where(armed, (run["est_x"] - run["x"]) * 1e3, np.nan), label="x", lw=1)
    ax[3].plot(t, np.where(armed, (run["est_y"] - run["y"]) * 1e3, np.nan), label="y", lw=1)
    ax[3].set_ylabel("error x, y [mm]")
    ax[3].legend(fontsize=7)
    ax[3].set_xlabel("t [s]  (armed ticks)")
    for a in ax:
        a.grid(alpha=0.3)
    fig.suptitle("Estimation errors: firmware estimate minus ground truth")
    save(fig, out)


def plot_delays(trk, out):
    fig, ax = plt.subplots(1, 2, figsize=(10, 4), gridspec_kw={"width_ratios": [3, 1]})
    arrived = trk["t_arrival"] >= 0
    lost = trk["dropped"] > 0
    d = (trk["t_arrival"] - trk["t"]) * 1e3
    ax[0].plot(trk["t"][arrived], d[arrived], ".", ms=3, label="arrived")
    if lost.any():
        ax[0].plot(trk["t"][lost], np.zeros(lost.sum()), "rx", ms=4, label="lost")
    ax[0].set_xlabel("image time t [s]")
    ax[0].set_ylabel("delay to the robot [ms]")
    ax[0].grid(alpha=0.3)
    ax[0].legend(fontsize=7)
    if arrived.any():
        ax[1].hist(d[arrived], bins=30, orientation="horizontal", color="tab:blue")
    ax[1].set_xlabel("packets")
    fig.suptitle(f"Tracker packets: {int(arrived.sum())} arrived, {int(lost.sum())} lost, "
                 f"{int((~arrived & ~lost).sum())} still in flight at the end")
    save(fig, out)


def plot_power(tr, motor, friction, out):
    """Fig. 3.4: P_in (3.99), P_diss,fric (3.100), P_diss,res (3.101), P_conv (3.102);
    below, the electrical balance with V_M,el (3.103) and the inductance."""
    t = tr["t"]
    R, L, k, n = motor["R_M"], motor["L_M"], motor["k_M"], motor["n_WM"]
    i = np.stack([tr["i_R"], tr["i_L"]])
    u = np.stack([tr["u_R"], tr["u_L"]])
    w = np.stack([tr["qvel_%d" % LAYOUT["wheel_R"]], tr["qvel_%d" % LAYOUT["wheel_L"]]])
    # Voltages are held from a row to the next: over an interval the input is
    # u_k times the mean current; the other terms are trapezoids.
    mid = lambda x: 0.5 * (x[..., 1:] + x[..., :-1])  # noqa: E731
    dt = np.diff(t)
    p_in = (u[:, :-1] * mid(i)).sum(0)
    p_res = mid(R * (i ** 2).sum(0))
    tau_f = friction["d_V"] * w + friction["d_C"] * np.tanh(friction["d_0"] * w)  # (3.37)
    p_fric = mid((tau_f * w).sum(0))
    p_conv = p_in - p_fric - p_res
    p_el = mid(k * n * (w * i).sum(0))  # (3.103)
    p_l = 0.5 * L * np.diff((i ** 2).sum(0)) / dt
    tm = mid(t)
    fig, ax = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    ax[0].plot(tm, p_in, label="P_in = u i (3.99)", lw=1)
    ax[0].plot(tm, p_fric, label="P_diss,fric (3.100)", lw=1)
    ax[0].plot(tm, p_res, label="P_diss,res = R_M i^2 (3.101)", lw=1)
    ax[0].plot(tm, p_conv, label="P_conv = P_in - P_diss (3.102)", lw=1)
    ax[0].set_ylabel("power, both drives [W]")
    ax[0].legend(fontsize=7)
    ax[1].plot(tm, p_in - p_res - p_l - p_el, color="tab:red", lw=0.8)
    ax[1].set_ylabel("P_in - P_res - dE_L/dt - V_M,el [W]", fontsize=8)
    ax[1].set_xlabel("t [s]")
    ax[1].set_title("electrical balance of the log (V_M,el (3.103): to mechanical work)", fontsize=9)
    for a in ax:
        a.grid(alpha=0.3)
    fig.suptitle("Power flows inside the TWIP (Fig. 3.4), from the logged state at the ticks")
    save(fig, out)
    rms = lambda x: float(np.sqrt(np.sum(x ** 2 * dt) / np.sum(dt)))  # noqa: E731
    return {"P_in": (rms(p_in), float(np.max(np.abs(p_in))), float(np.sum(p_in * dt))),
            "P_diss,fric": (rms(p_fric), float(np.max(np.abs(p_fric))), float(np.sum(p_fric * dt))),
            "P_diss,res": (rms(p_res), float(np.max(np.abs(p_res))), float(np.sum(p_res * dt))),
            "P_conv": (rms(p_conv), float(np.max(np.abs(p_conv))), float(np.sum(p_conv * dt))),
            "V_M,el": (rms(p_el), float(np.max(np.abs(p_el))), float(np.sum(p_el * dt)))}


def flatten(prefix, v, out):
    if isinstance(v, dict):
        for k, x in v.items():
            flatten(f"{prefix}.{k}" if prefix else k, x, out)
    else:
        out.append((prefix, v))


def fmt(v):
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def main():
    if len(sys.argv) != 2:
        raise SystemExit("usage: run_report.py DIR")
    folder = pathlib.Path(sys.argv[1])
    summary_path = folder / "summary.json"
    if not summary_path.exists():
        fail(f"{summary_path}: missing; is {folder} the --out folder of `twip run`?")
    summary = json.loads(summary_path.read_text())
    header = json.loads((folder / "trace.json").read_text()) if (folder / "trace.json").exists() else None
    if header is None:
        fail(f"{folder / 'trace.json'}: missing (a run from before the trace: run it again)")
    global LAYOUT
    LAYOUT = header["layout"]
    motor = header["motor"]
    run = read_csv(folder / "run.csv")
    tr = read_csv(folder / "trace.csv")
    trk = read_csv(folder / "tracker.csv")
    plots = folder / "plots"
    plots.mkdir(exist_ok=True)
    plot_states(run, tr, plots / "states.png")
    plot_errors(run, tr, plots / "errors.png")
    plot_inputs(tr, motor, plots / "inputs.png")
    # The thesis firmware's mode, governor and estimate; another controller has none.
    firmware = summary.get("controller", "firmware") == "firmware"
    if firmware:
        plot_governor(tr, plots / "governor.png")
        plot_estimation(run, plots / "estimation.png")
    plot_delays(trk, plots / "delays.png")
    if "friction" not in header:
        fail(f"{folder / 'trace.json'}: no 'friction' (a trace of an older twip run: run it again)")
    powers = plot_power(tr, motor, header["friction"], plots / "power.png")

    lines = [f"# Run report: {pathlib.Path(summary.get('scenario', '?')).name}", ""]
    lines += [f"Scenario `{summary.get('scenario')}`, model `{summary.get('model')}`, "
              f"{summary.get('duration_s')} s, {summary.get('ticks')} ticks; "
              f"{'**fell**' if summary.get('fell') else 'did not fall'}, final mode "
              f"{MODES.get(summary.get('final_mode'), '?')}.", ""]
    scen = pathlib.Path(summary.get("scenario", ""))
    if scen.is_file():
        lines += ["## Scenario", "", "```json", scen.read_text().strip(), "```", ""]
    if firmware:
        changes = [(run["t"][0], int(run["mode"][0]))]
        for k in range(1, len(run["t"])):
            if run["mode"][k] != run["mode"][k - 1]:
                changes.append((run["t"][k], int(run["mode"][k])))
        lines += ["Modes: " + ", ".join(f"{MODES.get(m, m)} from {t:.3f} s" for t, m in changes), ""]
    else:
        lines += [f"Controller `{summary.get('controller')}` (not the thesis firmware: no modes, "
                  "governor or estimate).", ""]
    if (folder / "run.mp4").exists():
        lines += ["## Video", "", "[run.mp4](run.mp4) (`twip run --video` or `twip render --run DIR`)", ""]
    lines += ["## Metrics (summary.json)", "", "| metric | value |", "|---|---|"]
    rows = []
    flatten("", summary, rows)
    lines += [f"| {k} | {fmt(v)} |" for k, v in rows if k not in ("scenario", "model")]
    arrived = trk["t_arrival"] >= 0
    if arrived.any():
        d = (trk["t_arrival"] - trk["t"])[arrived] * 1e3
        lines += [f"| tracker delay median / max [ms] | {np.median(d):.1f} / {d.max():.1f} |"]
    lines += ["", "Power flows (Fig. 3.4, Table 3.1 style; both drives):", "",
              "| term | RMS [W] | max [W] | energy [J] |", "|---|---|---|---|"]
    lines += [f"| {name} | {r:.4g} | {m:.4g} | {e:.4g} |" for name, (r, m, e) in powers.items()]
    lines += [""]
    captions = {
        "states": "States against the desired values (truth, firmware estimate, set point).",
        "errors": "Control errors: distance and heading to the set point, tilt.",
        "inputs": "Applied terminal voltages and armature currents with their limits.",
        "governor": "Command governor status and the Lyapunov values V(e), V(e_C) against eta_S and eta_L.",
        "estimation": "Estimation errors against ground truth.",
        "delays": "Tracker packet delays, image to the robot.",
        "power": "Power flows inside the TWIP (Fig. 3.4) and the electrical balance of the log.",
    }
    if not firmware:
        captions = {k: v for k, v in captions.items() if k not in ("governor", "estimation")}
    lines += ["## Plots", ""]
    for name, cap in captions.items():
        lines += [f"### {cap}", "", f"![{name}](plots/{name}.png)", ""]
    (folder / "report.md").write_text("\n".join(lines))
    print(f"wrote {folder / 'report.md'} and {len(captions)} plots in {plots}")


LAYOUT = {}

if __name__ == "__main__":
    main()
