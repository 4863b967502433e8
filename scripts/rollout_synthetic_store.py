"""Synthetic shard folders of one `twip rollout` batch, for timing the merge.

    rollout_synthetic_store.py TEMPLATE_DIR COUNT SHARDS OUT_DIR

TEMPLATE_DIR is a real batch folder (its rollout.json gives the scenario
hash, columns and parameters; the cells of its first run are the pattern).
OUT_DIR/shard_K (K < SHARDS) gets a rollout.json of a batch of COUNT runs,
shard K/SHARDS, and a runs.jsonl with that shard's runs i % SHARDS == K:
each run's index and seed set, the other cells of the pattern scaled by a
random factor (fixed seed), so that every line has the digits of a real
record. `twip rollout merge OUT_DIR/shard_* --out M` accepts them as one
batch. Used by scripts/rollout_cluster_bench.sh (docs/rollout.md).
"""

import json
import os
import random
import sys


def main():
    if len(sys.argv) != 5:
        sys.exit(__doc__)
    template, count, shards, out = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
    if count < 1 or not 1 <= shards <= count:
        sys.exit(f"rollout_synthetic_store.py: need COUNT >= 1 and 1 <= SHARDS <= COUNT (got {count}, {shards})")
    with open(os.path.join(template, "rollout.json")) as f:
        manifest = json.load(f)
    with open(os.path.join(template, "runs.jsonl")) as f:
        pattern = json.loads(f.readline())
    types = [c["type"] for c in manifest["columns"]]
    names = [c["name"] for c in manifest["columns"]]
    assert names[:3] == ["index", "seed", "success"], names[:3]
    rng = random.Random(1)
    manifest["count"] = count
    for k in range(shards):
        d = os.path.join(out, f"shard_{k}")
        os.makedirs(d, exist_ok=True)
        manifest["shard"] = {"index": k, "count": shards}
        with open(os.path.join(d, "rollout.json"), "w") as f:
            json.dump(manifest, f, indent=2)
            f.write("\n")
        with open(os.path.join(d, "runs.jsonl"), "w") as f:
            for i in range(k, count, shards):
                cells = []
                for c, (t, x) in enumerate(zip(types, pattern["cells"])):
                    if c == 0:
                        cells.append(i)
                    elif c == 1:
                        cells.append(rng.getrandbits(53))
                    elif x is None or t != "float64":
                        cells.append(x)
                    else:
                        cells.append(x * rng.uniform(0.5, 1.5))
                f.write(json.dumps({"cells": cells, "index": i, "wall_s": rng.uniform(0.5, 5)},
                                   separators=(",", ":")) + "\n")


if __name__ == "__main__":
    main()
