"""The plots of a closed-loop run's report (scripts/run_report.py), each with
the run's events marked: firmware modes as background bands, set points sent
(red dashed lines), pushes (orange bands), faults (hatched grey bands, the
trace's or summary's `faults` list of {"kind", "start", "end"} [s]) and the
command governor's activity (a purple strip along the top). Every axis
carries its unit; a panel without data is not drawn.
"""
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.patches as mpatches  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

MODES = {0: "idle", 1: "balancing", 2: "set point", 3: "fallen", 4: "trajectory", -1: "own controller"}
MODE_COLORS = {0: "#dddddd", 2: "#e6f0ff", 3: "#ffd9d9", 4: "#eaf7e6"}
GOVERNOR = {0: "inactive", 1: "temporary", 2: "reference only", 3: "outside DoA"}
DEG = 180.0 / math.pi


def wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


class Events:
    """What happened when, from the trace: drawn on every time axis."""

    def __init__(self, header, summary, tr):
        self.setpoints = [p[0] for p in header.get("path", [])[1:]]
        self.pushes = [(p[0], p[0] + p[1], p[2], p[3]) for p in header.get("pushes", [])]
        self.faults = [(f["kind"], float(f["start"]), float(f["end"]))
                       for f in header.get("faults", summary.get("faults", [])) or []]
        self.t = tr["t"]
        self.mode = tr["mode"]
        self.governor = tr["governor"]

    def mode_spans(self):
        """[(mode, t0, t1)] of the firmware's modes (none with another controller)."""
        out = []
        if len(self.t) == 0 or np.all(self.mode < 0):
            return out
        start = 0
        for k in range(1, len(self.t) + 1):
            if k == len(self.t) or self.mode[k] != self.mode[start]:
                out.append((int(self.mode[start]), self.t[start], self.t[k - 1]))
                start = k
        return out

    def governor_spans(self):
        out = []
        active = self.governor > 0
        k = 0
        while k < len(self.t):
            if active[k]:
                j = k
                while j + 1 < len(self.t) and active[j + 1]:
                    j += 1
                out.append((self.t[k], self.t[j]))
                k = j + 1
            else:
                k += 1
        return out

    def mark(self, ax, legend=False):
        handles = []
        seen = set()
        for m, t0, t1 in self.mode_spans():
            c = MODE_COLORS.get(m)
            if c:
                ax.axvspan(t0, t1, color=c, lw=0, zorder=0)
                if m not in seen:
                    handles.append(mpatches.Patch(color=c, label=f"mode: {MODES.get(m, m)}"))
                    seen.add(m)
        gov = self.governor_spans()
        for t0, t1 in gov:
            ax.axvspan(t0, t1, ymin=0.96, ymax=1.0, color="tab:purple", alpha=0.6, lw=0)
        if gov:
            handles.append(mpatches.Patch(color="tab:purple", alpha=0.6, label="governor active (top strip)"))
        for k, t in enumerate(self.setpoints):
            ax.axvline(t, color="tab:red", ls="--", lw=0.8, alpha=0.8)
        if self.setpoints:
            handles.append(plt.Line2D([], [], color="tab:red", ls="--", lw=0.8, label="set point sent"))
        for t0, t1, _, _ in self.pushes:
            ax.axvspan(t0, max(t1, t0 + 0.02), color="tab:orange", alpha=0.35, lw=0)
        if self.pushes:
            handles.append(mpatches.Patch(color="tab:orange", alpha=0.35, label="push"))
        for kind, t0, t1 in self.faults:
            ax.axvspan(t0, max(t1, t0 + 0.02), facecolor="none", edgecolor="0.3", hatch="///", lw=0)
        if self.faults:
            kinds = ", ".join(sorted({k for k, _, _ in self.faults}))
            handles.append(mpatches.Patch(facecolor="none", edgecolor="0.3", hatch="///", label=f"fault: {kinds}"))
        return handles if legend else []


def save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _finish(fig, ax, events, title, path):
    handles = events.mark(ax[0], legend=True)
    for a in ax[1:]:
        events.mark(a)
    for a in ax:
        a.grid(alpha=0.3)
        if a.get_legend_handles_labels()[0]:
            a.legend(loc="best", fontsize=7)
    if handles:
        fig.legend(handles=handles, loc="lower center", ncol=min(len(handles), 4), fontsize=7, frameon=False)
        fig.suptitle(title)
        fig.tight_layout(rect=(0, 0.04, 1, 1))
        fig.savefig(path, dpi=100)
        plt.close(fig)
    else:
        fig.suptitle(title)
        save(fig, path)


