"""The twin in the `mujoco` package: its MJCF, or the robot a scenario
simulates, as mujoco.MjModel and mujoco.MjData (docs/python.md)."""
import os

import mujoco

from . import _twip
from ._core import data_dir
from ._rollout import _batch


def load_mujoco(source=None, run=None, seed=None):
    """(mujoco.MjModel, mujoco.MjData) of the twin, in the `mujoco` package
    with the twin's plugins (twip.dcmotor, twip.friction, the sensors)
    registered by `import twip`, for mujoco's Python API and mujoco.viewer.

    source: None for mjcf/scene.xml; a file name ending in ".xml" for that
    MJCF (mujoco.MjModel.from_xml_path, relative names also in mjcf/); or a
    scenario (a file name, a dict, a twip.Scenario) for the robot it
    simulates: its model with the "robot" section's values, and with
    `run=i` the perturbed robot of run i of its rollout (sim/rollout.h),
    compiled by the twin and passed over in MuJoCo's binary format, the
    same bits. seed replaces the scenario's master seed (it draws the
    rollout's robots). The data is at the model's reference pose, after
    mj_forward, as sim::Twin starts; the closed loop of twip.run then sets
    its start state and a physics step that divides the robot's tick."""
    if source is None or (isinstance(source, (str, os.PathLike)) and os.fspath(source).endswith(".xml")):
        if run is not None or seed is not None:
            raise ValueError("run and seed need a scenario: an MJCF file has no robot draws")
        path = os.path.join(data_dir(), "mjcf", "scene.xml") if source is None else os.fspath(source)
        if not os.path.isfile(path) and os.path.isfile(os.path.join(data_dir(), "mjcf", path)):
            path = os.path.join(data_dir(), "mjcf", path)
        try:
            model = mujoco.MjModel.from_xml_path(path)
        except ValueError as e:
            raise _twip.ModelError(f"{path}: {e}") from None
    else:
        if run is not None and (isinstance(run, bool) or not isinstance(run, int) or run < 0):
            raise ValueError(f"run must be a run index >= 0 (got {run!r})")
        mjb, path = _twip.robot_model_mjb(*_batch(source, seed), -1 if run is None else run)
        name = os.path.basename(path) + ".mjb"
        model = mujoco.MjModel.from_binary_path(name, {name: mjb})
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data
