"""twip.run against `build/twip run`, scenarios from files and dicts, errors."""
import json
import subprocess

import pytest

import twip

# What differs between two runs of the same scenario: the wall clock.
WALL_FIELDS = ("wall_time_s", "real_time_factor")


def without_wall(summary):
    return {k: v for k, v in summary.items() if k not in WALL_FIELDS}


@pytest.mark.parametrize("scenario", ["scenarios/setpoint_0p3m.json", "scenarios/encoder_lqr.json"])
def test_run_matches_the_tool(scenario, tmp_path, twip_tool):
    cli, py = tmp_path / "cli", tmp_path / "py"
    (py / "plots").mkdir(parents=True)
    for stale in ("report.md", "plots/states.png", "run.mp4"):  # an earlier run's, removed as the tool does
        (py / stale).write_text("old")
    (py / "notes.txt").write_text("mine")
    subprocess.run([str(twip_tool), "run", "--scenario", scenario, "--out", str(cli), "--no-report"],
                   check=True, capture_output=True)
    summary = twip.run(scenario, out=py)
    assert sorted(p.name for p in py.iterdir()) == sorted([p.name for p in cli.iterdir()] + ["notes.txt"])
    for name in ("run.csv", "telemetry.csv", "trace.csv", "tracker.csv", "trace.json"):
        assert (py / name).read_bytes() == (cli / name).read_bytes(), name
    on_disk = json.loads((py / "summary.json").read_text())
    cli_summary = json.loads((cli / "summary.json").read_text())
    assert without_wall(on_disk) == without_wall(cli_summary)
    assert without_wall(summary) == without_wall(on_disk)
    # without an output folder: the same summary, nothing written
    assert without_wall(twip.run(scenario)) == without_wall(on_disk)


def test_a_dict_is_checked_as_a_file(tmp_path):
    with open("scenarios/setpoint_0p3m.json") as f:
        d = json.load(f)
    d["duration"] = 10.0
    s = twip.load_scenario(d)
    assert s.path == "<dict>" and s.duration == 10.0 and s.seed == 7
    d["setpoints"] = [[3.0, 0.3, 0.0]]
    with pytest.raises(twip.ScenarioError, match="setpoints"):
        twip.load_scenario(d)


def test_a_bad_field_names_it_with_the_tools_text(tmp_path, twip_tool):
    bad = tmp_path / "bad.json"
    d = json.loads(open("scenarios/balance_5deg.json").read())
    d["settle_time"] = -1
    bad.write_text(json.dumps(d))
    with pytest.raises(twip.ScenarioError) as err:
        twip.load_scenario(bad)
    assert isinstance(err.value, ValueError)
    message = str(err.value)
    assert str(bad) in message and "settle_time" in message
    cli = subprocess.run([str(twip_tool), "run", "--scenario", str(bad), "--out", str(tmp_path / "o")],
                         capture_output=True, text=True)
    assert cli.returncode == 1
    assert message in cli.stderr
    with pytest.raises(twip.ScenarioError, match="cannot read"):
        twip.load_scenario(tmp_path / "missing.json")
    with pytest.raises(twip.ScenarioError, match="'colour'"):
        twip.load_scenario({"version": 1, "duration": 1.0, "colour": "red"})


def test_unknown_controller_names_the_known_ones():
    with pytest.raises(ValueError, match="encoder_lqr"):
        twip.Sim("scenarios/balance_5deg.json", controller="nope")
    with pytest.raises(TypeError):
        twip.Sim("scenarios/balance_5deg.json", controller=3)