def plot_states(run, tr, ev, out):
    t = run["t"]
    fig, ax = plt.subplots(5, 1, figsize=(9, 11), sharex=True)
    sp_on = tr["mode"] == 2
    traj = run["mode"] == 4
    for a, name, label in ((ax[0], "x", "x [m]"), (ax[1], "y", "y [m]")):
        a.plot(t, run[name], label="truth", color="tab:blue")
        a.plot(t, run["est_" + name], label="estimate", color="tab:green", ls="--", lw=1)
        if sp_on.any():
            a.plot(tr["t"], np.where(sp_on, tr["sp_" + name], np.nan), label="set point", color="tab:red", lw=1.2)
        if traj.any():
            a.plot(t, np.where(traj, run["des_" + name], np.nan), label="desired", color="tab:red", lw=1)
        a.set_ylabel(label)
    ax[2].plot(t, run["theta"] * DEG, label="truth", color="tab:blue")
    ax[2].plot(t, run["est_theta"] * DEG, label="estimate", color="tab:green", ls="--", lw=1)
    if sp_on.any():
        ax[2].plot(tr["t"], np.where(sp_on, tr["sp_theta"] * DEG, np.nan), label="set point", color="tab:red")
    ax[2].set_ylabel("theta [deg]")
    ax[3].plot(t, run["alpha"] * DEG, label="truth", color="tab:blue")
    ax[3].plot(t, run["est_alpha"] * DEG, label="estimate", color="tab:green", ls="--", lw=1)
    ax[3].axhline(0, color="tab:red", lw=1, label="desired")
    ax[3].set_ylabel("alpha [deg]")
    ax[4].plot(t, run["v_d"], label="truth", color="tab:blue")
    ax[4].plot(t, run["est_v_d"], label="estimate", color="tab:green", ls="--", lw=1)
    ax[4].set_ylabel("v_d [m/s]")
    ax[4].set_xlabel("t [s]")
    _finish(fig, ax, ev, "States against the desired values", out)


def plot_errors(run, tr, ev, out):
    """Errors to what the robot should do: the set point in set-point mode,
    the desired point in trajectory mode, the start position while
    balancing; and the tilt. Only the panels the run has data for."""
    t = tr["t"]
    x, y, th = tr["qpos_%d" % LAYOUT["x"]], tr["qpos_%d" % LAYOUT["y"]], tr["qpos_%d" % LAYOUT["theta"]]
    panels = []  # (t, [(values, label)], ylabel)
    sp = tr["mode"] == 2
    if sp.any():
        panels.append((t, [(np.where(sp, np.hypot(tr["sp_x"] - x, tr["sp_y"] - y), np.nan), "set point")],
                       "distance to the set point [m]"))
        panels.append((t, [(np.where(sp, wrap(tr["sp_theta"] - th) * DEG, np.nan), "set point")],
                       "heading error [deg]"))
    tj = run["mode"] == 4
    if tj.any():
        panels.append((run["t"], [(np.where(tj, (run["x"] - run["des_x"]) * 1e3, np.nan), "x"),
                                  (np.where(tj, (run["y"] - run["des_y"]) * 1e3, np.nan), "y")],
                       "tracking error true - desired [mm]"))
        panels.append((run["t"], [(np.where(tj, wrap(run["theta"] - run["des_theta"]) * DEG, np.nan), "theta")],
                       "heading tracking error [deg]"))
    bal = run["mode"] == 1
    if bal.any():
        k0 = int(np.argmax(bal))
        panels.append((run["t"], [(np.where(bal, (run["x"] - run["x"][k0]) * 1e3, np.nan), "x"),
                                  (np.where(bal, (run["y"] - run["y"][k0]) * 1e3, np.nan), "y")],
                       "drift from the start, balancing [mm]"))
    panels.append((run["t"], [(-run["alpha"] * DEG, None)], "tilt error -alpha [deg]"))
    fig, ax = plt.subplots(len(panels), 1, figsize=(9, 2.3 * len(panels) + 1), sharex=True)
    ax = np.atleast_1d(ax)
    for a, (tt, lines, label) in zip(ax, panels):
        for v, name in lines:
            a.plot(tt, v, lw=1, label=name if len(lines) > 1 else None)
        a.set_ylabel(label, fontsize=8)
    ax[-1].set_xlabel("t [s]")
    _finish(fig, ax, ev, "Control errors (ground truth)", out)


def plot_inputs(tr, motor, ev, out):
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
    _finish(fig, ax, ev, "Inputs (applied PWM voltages) and currents with their limits", out)


