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
import json
import os
import sys

import pyarrow as pa
import pyarrow.csv as pcsv
import pyarrow.parquet as pq


def main(directory):
    with open(os.path.join(directory, "rollout.json")) as f:
        manifest = json.load(f)
    columns = manifest["columns"]
    path = os.path.join(directory, "summary.csv")
    with open(path, newline="") as f:
        header = f.readline().rstrip("\r\n").split(",")
    names = [c["name"] for c in columns]
    if header != names:
        sys.exit(f"{path}: header {header} is not the columns of rollout.json {names}")
    types = {"int64": pa.int64(), "bool": pa.bool_(), "float64": pa.float64()}
    fields = [pa.field(c["name"], types[c["type"]], metadata={"unit": c["unit"]}) for c in columns]
    schema = pa.schema(fields, metadata={"twip_rollout": json.dumps(manifest)})
    # Arrow's CSV reader: typed columns straight from the text, memory about
    # the table's (8 bytes a cell), not a Python object per cell.
    try:
        table = pcsv.read_csv(
            path,
            convert_options=pcsv.ConvertOptions(
                column_types={f.name: f.type for f in fields}, null_values=[""], strings_can_be_null=True,
                true_values=["1"], false_values=["0"]))
    except pa.ArrowInvalid as e:
        sys.exit(f"{path}: {e}")
    table = table.cast(schema).combine_chunks()
    tmp = os.path.join(directory, "summary.parquet.tmp")
    pq.write_table(table, tmp, compression="zstd")
    os.replace(tmp, os.path.join(directory, "summary.parquet"))


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
