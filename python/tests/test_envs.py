"""The Gymnasium environments: gymnasium's checker, seeding, the sensor
observation against the truth, an LQR that balances through the env, the
vector env against gymnasium's own SyncVectorEnv of single envs."""
import math
import runpy
import sys
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import twip
from twip.envs import SENSOR_NAMES, STATE_NAMES, TwipEnv, TwipVectorEnv

IDS = ("twip/Balance-v0", "twip/Setpoint-v0")
S = {n: i for i, n in enumerate(SENSOR_NAMES)}
X = {n: i for i, n in enumerate(STATE_NAMES)}
R_W = 0.033  # [m] wheel radius (Table A.1)
K = np.array(twip.encoder_lqr_gain(0.005))  # (u_R, u_L) = -K (d, theta, alpha, v_alpha, v_d, v_theta)
LQR_STATES = [X[n] for n in ("d", "theta", "alpha", "v_alpha", "v_d", "v_theta")]


def lqr(state):
    return (-K @ np.asarray(state)[LQR_STATES]).astype(np.float32)


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_check_env_passes(env_id):
    env = gymnasium.make(env_id)
    assert env.action_space == gymnasium.spaces.Box(-7.4, 7.4, (2,), np.float32)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    # what the checker may remark on: the unbounded wheel angles, positions and
    # tracker age, and volts instead of a [-1, 1] action
    for w in caught:
        assert "infinity" in str(w.message) or "normalized" in str(w.message), str(w.message)
    env.close()


def episode(env, seed, actions_seed=0):
    """Observations, rewards and flags of one episode under random actions."""
    rng = np.random.default_rng(actions_seed)
    obs, _ = env.reset(seed=seed)
    rows, rewards = [obs], []
    while True:
        obs, r, terminated, truncated, _ = env.step(rng.uniform(-7.4, 7.4, 2).astype(np.float32))
        rows.append(obs)
        rewards.append(r)
        if terminated or truncated:
            return np.array(rows), np.array(rewards), terminated


@pytest.mark.parametrize("task", ["balance", "setpoint"])
def test_same_seed_same_episode_other_seed_differs(task):
    a, b = TwipEnv(task, max_steps=150), TwipEnv(task, max_steps=150)
    obs_a, rew_a, _ = episode(a, 11)
    obs_b, rew_b, _ = episode(b, 11)
    assert np.array_equal(obs_a, obs_b) and np.array_equal(rew_a, rew_b)  # bit for bit
    # reset() without a seed continues the env's generator: the next episodes agree too
    obs_a, rew_a, _ = episode(a, None, 1)
    obs_b, rew_b, _ = episode(b, None, 1)
    assert np.array_equal(obs_a, obs_b) and np.array_equal(rew_a, rew_b)
    obs_c, _, _ = episode(b, 12, 1)
    assert not np.array_equal(obs_a[0], obs_c[0])  # another start tilt, target, noise
    assert not np.array_equal(obs_a[1:], obs_c[1:len(obs_a)])


def test_sensor_observation_against_the_truth():
    env = TwipEnv("balance")
    obs, info = env.reset(seed=4)
    alpha0 = info["state"][X["alpha"]]
    assert obs.shape == (12,) and obs[S["tracker_age"]] == pytest.approx(0.005)
    assert abs(obs[S["wheel_R"]]) <= 2 * 2 * math.pi / 3600  # the first tick: 2 counts at most
    v_prev = info["state"][X["v_alpha"]]
    for tick in range(200):  # 1 s, balanced by the LQR on the true state
        obs, _, terminated, _, info = env.step(lqr(info["state"]))
        st = info["state"]
        assert not terminated
        # the gyro's y axis is the tilt rate (3.2.2), 0.01 rad/s of noise; it
        # lags by its 256 Hz filter (0.6 ms) and the 2 kHz sampling (up to
        # 0.5 ms): 1.5 ms of the tilt acceleration
        lag = 0.0015 * abs(st[X["v_alpha"]] - v_prev) / 0.005
        assert obs[S["gyro_y"]] == pytest.approx(st[X["v_alpha"]], abs=0.03 + lag)
        v_prev = st[X["v_alpha"]]
    # balanced and nearly at rest, the accelerometer feels g: 0.3 m/s^2 for its
    # 0.038 m/s^2 LSB, noise and errors, and the robot's own small accelerations
    assert np.linalg.norm(obs[:3]) == pytest.approx(9.81, abs=0.3)
    # the encoders count the wheels against the body (3.29): d = r_W (phi + alpha - alpha0);
    # 2 counts of quantization, 1 % for the soft contact's rolling radius
    phi = 0.5 * (obs[S["wheel_R"]] + obs[S["wheel_L"]])
    counts = 3600 / (2 * math.pi)
    assert phi == pytest.approx(st[X["d"]] / R_W - (st[X["alpha"]] - alpha0), abs=2 / counts + 0.01 * abs(phi))
    # the tracker's last pose reached the robot late (about 64 ms, at most 161 ms)
    assert 0 < obs[S["tracker_age"]] < 0.2
    assert obs[S["tracker_x"]] == pytest.approx(st[X["x"]], abs=0.01)
    assert obs[S["tracker_y"]] == pytest.approx(st[X["y"]], abs=0.01)
    assert obs[S["tracker_theta"]] == pytest.approx(st[X["theta"]], abs=math.radians(3))
    state_env = TwipEnv("balance", observation="state")
    obs, info = state_env.reset(seed=4)
    assert np.array_equal(obs, info["state"]) and obs[X["alpha"]] == alpha0


