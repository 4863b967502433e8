"""Gymnasium environments of the twin (docs/python.md "Gymnasium environments").

twip/Balance-v0 holds the robot upright near the origin from a random tilt;
twip/Setpoint-v0 drives it to a random set point and heading. The action is
the two terminal voltages [V], held for one 5 ms tick of the robot clock;
the observation is what the MCU reads at the next tick, in SI units, or
the true state (observation="state"). The twins are twip._twip.Batch
(python/src/vector.cc): a closed loop each, stepped in C++, N of them on C++
threads for the vector form.
"""
import json
import math

import gymnasium
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _twip
from ._core import data_dir

DT = 0.005  # [s] the robot's tick (robot_clock.period)
U_MAX = 7.4  # [V] the battery: the PWM's full scale
FALL = math.radians(40)  # [rad] terminated beyond this tilt (the firmware's fall limit, firmware.fall_tilt_deg)

SENSOR_NAMES = ("acc_x", "acc_y", "acc_z", "gyro_x", "gyro_y", "gyro_z", "wheel_R", "wheel_L",
                "tracker_x", "tracker_y", "tracker_theta", "tracker_age")
STATE_NAMES = ("x", "y", "theta", "alpha", "v_alpha", "d", "v_d", "v_theta", "i_R", "i_L")
TARGET_NAMES = ("target_x", "target_y", "target_theta")
_SCENARIO_NAME = "<env scenario>"  # the name in error messages
_ALPHA, _X, _Y, _THETA = STATE_NAMES.index("alpha"), 0, 1, 2

# The registers' full scales in SI, from the chips' scales as the firmware has
# them in float (firmware/params.h): int16 registers reach -32768 LSB.
_ACC_MAX = 32768 * float(np.float32(3.9e-3) * np.float32(9.81))
_GYRO_MAX = 32768 * float(np.float32(3.14159265) / np.float32(180.0) / np.float32(16.4))
_PI32 = float(np.float32(np.pi))  # the tracker's float theta reaches float(pi) > math.pi

# Reward weights (docs/python.md)
W_TILT = 1.0  # per (alpha / FALL)^2
W_VOLTS = 0.05  # per mean (u / U_MAX)^2
BALANCE_RADIUS = 0.5  # [m] Balance: per (distance / 0.5 m)^2
SETPOINT_SCALE = 0.5  # [m] Setpoint: per distance / 0.5 m
W_HEADING = 0.5  # Setpoint: per |heading error| / pi


class _Task:
    """What differs between the two tasks: the draws of an episode and the reward."""

    def __init__(self, name, max_steps, tilt_deg):
        self.name, self.max_steps, self.tilt_deg = name, max_steps, tilt_deg
        self.has_target = name == "setpoint"

    def draw(self, rng):
        """(start tilt [deg], target (x, y, theta)), in this order from rng."""
        alpha_deg = rng.uniform(-self.tilt_deg, self.tilt_deg)
        if not self.has_target:
            return alpha_deg, (0.0, 0.0, 0.0)
        r, bearing, heading = rng.uniform(0.1, 0.5), rng.uniform(-np.pi, np.pi), rng.uniform(-np.pi, np.pi)
        return alpha_deg, (r * math.cos(bearing), r * math.sin(bearing), heading)

    def reward(self, state, actions, targets):
        tilt = W_TILT * (state[:, _ALPHA] / FALL) ** 2
        volts = W_VOLTS * np.mean((actions / U_MAX) ** 2, axis=1)
        dist = np.hypot(state[:, _X] - targets[:, 0], state[:, _Y] - targets[:, 1])
        if not self.has_target:
            return 1.0 - tilt - volts - (dist / BALANCE_RADIUS) ** 2
        heading = np.abs(np.angle(np.exp(1j * (state[:, _THETA] - targets[:, 2]))))
        return 1.0 - tilt - volts - dist / SETPOINT_SCALE - W_HEADING * heading / np.pi


TASKS = {"balance": _Task("balance", 2000, 10.0), "setpoint": _Task("setpoint", 3000, 3.0)}


