"""twip.load_mujoco: the twin in the `mujoco` package steps as the twin's own
sim::Twin does, bit for bit (tests/twin/load_test.cc in C++), for the plain
scene, a scenario's "robot" section and a rollout run's perturbed robot."""
import mujoco
import numpy as np
import pytest

import twip
from twip import _twip
from twip._rollout import _batch

U = (1.5, 1.5)  # [V] terminal voltages R, L
PLAIN = {"version": 1, "model": "scene.xml", "duration": 2.0}
ROBOT = dict(PLAIN, robot={"body.mass": 0.308, "friction.coulomb": 0.03, "motor_R.resistance": 1.7})


def drive(model, data, seconds=2.0):
    """`seconds` of physics steps at U, in mujoco's Python API."""
    data.ctrl[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, "motor_R")] = U[0]
    data.ctrl[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, "motor_L")] = U[1]
    steps = round(seconds / model.opt.timestep)
    for _ in range(steps):
        mujoco.mj_step(model, data)
    return steps


def assert_same_bits(data, scenario, steps, run=None):
    twin = _twip.twin_drive(*_batch(scenario, None), -1 if run is None else run, U[0], U[1], steps)
    assert data.time == twin["time"]
    for field in ("qpos", "qvel", "act", "sensordata"):
        assert getattr(data, field).tobytes() == np.array(twin[field]).tobytes(), field
    return twin


def body_mass(model):
    return model.body_mass[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "body")]


def test_the_scene_in_mujoco_steps_as_the_twin():
    model, data = twip.load_mujoco()
    assert model.nplugin >= 5
    steps = drive(model, data)
    assert data.qpos[0] > 0.1  # it drove
    assert_same_bits(data, PLAIN, steps)
    # the same file by name, and the scenario's robot (no robot section): the same model
    by_name, _ = twip.load_mujoco("scene.xml")
    of_scenario, _ = twip.load_mujoco(PLAIN)
    assert by_name.nq == of_scenario.nq == model.nq
    assert np.array_equal(of_scenario.body_mass, model.body_mass)
    assert np.array_equal(of_scenario.dof_damping, model.dof_damping)


def test_a_robot_section_is_the_robot_the_twin_runs():
    model, data = twip.load_mujoco(ROBOT)
    plain, _ = twip.load_mujoco()
    assert body_mass(model) == 0.308 != body_mass(plain)
    # the back-EMF damping of the right wheel follows its new resistance (sim/load.cc)
    assert not np.array_equal(model.dof_damping, plain.dof_damping)
    steps = drive(model, data)
    twin = assert_same_bits(data, ROBOT, steps)
    plain_twin = _twip.twin_drive(*_batch(PLAIN, None), -1, U[0], U[1], steps)
    assert twin["qpos"] != plain_twin["qpos"]


def test_a_rollout_run_is_its_perturbed_robot():
    scenario = dict(PLAIN, seed=11)
    a, data = twip.load_mujoco(scenario, run=3)
    b, _ = twip.load_mujoco(scenario, run=4)
    assert body_mass(a) != body_mass(b)
    assert_same_bits(data, scenario, drive(a, data, 0.5), run=3)
    # another master seed draws other robots
    c, _ = twip.load_mujoco(scenario, run=3, seed=12)
    assert body_mass(c) != body_mass(a)


def test_bad_input_names_it(tmp_path):
    with pytest.raises(twip.ModelError, match="nope.xml"):
        twip.load_mujoco(str(tmp_path / "nope.xml"))
    with pytest.raises(twip.ScenarioError, match="robot.body.mass"):
        twip.load_mujoco(dict(PLAIN, robot={"body.mass": -1}))
    with pytest.raises(ValueError, match="run"):
        twip.load_mujoco(PLAIN, run=-1)
    with pytest.raises(ValueError, match="scenario"):
        twip.load_mujoco(run=2)
