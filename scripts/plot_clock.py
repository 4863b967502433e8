#!/usr/bin/env python3
"""Plot the clock parameter estimation like thesis Figs. 7.3-7.5: the
estimated T_m and T_o against the true ones and the time conversion error,
for the runs of `build/twip clock` (noise_free, noisy, first_packet).

Input: the --out directory of `twip clock` (VARIANT/clock.csv,
VARIANT/optimizations.csv). Output: DIR/clock_T_m.png, DIR/clock_T_o.png,
DIR/clock_error.png.

    build/twip clock --scenario scenarios/clock_761.json --out out/clock_761
    .venv/bin/python scripts/plot_clock.py out/clock_761
"""
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from csv_columns import read_columns  # noqa: E402

STYLE = {
    "noise_free": dict(color="tab:red", label="without noise"),
    "noisy": dict(color="tab:blue", label="tracker noise 0.5 deg"),
    "first_packet": dict(color="0.5", label="fixed from the first packet"),
}


def main(argv):
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    d = pathlib.Path(argv[1])
    runs = {}
    for name in STYLE:
        if (d / name / "clock.csv").exists():
            runs[name] = (read_columns(d / name / "clock.csv"),
                          read_columns(d / name / "optimizations.csv"))
    if not runs:
        print(f"plot_clock: no VARIANT/clock.csv in {d}", file=sys.stderr)
        return 1

    def steps(c, key, scale=1.0, offset=0.0):
        # the parameters in force: only rows after the first packet (T_m > 0)
        pts = [(t, (v - offset) * scale) for t, v, tm in zip(c["t"], c[key], c["T_m_ms"]) if tm > 0]
        return [p[0] for p in pts], [p[1] for p in pts]

    any_c = next(iter(runs.values()))[0]
    T_m_true, T_o_true = any_c["T_m_true_ms"][0], any_c["T_o_true"][0]

    for fname, key, ylabel, offset, scale in (
        ("clock_T_m.png", "T_m_ms", "T_m - 20 ms [ns]", 20.0, 1e6),
        ("clock_T_o.png", "T_o", "T_o [samples]", 0.0, 1.0),
    ):
        fig, ax = plt.subplots(figsize=(8, 4))
        for name, (c, o) in runs.items():
            t, v = steps(c, key, scale, offset)
            ax.step(t, v, where="post", lw=1.2, **STYLE[name])
            if o:
                ax.plot(o["t"], [(x - offset) * scale for x in o[key]], "o", ms=3,
                        color=STYLE[name]["color"])
        true_v = (T_m_true - offset) * scale if key == "T_m_ms" else T_o_true
        ax.axhline(true_v, color="k", ls="--", lw=0.8, label="true (simulated clocks)")
        ax.set_xlabel("robot time [s]")
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        if key == "T_o":  # the first-packet offset is far off the scale of the estimates
            est = [x for name, (c, o) in runs.items() if name != "first_packet" for x in o.get("T_o", [])]
            if est:
                lo, hi = min(est + [T_o_true]), max(est + [T_o_true])
                pad = max(0.5, 0.2 * (hi - lo))
                ax.set_ylim(lo - pad, hi + pad)
        fig.tight_layout()
        fig.savefig(d / fname, dpi=120)
        plt.close(fig)

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for name, (c, o) in runs.items():
        t = [x for x, n in zip(c["t"], c["images"]) if n > 0]
        e = [x for x, n in zip(c["error_last_ms"], c["images"]) if n > 0]
        for ax in (ax1, ax2):
            ax.plot(t, e, lw=1.0, **STYLE[name])
        for tt in o.get("t", []):
            ax2.axvline(tt, color=STYLE[name]["color"], lw=0.3, alpha=0.4)
    ax1.set_ylabel("time error [ms]")
    ax1.set_title("time conversion (6.3) minus the true robot time of each image")
    ax2.set_ylim(-15, 15)
    ax2.axhline(10, color="k", ls=":", lw=0.8)
    ax2.axhline(-10, color="k", ls=":", lw=0.8, label="+-10 ms (7.6.1)")
    ax2.set_ylabel("time error [ms] (zoom)")
    ax2.set_xlabel("robot time [s]")
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
    ax1.legend(fontsize=8)
    ax2.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    fig.savefig(d / "clock_error.png", dpi=120)
    plt.close(fig)
    print(f"plot_clock: {d}/clock_T_m.png, clock_T_o.png, clock_error.png")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
