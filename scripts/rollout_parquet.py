#!/usr/bin/env python3
"""summary.parquet of a `twip rollout` directory, from its summary.csv and rollout.json.

Usage: .venv/bin/python scripts/rollout_parquet.py DIR

`twip rollout` calls this at the end of a batch (and `twip rollout merge`).
The column types come from rollout.json (int64, bool, float64; empty cells
are nulls: not applicable, e.g. the fall time of a run that did not fall);
the units go into the schema's field metadata, and the manifest into the
file's metadata (key "twip_rollout"). Load with
pandas.read_parquet(DIR + "/summary.parquet") or pyarrow.parquet.read_table.
"""
import csv
import json
import os
import sys

import pyarrow as pa
import pyarrow.parquet as pq


def main(directory):
    with open(os.path.join(directory, "rollout.json")) as f:
        manifest = json.load(f)
    columns = manifest["columns"]
    with open(os.path.join(directory, "summary.csv"), newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        rows = list(reader)
    names = [c["name"] for c in columns]
    if header != names:
        sys.exit(f"{directory}/summary.csv: header {header} is not the columns of rollout.json {names}")
    types = {"int64": pa.int64(), "bool": pa.bool_(), "float64": pa.float64()}
    convert = {"int64": int, "bool": lambda s: s == "1", "float64": float}
    arrays, fields = [], []
    for i, c in enumerate(columns):
        kind = c["type"]
        values = [None if r[i] == "" else convert[kind](r[i]) for r in rows]
        arrays.append(pa.array(values, type=types[kind]))
        fields.append(pa.field(c["name"], types[kind], metadata={"unit": c["unit"]}))
    schema = pa.schema(fields, metadata={"twip_rollout": json.dumps(manifest)})
    table = pa.Table.from_arrays(arrays, schema=schema)
    tmp = os.path.join(directory, "summary.parquet.tmp")
    pq.write_table(table, tmp, compression="zstd")
    os.replace(tmp, os.path.join(directory, "summary.parquet"))


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