def test_the_observation_is_what_the_mcu_reads_at_the_next_tick():
    """The episode replayed in a twip.Sim with a Python controller writing the
    same duties: the env's observation after a step is, register for
    register, what that controller reads at the next tick, and looking ahead
    (ClosedLoop::ForwardToTick) leaves the run's bits alone."""
    acc_lsb = float(np.float32(3.9e-3) * np.float32(9.81))  # firmware/params.h, in float
    gyro_lsb = float(np.float32(3.14159265) / np.float32(180.0) / np.float32(16.4))
    env = TwipEnv("balance")
    obs, info = env.reset(seed=9)
    seen, duties = [obs], [(0, 0)]  # the reset's tick: motors off
    for _ in range(150):
        d = np.clip(np.rint(-K @ info["state"][LQR_STATES] / 7.4 * 1000), -1000, 1000).astype(int)
        duties.append(tuple(d))
        obs, _, _, _, info = env.step((d * 7.4 / 1000).astype(np.float32))
        seen.append(obs)
    read = []

    def replay(registers, rx_bytes):
        read.append(registers)
        return duties[len(read) - 1] if len(read) <= len(duties) else (0, 0)

    sim = twip.Sim(env.scenario, controller=replay)
    sim.step(len(duties))
    assert [sim.state[n] for n in STATE_NAMES] == list(info["state"])  # bit for bit
    sim.step()  # the tick after the last observation
    counts = 3600 / (2 * math.pi)

    def signed(c):  # the counters wrap modulo 2^16; they start at 0
        return (c + 32768) % 65536 - 32768

    for obs, regs in zip(seen, read[1:]):
        assert np.array_equal(np.rint(obs[0:3] / acc_lsb), regs["acc"])
        assert np.array_equal(np.rint(obs[3:6] / gyro_lsb), regs["gyro"])
        assert np.rint(obs[S["wheel_R"]] * counts) == signed(regs["encoder_R"])
        assert np.rint(obs[S["wheel_L"]] * counts) == signed(regs["encoder_L"])
    assert len(read) == len(seen) + 1


def test_lqr_through_the_env_balances_10_s_and_zero_volts_fall():
    env = gymnasium.make("twip/Balance-v0", observation="state")
    obs, _ = env.reset(seed=2)
    assert abs(obs[X["alpha"]]) > math.radians(1)
    total, ticks = 0.0, 0
    while True:
        obs, r, terminated, truncated, _ = env.step(lqr(obs))
        total, ticks = total + r, ticks + 1
        if terminated or truncated:
            break
    assert truncated and not terminated and ticks == 2000  # 10 s
    assert abs(obs[X["alpha"]]) < math.radians(3) and math.hypot(obs[X["x"]], obs[X["y"]]) < 0.2
    assert 0.9 * ticks < total < ticks  # near the reward's 1 per tick at the origin
    obs, _ = env.reset(seed=2)
    for ticks in range(1, 400):
        obs, r, terminated, truncated, _ = env.step(np.zeros(2, np.float32))
        if terminated:
            break
    assert terminated and abs(obs[X["alpha"]]) > math.radians(40) and ticks < 400


