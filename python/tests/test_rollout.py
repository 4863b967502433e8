"""twip.rollout against `build/twip rollout`: in this process on 1 and 2
threads, through a process pool and a Dask LocalCluster of worker processes."""
import concurrent.futures
import json
import subprocess

import distributed
import pyarrow.parquet as pq
import pytest

import twip

COUNT = 8


@pytest.fixture(scope="module")
def batch(tmp_path_factory, twip_tool):
    """A short batch (setpoint_0p3m.json cut to 2 s, randomized as the tool's
    defaults) and the tool's summary.parquet of it."""
    d = tmp_path_factory.mktemp("rollout")
    with open("scenarios/setpoint_0p3m.json") as f:
        s = json.load(f)
    s.update(duration=2.0, settle_time=0.5, setpoints=[[0.5, 0.05, 0.0, 0.0]])
    scenario = d / "mc.json"
    scenario.write_text(json.dumps(s, indent=1))
    subprocess.run([str(twip_tool), "rollout", "--scenario", str(scenario), "--count", str(COUNT),
                    "--threads", "2", "--out", str(d / "cli")], check=True, capture_output=True)
    return str(scenario), pq.read_table(d / "cli" / "summary.parquet")


def assert_same_table(table, cli):
    assert table.schema.names == cli.schema.names
    assert table.num_rows == COUNT
    assert table.column("index").to_pylist() == list(range(COUNT))
    for name in cli.schema.names:  # per column first: a difference names its column
        assert table.column(name).equals(cli.column(name)), name
    # units, manifest and all: the same table as the tool's file
    assert table.equals(cli, check_metadata=True)


@pytest.mark.parametrize("threads", [1, 2])
def test_in_this_process_equals_the_tool(batch, threads):
    scenario, cli = batch
    assert_same_table(twip.rollout(scenario, COUNT, threads=threads), cli)


def test_the_runs_differ_and_some_cells_are_null(batch):
    """Not a table of copies: each run its own seed and robot."""
    _, cli = batch
    seeds = cli.column("seed").to_pylist()
    assert len(set(seeds)) == COUNT
    masses = cli.column("p_body_mass").to_pylist()
    assert len(set(masses)) == COUNT
    assert cli.column("t_fall_s").null_count == COUNT - sum(cli.column("fell").to_pylist())


def test_a_process_pool_equals_the_tool(batch):
    scenario, cli = batch
    with concurrent.futures.ProcessPoolExecutor(2) as pool:
        assert_same_table(twip.rollout(scenario, COUNT, executor=pool, shards=3), cli)


def test_a_dask_cluster_equals_the_tool(batch):
    scenario, cli = batch
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as c, \
            distributed.Client(c) as client:
        # the Client itself and its concurrent.futures view
        assert_same_table(twip.rollout(scenario, COUNT, executor=client), cli)
        assert_same_table(twip.rollout(scenario, COUNT, executor=client.get_executor(), shards=2), cli)
        # the shards ran in the workers' processes, not here
        pids = set(client.run(lambda: __import__("os").getpid()).values())
        assert len(pids) == 2 and __import__("os").getpid() not in pids


def test_bad_input_names_it(batch, tmp_path):
    scenario, _ = batch
    with pytest.raises(ValueError, match="count"):
        twip.rollout(scenario, 0)
    with pytest.raises(ValueError, match="shards"):
        twip.rollout(scenario, 4, shards=5, executor=concurrent.futures.ThreadPoolExecutor(1))
    with pytest.raises(TypeError, match="submit"):
        twip.rollout(scenario, 4, executor=object())
    bad = json.loads(open(scenario).read())
    bad["randomize"] = {"body.mass": {"dist": "uniform", "rel": 5}}
    with pytest.raises(twip.ScenarioError, match="randomize.body.mass"):
        twip.rollout(bad, 4)


def test_seed_replaces_the_master_seed(batch):
    scenario, cli = batch
    reseeded = twip.rollout(scenario, 2, threads=2, seed=8)
    with open(scenario) as f:
        d = dict(json.load(f), seed=8)
    assert reseeded.equals(twip.rollout(d, 2, threads=2))  # the same runs (the manifests name other texts)
    # a twip.Scenario made with another seed carries it (its text is the file's)
    assert reseeded.equals(twip.rollout(twip.load_scenario(scenario).with_seed(8), 2, threads=2))
    assert reseeded.column("seed").to_pylist() != cli.column("seed").to_pylist()[:2]