def plot_governor(tr, ev, out):
    """False (no plot) if the governor never ran: no set-point or trajectory mode."""
    t = tr["t"]
    active = np.isin(tr["mode"], (2, 4)) & (tr["eta_L"] > 0)
    if not active.any():
        return False
    fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True, gridspec_kw={"height_ratios": [1, 2]})
    ax[0].step(t, tr["governor"], where="post", color="tab:purple")
    ax[0].set_yticks(list(GOVERNOR), list(GOVERNOR.values()), fontsize=8)
    ax[0].set_ylim(-0.5, 3.5)
    ax[0].set_ylabel("status [state]")
    for name, label, c in (("V_D", "V(e), to the set point", "tab:blue"),
                           ("V_T", "V(e_C), to the temporary equilibrium", "tab:green")):
        ax[1].semilogy(t, np.where(active & (tr[name] > 0), tr[name], np.nan), label=label, color=c, lw=1)
    ax[1].semilogy(t, np.where(active, tr["eta_S"], np.nan), "k--", lw=1, label="eta_S (safe level)")
    ax[1].semilogy(t, np.where(active, tr["eta_L"], np.nan), "k:", lw=1, label="eta_L (limiting level)")
    ax[1].set_ylabel("Lyapunov value [1]")
    ax[1].set_xlabel("t [s]")
    _finish(fig, ax, ev, "Command governor (Section 5.6): status, Lyapunov values against the level sets", out)
    return True


def plot_estimation(run, ev, out):
    t = run["t"]
    armed = (run["mode"] >= 1) & (run["mode"] != 3)
    fig, ax = plt.subplots(4, 1, figsize=(9, 9), sharex=True)
    pairs = ((ax[0], (run["est_alpha"] - run["alpha"]) * DEG, "error alpha [deg]"),
             (ax[1], (run["est_v_d"] - run["v_d"]) * 1e3, "error v_d [mm/s]"),
             (ax[2], wrap(run["est_theta"] - run["theta"]) * DEG, "error theta [deg]"))
    for a, e, label in pairs:
        a.plot(t, np.where(armed, e, np.nan), color="tab:orange", lw=1)
        a.set_ylabel(label)
    ax[3].plot(t, np.where(armed, (run["est_x"] - run["x"]) * 1e3, np.nan), label="x", lw=1)
    ax[3].plot(t, np.where(armed, (run["est_y"] - run["y"]) * 1e3, np.nan), label="y", lw=1)
    ax[3].set_ylabel("error x, y [mm]")
    ax[3].set_xlabel("t [s]  (armed ticks)")
    _finish(fig, ax, ev, "Estimation errors: firmware estimate minus ground truth", out)


def plot_delays(trk, ev, out):
    arrived = trk["t_arrival"] >= 0
    if not arrived.any():
        return False
    fig, ax = plt.subplots(1, 2, figsize=(10, 4), gridspec_kw={"width_ratios": [3, 1]}, sharey=True)
    lost = trk["dropped"] > 0
    d = (trk["t_arrival"] - trk["t"]) * 1e3
    ax[0].plot(trk["t"][arrived], d[arrived], ".", ms=3, label="arrived")
    if lost.any():
        ax[0].plot(trk["t"][lost], np.zeros(lost.sum()), "rx", ms=4, label="lost (drawn at 0)")
    ax[0].set_xlabel("image time t [s]")
    ax[0].set_ylabel("delay to the robot [ms]")
    ev.mark(ax[0])
    ax[0].grid(alpha=0.3)
    ax[0].legend(fontsize=7)
    ax[1].hist(d[arrived], bins=30, orientation="horizontal", color="tab:blue")
    ax[1].set_xlabel("count [packets]")
    ax[1].grid(alpha=0.3)
    fig.suptitle(f"Tracker packets: {int(arrived.sum())} arrived, {int(lost.sum())} lost, "
                 f"{int((~arrived & ~lost).sum())} still in flight at the end")
    save(fig, out)
    return True


def plot_power(tr, motor, friction, ev, out):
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
    ax[1].plot(tm, (p_in - p_res - p_l - p_el) * 1e3, color="tab:red", lw=0.8)
    ax[1].set_ylabel("P_in - P_res - dE_L/dt - V_M,el [mW]", fontsize=8)
    ax[1].set_xlabel("t [s]")
    ax[1].set_title("electrical balance of the log (V_M,el (3.103): to mechanical work)", fontsize=9)
    _finish(fig, ax, ev, "Power flows inside the TWIP (Fig. 3.4), from the logged state at the ticks", out)
    rms = lambda x: float(np.sqrt(np.sum(x ** 2 * dt) / np.sum(dt)))  # noqa: E731
    return {"P_in": (rms(p_in), float(np.max(np.abs(p_in))), float(np.sum(p_in * dt))),
            "P_diss,fric": (rms(p_fric), float(np.max(np.abs(p_fric))), float(np.sum(p_fric * dt))),
            "P_diss,res": (rms(p_res), float(np.max(np.abs(p_res))), float(np.sum(p_res * dt))),
            "P_conv": (rms(p_conv), float(np.max(np.abs(p_conv))), float(np.sum(p_conv * dt))),
            "V_M,el": (rms(p_el), float(np.max(np.abs(p_el))), float(np.sum(p_el * dt)))}


LAYOUT = {}