@pytest.mark.parametrize("task", ["balance", "setpoint"])
def test_reward_as_documented(task):
    env = TwipEnv(task, observation="state")
    obs, info = env.reset(seed=3)
    target = obs[-3:] if task == "setpoint" else (0.0, 0.0, 0.0)
    if task == "setpoint":
        assert obs.shape == (13,) and 0.1 <= math.hypot(target[0], target[1]) <= 0.5
    for u in ([2.0, -1.0], [7.4, 7.4], [0.5, 3.0]):
        _, r, _, _, info = env.step(np.array(u, np.float32))
        st = info["state"]
        tilt = (st[X["alpha"]] / math.radians(40)) ** 2
        volts = 0.05 * ((u[0] / 7.4) ** 2 + (u[1] / 7.4) ** 2) / 2
        rho = math.hypot(st[X["x"]] - target[0], st[X["y"]] - target[1])
        if task == "balance":
            expected = 1 - tilt - volts - (rho / 0.5) ** 2
        else:
            heading = abs(math.remainder(st[X["theta"]] - target[2], 2 * math.pi))
            expected = 1 - tilt - volts - rho / 0.5 - 0.5 * heading / math.pi
        assert r == pytest.approx(expected, abs=1e-12)


@pytest.fixture(scope="module")
def sync_reference():
    """gymnasium's SyncVectorEnv of three single envs: autoreset on the next step
    (max_steps 40 truncates within the run), random actions."""
    envs = gymnasium.vector.SyncVectorEnv([lambda: TwipEnv("setpoint", max_steps=40) for _ in range(3)])
    rng = np.random.default_rng(1)
    actions = rng.uniform(-3, 3, (100, 3, 2)).astype(np.float32)
    out = [envs.reset(seed=20)[0]]
    for a in actions:
        obs, r, term, trunc, _ = envs.step(a)
        out += [obs, r, term, trunc]
    envs.close()
    return actions, out


@pytest.mark.parametrize("threads", [1, 2])
def test_vector_env_equals_single_envs(threads, sync_reference):
    actions, ref = sync_reference
    envs = gymnasium.make_vec("twip/Setpoint-v0", num_envs=3, threads=threads, max_steps=40)
    assert isinstance(envs.unwrapped, TwipVectorEnv) and envs.unwrapped._twins.batch.threads == threads
    got = [envs.reset(seed=20)[0]]
    for a in actions:
        obs, r, term, trunc, _ = envs.step(a)
        assert obs in envs.observation_space
        got += [obs, r, term, trunc]
    assert sum(int(t.sum()) for t in ref[4::4]) >= 6  # every twin was truncated (autoreset) twice
    for g, e in zip(got, ref):
        assert np.array_equal(g, e)  # bit for bit


def test_bad_arguments_name_what_is_wrong():
    with pytest.raises(ValueError, match="task"):
        TwipEnv("dance")
    with pytest.raises(ValueError, match="observation"):
        TwipEnv(observation="pixels")
    with pytest.raises(ValueError, match="seed"):
        TwipEnv(scenario={"seed": 3})
    with pytest.raises(twip.ScenarioError, match="tracker.nosie_xy"):
        TwipEnv(scenario={"tracker": {"nosie_xy": 0.001}})
    with pytest.raises(ValueError, match="num_envs"):
        TwipVectorEnv(0)
    env = TwipEnv()
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2))
    env.reset(seed=1)
    with pytest.raises(ValueError, match="not finite"):
        env.step(np.array([np.nan, 0.0]))
    with pytest.raises(ValueError, match=r"shape \(2,\)"):
        env.step(np.zeros(3))


def test_the_examples_run(capsys, monkeypatch):
    from random_agent import episode as random_episode

    ticks, total, fell = random_episode("twip/Balance-v0", seed=1)
    assert fell and 1 <= ticks < 2000 and total < ticks  # random volts do not hold it
    monkeypatch.setattr(sys, "argv", ["random_agent.py", "twip/Setpoint-v0"])
    runpy.run_path("examples/random_agent.py", run_name="__main__")
    monkeypatch.setattr(sys, "argv", ["python_lqr.py"])
    runpy.run_path("examples/python_lqr.py", run_name="__main__")  # 60 s of scenarios/balance_5deg.json
    out = capsys.readouterr().out
    assert "twip/Setpoint-v0:" in out and "fell: False" in out