def _spaces(task, observation):
    if observation == "sensors":
        high = [_ACC_MAX] * 3 + [_GYRO_MAX] * 3 + [np.inf] * 4 + [_PI32, np.inf]
        low = [-h for h in high[:11]] + [0.0]
    elif observation == "state":
        high = [np.inf] * len(STATE_NAMES)
        low = [-h for h in high]
    else:
        raise ValueError(f"observation must be 'sensors' or 'state' (got {observation!r})")
    if task.has_target:
        high += [0.5, 0.5, np.pi]
        low += [-0.5, -0.5, -np.pi]
    obs = gymnasium.spaces.Box(np.array(low), np.array(high), dtype=np.float64)
    return obs, gymnasium.spaces.Box(-U_MAX, U_MAX, (2,), dtype=np.float32)


class _Twins:
    """N episodes of one task on a Batch: the one place of the episode's draws,
    scenario, observation, reward and termination, for both env forms."""

    def __init__(self, task, n, threads, observation, max_steps, model, scenario):
        if task not in TASKS:
            raise ValueError(f"task must be one of {sorted(TASKS)} (got {task!r})")
        self.task = TASKS[task]
        self.observation_space, self.action_space = _spaces(self.task, observation)
        self.state_obs = observation == "state"
        self.max_steps = self.task.max_steps if max_steps is None else max_steps
        if isinstance(self.max_steps, bool) or not isinstance(self.max_steps, int) or self.max_steps < 1:
            raise ValueError(f"max_steps must be an integer >= 1 (got {self.max_steps!r})")
        scenario = dict(scenario or {})
        owned = {"duration", "seed", "start", "controller", "input"} & set(scenario)
        if owned:
            raise ValueError(f"scenario: the env sets {sorted(owned)} itself: leave them out")
        self.base = {"version": 1, "model": model, **scenario}
        # checked now, as twip run checks a file: a bad field raises ScenarioError naming it
        _twip.parse_scenario(json.dumps(dict(self.base, duration=(self.max_steps + 3) * DT)), _SCENARIO_NAME,
                             data_dir())
        self.batch = _twip.Batch(n, threads, data_dir())
        self.rngs = [None] * n
        self.targets = np.zeros((n, 3))
        self.steps = np.zeros(n, dtype=np.int64)
        self.scenarios = [None] * n
        self._state = None

    def start(self, slots):
        """New episodes on `slots`, drawn from their generators."""
        texts = []
        for i in slots:
            rng = self.rngs[i]
            alpha_deg, target = self.task.draw(rng)
            seed = int(rng.integers(0, 2**63 - 1))  # sensors, tracker, link
            self.targets[i] = target
            self.steps[i] = 0
            scenario = dict(self.base, duration=(self.max_steps + 3) * DT, seed=seed,
                            start={"alpha_deg": float(alpha_deg)})
            self.scenarios[i] = scenario
            texts.append(json.dumps(scenario))
        self.batch.reset(list(slots), texts)
        self._state = None

    def step(self, actions, skip=()):
        """One tick of the slots not in `skip`; (reward, terminated, truncated) of all."""
        actions = np.asarray(actions, dtype=np.float64)
        if actions.size != 2 * len(self.steps):
            shape = "(2,)" if len(self.steps) == 1 else f"({len(self.steps)}, 2)"
            raise ValueError(f"actions must have the shape {shape}: (u_R, u_L) [V] per env (got {actions.shape})")
        actions = np.clip(actions.reshape(-1, 2), -U_MAX, U_MAX)
        skip = [int(i) for i in skip]
        self.batch.step(np.ascontiguousarray(actions), skip)
        self._state = None
        if skip:
            stepped = np.ones(len(self.steps), dtype=bool)
            stepped[skip] = False
            self.steps[stepped] += 1
        else:
            self.steps += 1
        state = self.true_state()
        reward = self.task.reward(state, actions, self.targets)
        terminated = np.abs(state[:, _ALPHA]) > FALL
        truncated = ~terminated & (self.steps >= self.max_steps)
        return reward, terminated, truncated

    def true_state(self):
        """The true states (n, 10) after the last reset or step."""
        if self._state is None:
            self._state = self.batch.state()
        return self._state

    def observe(self):
        obs = self.true_state().copy() if self.state_obs else self.batch.sensors()
        return np.hstack([obs, self.targets]) if self.task.has_target else obs


