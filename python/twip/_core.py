"""Scenarios, runs and the stepped loop over the C++ harness (twip._twip)."""
import json
import os

from . import _twip

ScenarioError = _twip.ScenarioError  # a ValueError; the message names the file and the field
ModelError = _twip.ModelError  # a ValueError: the MJCF does not load or lacks what the twin needs
OutputError = _twip.OutputError  # an OSError: an output file cannot be written

# firmware::Mode (firmware/firmware.h)
_MODES = {0: "idle", 1: "balancing", 2: "setpoint", 3: "fallen", 4: "trajectory"}


def data_dir():
    """The folder with mjcf/ and scenarios/: $TWIP_DATA_DIR if set, else the
    installed package's data/ (a wheel), else the source tree it was built from."""
    env = os.environ.get("TWIP_DATA_DIR")
    if env:
        return env
    here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data")
    if os.path.isfile(os.path.join(here, "mjcf", "scene.xml")):
        return here
    return _twip.source_dir


class Scenario:
    """A closed-loop scenario, parsed and checked by the same parser as
    `twip run` (docs/scenarios.md). Made by load_scenario."""

    def __init__(self, parsed):
        self._s = parsed

    @property
    def path(self):
        """The file name as given, or "<dict>"."""
        return self._s.path

    @property
    def text(self):
        """The scenario's JSON text as read (before any seed override)."""
        return self._s.text

    duration = property(lambda self: self._s.duration, doc="[s] simulated time")
    seed = property(lambda self: self._s.seed, doc="the master seed")
    model = property(lambda self: self._s.model, doc="the MJCF scene, resolved")
    controller = property(lambda self: self._s.controller, doc="the scenario's controller name")

    def with_seed(self, seed):
        """The same scenario with the master seed replaced (and the seeds
        derived from it), as `twip run --seed`."""
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise ValueError(f"seed must be an integer >= 0 (got {seed!r})")
        return Scenario(_twip.parse_scenario(self._s.text, self._s.path, self._s.data_dir, seed))

    def __repr__(self):
        return f"twip.Scenario({self.path!r}, duration={self.duration}, seed={self.seed})"


def load_scenario(scenario, seed=None):
    """A Scenario from a file name, a dict (checked exactly as a file, named
    "<dict>" in messages) or a Scenario. ScenarioError (a ValueError) names the
    file and the field, with the text of `twip run`."""
    if isinstance(scenario, Scenario):
        return scenario if seed is None else scenario.with_seed(seed)
    text, path = scenario_text(scenario)
    s = Scenario(_twip.parse_scenario(text, path, data_dir()))
    return s if seed is None else s.with_seed(seed)


def scenario_text(scenario):
    """(JSON text, name) of a scenario given as a file name or a dict (named
    "<dict>"), unparsed. ScenarioError if the file cannot be read."""
    if isinstance(scenario, dict):
        return json.dumps(scenario), "<dict>"
    if isinstance(scenario, (str, os.PathLike)):
        path = os.fspath(scenario)
        try:
            with open(path, encoding="utf-8") as f:
                return f.read(), path
        except OSError:
            raise ScenarioError(f"{path}: cannot read the scenario file") from None
    raise TypeError(f"a scenario is a file name, a dict or a twip.Scenario (got {type(scenario).__name__})")


def controller_names():
    """The registered C++ controllers ("encoder_lqr", "firmware", ...)."""
    return list(_twip.controller_names())


def encoder_lqr_gain(dt=0.005):
    """The gain K (2 x 6 nested lists) of the in-tree encoder_lqr example:
    (u_R, u_L) [V] = -K (d, theta, alpha, v_alpha, v_d, v_theta) (sim/encoder_lqr.h)."""
    return _twip.encoder_lqr_gain(dt)


def run(scenario, out=None, controller=None):
    """Runs the scenario to its end; returns the summary as a dict (the content
    of summary.json). With `out`, writes into that folder what `twip run
    --no-report` writes (run.csv, telemetry.csv, summary.json, trace.json,
    trace.csv, tracker.csv), removing first what an earlier run left there. `controller`: as for Sim (not "voltages"). An
    exception in a Python controller stops the run and is raised here
    unchanged; none of the run's files is left behind then."""
    s = load_scenario(scenario)
    if out is not None:
        out = os.fspath(out)
        os.makedirs(out, exist_ok=True)
        _twip.remove_run_outputs(out)  # what an earlier run left there, as `twip run` does
    return json.loads(_twip.run(s._s, controller, out or ""))


class Sim:
    """A closed loop stepped from Python, 5 ms ticks of the robot clock at a time.

    controller: None (the scenario's own, the thesis "firmware" by default),
    a registered name ("firmware", "encoder_lqr"), "voltages" (open loop:
    set_voltages holds terminal voltages), or a callable
    f(registers, rx_bytes) -> (duty_R, duty_L) or (duty_R, duty_L, tx_bytes)
    called at every tick (docs/python.md)."""

    def __init__(self, scenario, controller=None):
        self._scenario = load_scenario(scenario)
        self._controller = controller
        self._loop = None
        self.reset()

    def reset(self, seed=None):
        """Back to the start; with `seed` the scenario's master seed replaced
        (as `twip run --seed`), else the scenario's own."""
        s = self._scenario if seed is None else self._scenario.with_seed(seed)
        self._loop = None  # the old loop (and its controller) first
        self._loop = _twip.Loop(s._s, self._controller)
        self.scenario = s
        return self

    def step(self, ticks=1):
        """Runs `ticks` ticks (the C++ loop; Python only for a Python
        controller); returns how many were run, fewer once the scenario's
        duration is reached."""
        if isinstance(ticks, bool) or not isinstance(ticks, int):
            raise TypeError(f"ticks must be an int (got {ticks!r})")
        return self._loop.step(ticks)

    def set_voltages(self, u_R, u_L):
        """[V] terminal voltages, held from the next tick until changed
        (controller="voltages"); to the PWM's resolution of u_battery / 1000."""
        self._loop.set_voltages(float(u_R), float(u_L))

    time = property(lambda self: self._loop.time, doc="[s] simulated time")
    ticks = property(lambda self: self._loop.ticks, doc="ticks run")
    done = property(lambda self: self._loop.done, doc="the scenario's duration is reached")
    state = property(
        lambda self: self._loop.state,
        doc="the true state: t, x, y, theta, alpha, v_alpha, d, v_d, v_theta, i_R, i_L [SI]",
    )
    registers = property(
        lambda self: self._loop.registers,
        doc="the raw registers now: acc, gyro (3 each, chip frame), encoder_R, encoder_L",
    )
    duties = property(lambda self: self._loop.duties, doc="the PWM duties (R, L) the controller wrote last")
    controller = property(lambda self: self._loop.controller, doc="the controller's name in the summary")

    @property
    def mode(self):
        """The thesis firmware's mode ("idle", "balancing", "setpoint",
        "fallen", "trajectory"), None with another controller."""
        m = self._loop.mode
        return None if m is None else _MODES.get(m, str(m))

    def summary(self):
        """The summary so far as a dict (the content of summary.json)."""
        return json.loads(self._loop.summary())
