"""A Monte Carlo batch into pandas: a scenario run over randomized robots
(twip.rollout, the batch of `twip rollout`), its table as a DataFrame, the
success rate and the runs that missed.

    PYTHONPATH=build/python .venv/bin/python examples/rollout_pandas.py [scenario.json] [count]
"""
import sys

import twip


def summarize(scenario, count, threads=None):
    """The batch as a pandas DataFrame, one row per run, and a few lines about it."""
    runs = twip.rollout(scenario, count, threads=threads).to_pandas()
    print(f"{len(runs)} runs, {runs['success'].mean():.0%} successful, {runs['fell'].sum()} fell")
    print("final distance to the set point [m]:", runs["setpoint_error_m"].describe().round(4).to_dict())
    # the drawn robot beside the outcome: which parameters go with a large error
    drawn = [c for c in runs.columns if c.startswith("p_")]
    print(runs[drawn].corrwith(runs["setpoint_error_m"]).abs().sort_values(ascending=False).head(3).round(2))
    missed = runs.loc[~runs["success"], ["index", "seed", "setpoint_error_m", "fell"]]
    if len(missed):  # each one again with full logs: twip rollout replay --run INDEX
        print(missed.to_string(index=False))
    return runs


if __name__ == "__main__":
    summarize(sys.argv[1] if len(sys.argv) > 1 else "scenarios/setpoint_0p3m.json",
              int(sys.argv[2]) if len(sys.argv) > 2 else 16)
