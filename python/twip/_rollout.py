"""Batch rollouts over randomized robots, the batch of `twip rollout`
(sim/rollout.h, docs/rollout.md), as a pyarrow Table; the shards can go to any
concurrent.futures.Executor or a Dask distributed.Client."""
import json
import os

import pyarrow as pa

from . import _core, _twip
from ._core import Scenario, scenario_text

_TYPES = {"int64": pa.int64(), "bool": pa.bool_(), "float64": pa.float64()}


def _batch(scenario, seed):
    """(text, path, data_dir, seed override or -1) of a scenario (a file name,
    a dict or a twip.Scenario), for the functions of twip._twip that parse it
    themselves, as a rollout's batch (with "randomize" and "success")."""
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
        raise ValueError(f"seed must be an integer >= 0 (got {seed!r})")
    if isinstance(scenario, Scenario):
        # with_seed keeps the file's text: its seed goes in as `twip run --seed` puts it in
        plain = _twip.parse_scenario(scenario.text, scenario.path, scenario._s.data_dir)
        own = scenario.seed if scenario.seed != plain.seed else -1
        return scenario.text, scenario.path, scenario._s.data_dir, own if seed is None else seed
    text, path = scenario_text(scenario)
    return text, path, _core.data_dir(), -1 if seed is None else seed


def _run_shard(text, path, data_dir, seed, count, shard_index, shard_count, threads):
    """One shard of the batch, the runs i with i % shard_count == shard_index:
    a list of (index, cells). Module-level, so that an executor can pickle it
    by name and run it in another process (which imports twip); there, the
    caller's data folder, or the worker's own where it has none."""
    if not os.path.isdir(os.path.join(data_dir, "mjcf")):
        data_dir = _core.data_dir()
    return _twip.rollout_shard(text, path, data_dir, seed, count, shard_index, shard_count, threads)


def _shard_results(executor, args, shards, threads):
    """The shards' rows, submitted to `executor` (a concurrent.futures.Executor,
    or anything with submit() returning futures with result(), such as a Dask
    distributed.Client) and gathered in shard order."""
    submit = getattr(executor, "submit", None)
    if not callable(submit):
        raise TypeError(f"executor must be a concurrent.futures.Executor or a dask distributed.Client "
                        f"(got {type(executor).__name__}, which has no submit())")
    futures = [submit(_run_shard, *args, i, shards, threads) for i in range(shards)]
    try:
        return [f.result() for f in futures]
    except BaseException:
        for f in futures:
            f.cancel()
        raise


def rollout(scenario, count, threads=None, executor=None, shards=None, seed=None):
    """Runs the batch of `twip rollout --scenario S --count N`: run i over a
    robot, sensors, start, clock and link drawn from its own seed (a pure
    function of the master seed and i); returns a pyarrow.Table with the
    columns, types, units (field metadata "unit") and manifest (schema
    metadata "twip_rollout") of the tool's summary.parquet, one row per run
    in index order, equal to the tool's table whatever the threads, shards or
    executor.

    scenario: a file name, a dict or a twip.Scenario (with "randomize" and
    "success", docs/scenarios.md); seed replaces the master seed.
    threads: C++ threads per shard (default: one per core without an
    executor, 1 with one). executor: None runs in this process; else a
    concurrent.futures.Executor (a ProcessPoolExecutor, Dask's
    client.get_executor()) or a Dask distributed.Client, which get `shards`
    tasks (default min(count, 256)), shard k holding the runs i with
    i % shards == k as `twip rollout --shard k/shards` does."""
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise ValueError(f"count must be an integer >= 1 (got {count!r})")
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int) or threads < 0):
        raise ValueError(f"threads must be an integer >= 0, 0 for one per core (got {threads!r})")
    if shards is not None and (isinstance(shards, bool) or not isinstance(shards, int) or not 1 <= shards <= count):
        raise ValueError(f"shards must be an integer in [1, count={count}] (got {shards!r})")
    if shards is not None and executor is None:
        raise ValueError("shards needs an executor (without one, the batch runs here on `threads` threads)")
    text, path, data_dir, seed = _batch(scenario, seed)
    manifest = json.loads(_twip.rollout_manifest(text, path, data_dir, seed, count))  # checks the scenario here
    args = (text, path, data_dir, seed, count)
    if executor is None:
        parts = [_run_shard(*args, 0, 1, 0 if threads is None else threads)]
    else:
        parts = _shard_results(executor, args, min(count, 256) if shards is None else shards,
                               1 if threads is None else threads)
    rows = sorted((row for part in parts for row in part), key=lambda r: r[0])
    if [r[0] for r in rows] != list(range(count)):
        raise RuntimeError(f"the shards returned runs {[r[0] for r in rows][:10]}... instead of 0..{count - 1}")
    return _table(manifest, [r[1] for r in rows])


def _table(manifest, cells):
    """The table of scripts/rollout_parquet.py from the rows' cells: the
    manifest's columns as int64, bool, float64, NaN (not applicable) as null."""
    arrays, fields = [], []
    for k, column in enumerate(manifest["columns"]):
        name, unit, kind = column["name"], column["unit"], column["type"]
        values = [row[k] for row in cells]
        if kind == "float64":
            values = [None if x != x else x for x in values]
        elif kind == "int64":
            values = [None if x != x else int(x) for x in values]
        else:
            values = [None if x != x else int(x) == 1 for x in values]
        arrays.append(pa.array(values, type=_TYPES[kind]))
        fields.append(pa.field(name, _TYPES[kind], metadata={"unit": unit}))
    schema = pa.schema(fields, metadata={"twip_rollout": json.dumps(manifest)})
    return pa.Table.from_arrays(arrays, schema=schema)

