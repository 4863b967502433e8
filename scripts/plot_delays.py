#!/usr/bin/env python3
"""Plot the delay distribution and CDF of the tracker link with the fitted
Gamma and log-normal distributions (like thesis Fig. 6.2).

Input: the directory written by `build/twip delays --csv DIR`
(distribution.csv, delays.csv, delays.json). Output: DIR/delays.png.

    build/twip delays --duration 4700 --csv out/delays
    .venv/bin/python scripts/plot_delays.py out/delays
"""
import json
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from csv_columns import read_columns  # noqa: E402


def main(argv):
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    d = pathlib.Path(argv[1])
    dist = read_columns(d / "distribution.csv")
    summary = json.loads((d / "delays.json").read_text())
    ms = [x * 1e3 for x in dist["delay"]]
    g, ln = summary["gamma_fit"], summary["lognormal_fit"]
    s = summary["delay_at_tick_s"]

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    ax1.bar(ms, [p * 1e-3 for p in dist["pdf"]], width=1.0, color="0.75", label="twin (1 ms bins)")
    ax1.plot(ms, [p * 1e-3 for p in dist["gamma_pdf"]], "C0",
             label=f"Gamma k={g['shape']:.2f}, θ={g['scale_s'] * 1e3:.2f} ms (KS {g['ks_distance']:.3f})")
    ax1.plot(ms, [p * 1e-3 for p in dist["lognormal_pdf"]], "C3--",
             label=f"log-normal μ={ln['mu']:.3f}, σ={ln['sigma']:.3f} (KS {ln['ks_distance']:.3f})")
    ax1.set_xlabel("delay [ms]")
    ax1.set_ylabel("probability density [1/ms]")
    ax1.set_title(f"{summary['delivered']} packets, mean {s['mean'] * 1e3:.1f} ms, max {s['max'] * 1e3:.1f} ms")
    ax1.legend(fontsize=8)
    ax2.plot(ms, dist["cdf"], "k", label="twin")
    ax2.plot(ms, dist["gamma_cdf"], "C0", label="Gamma fit")
    ax2.plot(ms, dist["lognormal_cdf"], "C3--", label="log-normal fit")
    ax2.set_xlabel("delay [ms]")
    ax2.set_ylabel("CDF [1]")
    lb = summary["ljung_box"]
    ax2.set_title(f"Ljung-Box ({lb['lags']} lags): Q = {lb['q']:.0f}, p = {lb['p']:.2g}")
    ax2.legend(fontsize=8)
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
        ax.set_xlim(0, max(ms))
    fig.tight_layout()
    out = d / "delays.png"
    fig.savefig(out, dpi=120)
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
