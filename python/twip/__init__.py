"""The twip-twin digital twin from Python (docs/python.md).

    import twip
    summary = twip.run("scenarios/balance_5deg.json")
    sim = twip.Sim("scenarios/balance_5deg.json")
    sim.step(200)
    print(sim.time, sim.state["alpha"], sim.mode)
"""
# mujoco first: its libmujoco is the one the extension links, so that one
# MuJoCo is in the process; loading the extension loads the twin's plugin
# library, which registers twip.dcmotor, twip.friction and the sensors in
# it, so that mujoco.MjModel.from_xml_path loads the scenes too.
import mujoco  # noqa: F401

from ._core import (
    ModelError,
    OutputError,
    Scenario,
    ScenarioError,
    Sim,
    controller_names,
    data_dir,
    encoder_lqr_gain,
    load_scenario,
    run,
)
from ._design import design, estimator_design, linearize
from ._mujoco import load_mujoco
from ._render import render_frames
from ._rollout import rollout

try:
    import gymnasium  # noqa: F401
except ImportError:  # the environments need gymnasium (pip install gymnasium)
    pass
else:
    from . import envs  # noqa: F401  registers twip/Balance-v0 and twip/Setpoint-v0

__all__ = [
    "ModelError",
    "OutputError",
    "Scenario",
    "ScenarioError",
    "Sim",
    "controller_names",
    "data_dir",
    "design",
    "encoder_lqr_gain",
    "estimator_design",
    "linearize",
    "load_mujoco",
    "load_scenario",
    "render_frames",
    "rollout",
    "run",
]