class TwipEnv(gymnasium.Env):
    """One twin (docs/python.md). task: "balance" or "setpoint"; observation:
    "sensors" (what the MCU reads, SI) or "state" (the true state); max_steps:
    ticks to truncation (2000 = 10 s, 3000 for setpoint); model: the scene
    (mjcf/); scenario: more scenario fields (docs/scenarios.md: tracker, link,
    robot, pushes, ...)."""

    metadata = {"render_modes": [], "render_fps": int(1 / DT)}

    def __init__(self, task="balance", observation="sensors", max_steps=None, model="scene_fast.xml",
                 scenario=None):
        self._twins = _Twins(task, 1, 1, observation, max_steps, model, scenario)
        self.observation_space, self.action_space = self._twins.observation_space, self._twins.action_space
        self._started = False

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self._twins.rngs[0] = self.np_random
        self._twins.start([0])
        self._started = True
        return self._twins.observe()[0], self._info()

    def step(self, action):
        if not self._started:
            raise RuntimeError("step before reset: call reset() first")
        reward, terminated, truncated = self._twins.step(action)
        self._started = not (terminated[0] or truncated[0])
        return self._twins.observe()[0], float(reward[0]), bool(terminated[0]), bool(truncated[0]), self._info()

    @property
    def scenario(self):
        """The scenario of the episode (a dict): twip.run or twip.Sim replay it
        with another controller."""
        return json.loads(json.dumps(self._twins.scenarios[0]))

    def _info(self):
        return {"time": self._twins.batch.times()[0], "state": self._twins.true_state()[0].copy()}


class TwipVectorEnv(VectorEnv):
    """num_envs twins stepped together on `threads` C++ threads (docs/python.md);
    the other arguments as TwipEnv. Sub-env i is the TwipEnv reset with seed + i
    and stepped with row i of the actions, whatever the thread count;
    autoreset on the next step (AutoresetMode.NEXT_STEP)."""

    metadata = {"render_modes": [], "render_fps": int(1 / DT), "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs, task="balance", observation="sensors", max_steps=None, model="scene_fast.xml",
                 scenario=None, threads=1):
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1 (got {num_envs!r})")
        if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
            raise ValueError(f"threads must be an integer >= 1 (got {threads!r})")
        self._twins = _Twins(task, num_envs, threads, observation, max_steps, model, scenario)
        self.num_envs = num_envs
        self.single_observation_space = self._twins.observation_space
        self.single_action_space = self._twins.action_space
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._ended = np.zeros(num_envs, dtype=bool)
        self._started = False

    def reset(self, *, seed=None, options=None):
        if seed is None or isinstance(seed, int):
            seeds = [None if seed is None else seed + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"reset: {len(seeds)} seeds for {self.num_envs} environments")
        super().reset(seed=seeds[0])
        for i, s in enumerate(seeds):
            if s is not None or self._twins.rngs[i] is None:
                self._twins.rngs[i] = seeding.np_random(s)[0]
        self._twins.start(range(self.num_envs))
        self._ended[:] = False
        self._started = True
        return self._twins.observe(), self._infos()

    def step(self, actions):
        if not self._started:
            raise RuntimeError("step before reset: call reset() first")
        resetting = np.flatnonzero(self._ended)
        if resetting.size:
            self._twins.start(resetting)
        reward, terminated, truncated = self._twins.step(actions, skip=resetting)
        reward[resetting], terminated[resetting], truncated[resetting] = 0.0, False, False
        self._ended = terminated | truncated
        return self._twins.observe(), reward, terminated, truncated, self._infos()

    def _infos(self):
        return {"state": self._twins.true_state(), "_state": np.ones(self.num_envs, dtype=bool)}


def _register():
    for env_id, task in (("twip/Balance-v0", "balance"), ("twip/Setpoint-v0", "setpoint")):
        if env_id not in gymnasium.registry:
            gymnasium.register(env_id, entry_point=TwipEnv, vector_entry_point=TwipVectorEnv,
                               kwargs={"task": task})


_register()
