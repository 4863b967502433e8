"""twip.Sim: stepping, determinism, seeds, open loop by voltages."""
import math

import pytest

import twip

SHORT = {"version": 1, "model": "scene.xml", "duration": 3.0, "seed": 7, "start": {"alpha_deg": 5},
         "mode": "balancing"}


def test_chunks_give_the_run_bit_for_bit():
    one = twip.Sim(SHORT)
    one.step(10**6)
    assert one.done and one.ticks == 600 and one.step() == 0
    chunks = twip.Sim(SHORT)
    for n in (1, 7, 13, 100, 79, 400):
        assert chunks.step(n) == n
    assert chunks.ticks == 600 and chunks.time == one.time
    assert chunks.state == one.state  # exact floats, not approximately
    assert chunks.registers == one.registers and chunks.duties == one.duties
    ran = twip.run(SHORT)
    for summary in (one.summary(), chunks.summary()):
        for k in ("wall_time_s", "real_time_factor"):
            summary.pop(k)
            ran.pop(k, None)
        assert summary == ran
    assert one.mode == "balancing"


def test_same_seed_same_run_other_seed_differs():
    def final(seed):
        s = twip.Sim(SHORT)
        s.reset(seed=seed)
        s.step(300)
        return s.state, s.registers

    assert final(3) == final(3)
    assert final(3) != final(4)
    s = twip.Sim(SHORT).reset(seed=3)
    assert s.scenario.seed == 3
    with pytest.raises(ValueError, match="seed"):
        s.reset(seed=-1)


def test_state_and_registers_at_the_start():
    s = twip.Sim(SHORT)
    st = s.state
    assert set(st) == {"t", "x", "y", "theta", "alpha", "v_alpha", "d", "v_d", "v_theta", "i_R", "i_L"}
    assert st["alpha"] == pytest.approx(math.radians(5), abs=1e-9)
    assert s.registers["acc"] == (0, 0, 0)  # the chips' first samples come with the first step
    s.step(200)
    r, st = s.registers, s.state
    assert set(r) == {"acc", "gyro", "encoder_R", "encoder_L"} and len(r["acc"]) == 3
    # The encoders against the truth: wheel angle relative to the body (3.29),
    # d = r_W (phi + alpha), counted from the start at 5 deg, 3600 counts a turn.
    phi = st["d"] / 0.033 - (st["alpha"] - math.radians(5))
    counts = phi * 3600 / (2 * math.pi)
    # 2 counts of quantization and sample delay, 1 % of the rolled distance for
    # the soft contact's shorter rolling radius
    tol = 2 + 0.01 * abs(counts)
    assert 0.5 * (r["encoder_R"] + r["encoder_L"]) == pytest.approx(counts, abs=tol)
    assert counts > 100


def test_held_voltages_drive_the_wheels_open_loop():
    ground = {"version": 1, "model": "scene_ground.xml", "duration": 2.0, "start": {"keyframe": "lying"}}
    s = twip.Sim(ground, controller="voltages")
    assert s.mode is None and s.controller == "voltages"
    s.set_voltages(3.7, 3.7)
    s.step(200)
    assert s.duties == (500, 500)
    moved = s.state["d"]
    assert moved > 0.05
    s.set_voltages(-3.7, 3.7)
    before = s.state["theta"]
    s.step(100)
    assert s.duties == (-500, 500)
    assert s.state["theta"] != before
    with pytest.raises(ValueError, match="battery"):
        s.set_voltages(9.0, 0.0)
    with pytest.raises(ValueError, match="voltages"):
        twip.Sim(SHORT).set_voltages(1.0, 1.0)


def test_the_mujoco_package_loads_the_scenes():
    import mujoco

    m = mujoco.MjModel.from_xml_path(str(twip.data_dir()) + "/mjcf/scene.xml")
    d = mujoco.MjData(m)
    mujoco.mj_step(m, d)
    assert m.nplugin >= 5 and d.time > 0
