#!/usr/bin/env python3
"""Plots of `twip experiment setpoint|trajectory --out DIR` like the thesis's
Figures 5.5 and 5.6 (setpoint, Section 5.7.2) and 5.8 and 5.9 (trajectory,
Section 5.8.5).

Reads DIR/<name>.csv (one row per 5 ms sample, columns in
sim/control_experiment.cc) and writes DIR/<name>_states.png (Fig. 5.5 / 5.8)
and, when a governor ran, DIR/<name>_governor.png (Fig. 5.6 / 5.9). Run by
`twip experiment ... --out DIR`; also by hand:
    .venv/bin/python scripts/plot_controller.py DIR/setpoint.csv
"""
import csv
import math
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

DESIRED = dict(color="tab:blue", ls=":", lw=1.4)
TEMPORARY = dict(color="tab:orange", ls="--", lw=1.2)
ACTUAL = dict(color="black", lw=1.2)
STATUS = ["inactive", "temporary", "e_R in EDoA", "outside EDoA"]
CASES = ["All e_T", "One e_T", "All DoA", "fallback"]


def load(path: pathlib.Path):
    with path.open() as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise SystemExit(f"{path}: no rows")

    def col(name):
        out = []
        for r in rows:
            v = r[name]
            out.append(float(v) if v != "" else math.nan)
        return out

    return {name: col(name) for name in rows[0]}


def states_figure(c, title, out):
    t = c["t"]
    deg = 180 / math.pi
    fig, ax = plt.subplots(4, 2, figsize=(11, 9), sharex=True)
    ax = ax.ravel()
    ax[0].plot(t, c["x_des"], **DESIRED, label="desired")
    ax[0].plot(t, c["x"], **ACTUAL, label="twin")
    ax[0].set_ylabel("x [m]")
    ax[1].plot(t, c["y_des"], **DESIRED)
    ax[1].plot(t, c["y"], **ACTUAL)
    ax[1].set_ylabel("y [m]")
    ax[2].plot(t, [(a + b) for a, b in zip(c["d"], c["e_d"])], **DESIRED)
    ax[2].plot(t, c["d_T"], **TEMPORARY, label="temporary (5.46)")
    ax[2].plot(t, c["d"], **ACTUAL)
    ax[2].set_ylabel("d [m]")
    ax[3].plot(t, [(a + b) * deg for a, b in zip(c["theta"], c["e_theta"])], **DESIRED)
    ax[3].plot(t, [v * deg for v in c["theta_T"]], **TEMPORARY)
    ax[3].plot(t, [v * deg for v in c["theta"]], **ACTUAL)
    ax[3].set_ylabel("theta [deg]")
    ax[4].plot(t, c["v_d_des"], **DESIRED)
    ax[4].plot(t, c["v_d"], **ACTUAL)
    ax[4].set_ylabel("v_d [m/s]")
    ax[5].plot(t, [v * deg for v in c["alpha_des"]], **DESIRED)
    ax[5].plot(t, [v * deg for v in c["alpha"]], **ACTUAL)
    ax[5].set_ylabel("alpha [deg]")
    ax[6].plot(t, c["e_C_d"], **ACTUAL)
    ax[6].set_ylabel("e_C,d [m]")
    ax[7].plot(t, [v * deg for v in c["e_C_theta"]], **ACTUAL)
    ax[7].set_ylabel("e_C,theta [deg]")
    for a in ax:
        a.grid(alpha=0.3)
    for a in ax[6:]:
        a.set_xlabel("t [s]")
    fig.legend(*ax[0].get_legend_handles_labels(), loc="upper right")
    handles, labels = ax[2].get_legend_handles_labels()
    fig.legend(handles[-1:], labels[-1:], loc="upper left")
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    fig.savefig(out, dpi=110)
    plt.close(fig)


def setpoint_governor_figure(c, title, out):
    t = c["t"]
    fig, ax = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True,
                           gridspec_kw={"height_ratios": [3, 1]})
    ax[0].semilogy(t, [max(v, 1e-6) for v in c["V_D"]], color="tab:blue", label="V(e) w.r.t. e_D")
    ax[0].semilogy(t, [max(v, 1e-6) for v in c["V_T"]], color="black", label="V(e_C) w.r.t. e_T")
    ax[0].semilogy(t, c["eta_S"], color="tab:green", ls="--", label="eta_S")
    ax[0].semilogy(t, c["eta_L"], color="tab:red", ls=":", label="eta_0")
    ax[0].set_ylabel("QLF value [1]")
    ax[0].legend(loc="upper right")
    ax[1].step(t, c["active"], where="post", color="black")
    ax[1].set_yticks([0, 1], ["off", "active"])
    ax[1].set_ylabel("CG status [state]")
    ax[1].set_xlabel("t [s]")
    for a in ax:
        a.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    fig.savefig(out, dpi=110)
    plt.close(fig)


def trajectory_governor_figure(c, title, out):
    t = c["t"]
    fig, ax = plt.subplots(5, 1, figsize=(9, 10), sharex=True,
                           gridspec_kw={"height_ratios": [1, 2.5, 2.5, 1, 1.3]})
    ax[0].step(t, c["active"], where="post", color="black")
    ax[0].set_yticks([0, 1], ["off", "active"])
    ax[0].set_ylabel("CG status [state]")
    selected_dal = [m == 1 for m in c["method"]]
    for a, tag, sel in ((ax[1], "sal", [not s for s in selected_dal]), (ax[2], "dal", selected_dal)):
        v = [max(x, 1e-6) for x in c["V_T_" + tag]]
        faded = [x if not s else math.nan for x, s in zip(v, sel)]
        strong = [x if s else math.nan for x, s in zip(v, sel)]
        a.semilogy(t, faded, color="0.7", lw=1.0, label="V(e_C), not selected")
        a.semilogy(t, strong, color="black", lw=1.2, label="V(e_C), selected")
        a.semilogy(t, c["eta_L_" + tag], color="tab:red", ls=":", label="eta_L")
        a.semilogy(t, c["eta_S_" + tag], color="tab:green", ls="--", label="eta_S")
        a.set_ylabel(tag.upper() + " QLF value [1]")
        a.legend(loc="upper right", fontsize=8)
    ax[3].step(t, c["method"], where="post", color="black")
    ax[3].set_yticks([0, 1], ["SAL", "DAL"])
    ax[3].set_ylabel("selected [method]")
    ax[4].step(t, c["case"], where="post", color="black")
    ax[4].set_yticks(range(4), CASES)
    ax[4].set_ylabel("case [type]")
    ax[4].set_xlabel("t [s]")
    for a in ax:
        a.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main(argv):
    if len(argv) != 2:
        raise SystemExit("usage: plot_controller.py DIR/<name>.csv")
    path = pathlib.Path(argv[1])
    c = load(path)
    trajectory = any(m >= 0 for m in c["method"])
    governed = any(g == 1 for g in c["governed"])
    name = path.stem
    kind = "trajectory (Figs. 5.8, 5.9)" if trajectory else "setpoint (Figs. 5.5, 5.6)"
    title = f"{name}: {kind}, MuJoCo twin, ideal state"
    written = [path.with_name(name + "_states.png")]
    states_figure(c, title, written[0])
    if governed:
        written.append(path.with_name(name + "_governor.png"))
        if trajectory:
            trajectory_governor_figure(c, title, written[1])
        else:
            setpoint_governor_figure(c, title, written[1])
    for w in written:
        print(f"wrote {w}")


if __name__ == "__main__":
    main(sys.argv)
