#!/usr/bin/env python3
"""Plots of `twip validate --out DIR`: MuJoCo twin against the analytic model.

Reads DIR/<series>.csv (columns t, <var>_model, <var>_mujoco, ...) and writes
DIR/<series>.png, one panel per variable, model dashed over MuJoCo solid, with
the difference on a twin axis. Run by `twip validate --out DIR`; also by hand:
    .venv/bin/python scripts/plot_validation.py DIR
"""
import csv
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

TITLES = {
    "switch_off": "Switch-off from 2 deg, zero input (Fig. 3.11)",
    "ground_pulses": "On-ground voltage pulses: twin vs g-model",
    "balancing_pulses": "Voltage pulses while balancing: twin vs c-model",
    "closed_loop_step": "0.3 m step under the thesis's LQR (Fig. 3.12)",
}
UNITS = {"alpha": "rad", "v_d": "m/s", "x": "m", "y": "m", "d": "m", "theta": "rad",
         "i_R": "A", "u_R": "V"}


def plot(csv_path: pathlib.Path) -> pathlib.Path:
    with csv_path.open() as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise SystemExit(f"{csv_path}: no rows")
    t = [float(r["t"]) for r in rows]
    names = [c[: -len("_model")] for c in rows[0] if c.endswith("_model")]
    fig, axes = plt.subplots(len(names), 1, figsize=(8, 2.2 * len(names)), sharex=True)
    axes = axes if len(names) > 1 else [axes]
    for ax, name in zip(axes, names):
        model = [float(r[name + "_model"]) for r in rows]
        twin = [float(r[name + "_mujoco"]) for r in rows]
        ax.plot(t, twin, color="tab:blue", lw=1.6, label="MuJoCo twin")
        ax.plot(t, model, color="tab:orange", lw=1.2, ls="--", label="analytic model")
        unit = UNITS.get(name)
        if unit is None:
            raise SystemExit(f"{csv_path}: column {name}_model has no unit in plot_validation.py's UNITS")
        ax.set_ylabel(f"{name} [{unit}]")
        ax.grid(alpha=0.3)
        diff = ax.twinx()
        # Differences of lengths are millimetres (the checks' tolerances are percent of metres).
        scale, dunit = (1e3, "mm") if unit == "m" else (1.0, unit)
        diff.plot(t, [(a - b) * scale for a, b in zip(twin, model)], color="tab:red", lw=0.7, alpha=0.6)
        diff.set_ylabel(f"difference [{dunit}]", color="tab:red", fontsize=8)
        diff.tick_params(axis="y", labelcolor="tab:red", labelsize=7)
    axes[0].legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(TITLES.get(csv_path.stem, csv_path.stem))
    fig.tight_layout()
    out = csv_path.with_suffix(".png")
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def main() -> None:
    if len(sys.argv) != 2:
        raise SystemExit("usage: plot_validation.py DIR")
    folder = pathlib.Path(sys.argv[1])
    done = [plot(folder / f"{name}.csv") for name in TITLES if (folder / f"{name}.csv").exists()]
    if not done:
        raise SystemExit(f"{folder}: none of {', '.join(TITLES)} .csv found")
    for p in done:
        print(f"wrote {p}")


if __name__ == "__main__":
    main()
