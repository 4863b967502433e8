"""A random agent on the twin's Gymnasium environment: uniform random terminal
voltages at every 5 ms tick until the robot falls (or the step limit).

    PYTHONPATH=build/python .venv/bin/python examples/random_agent.py [twip/Setpoint-v0] [--seed 1]
"""
import argparse

import gymnasium

import twip  # noqa: F401  registers twip/Balance-v0 and twip/Setpoint-v0


def episode(env_id="twip/Balance-v0", seed=1):
    """One episode; returns (ticks, return, terminated)."""
    env = gymnasium.make(env_id)
    env.action_space.seed(seed)
    env.reset(seed=seed)
    ticks, total, done = 0, 0.0, False
    while not done:
        _, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        ticks, total, done = ticks + 1, total + reward, terminated or truncated
    env.close()
    return ticks, total, terminated


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("env", nargs="?", default="twip/Balance-v0")
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args()
    ticks, total, fell = episode(a.env, a.seed)
    print(f"{a.env}: {ticks} ticks ({ticks * 0.005:.3f} s), return {total:.2f}, {'fell' if fell else 'step limit'}")
