#!/usr/bin/env python3
"""Compares two output trees of scripts/compare_outputs.sh (base and after).

CSV outputs must be byte-identical. summary.json is compared as JSON: every
value the base has must be equal in the after tree (numbers to the bit, as
nlohmann::json prints the shortest round-trip form); fields only the after
tree has are allowed (new outputs); wall-clock fields are skipped; the two
source trees' paths are read as one. Exit 1 with the differences listed.
"""
import argparse
import json
import pathlib
import sys

# Fields that depend on the wall clock, not on the simulation.
WALL_CLOCK = {"wall_time_s", "real_time_factor", "wall_s", "runs_per_s"}
BYTE_FILES = ("run.csv", "telemetry.csv", "trace.csv", "tracker.csv", "summary.csv")


def normalize(v, roots):
    if isinstance(v, str):
        for r in roots:
            v = v.replace(r, "<tree>")
        return v
    if isinstance(v, list):
        return [normalize(x, roots) for x in v]
    if isinstance(v, dict):
        return {k: normalize(x, roots) for k, x in v.items()}
    return v


def compare_json(base, after, where, out):
    if isinstance(base, dict):
        if not isinstance(after, dict):
            out.append(f"{where}: an object in the base, {type(after).__name__} after")
            return
        for k, v in base.items():
            if k in WALL_CLOCK:
                continue
            if k not in after:
                out.append(f"{where}.{k}: missing after")
                continue
            compare_json(v, after[k], f"{where}.{k}", out)
        return
    if isinstance(base, list):
        if not isinstance(after, list) or len(after) != len(base):
            out.append(f"{where}: list of {len(base)} in the base, {after!r:.80} after")
            return
        for i, (b, a) in enumerate(zip(base, after)):
            compare_json(b, a, f"{where}[{i}]", out)
        return
    if type(base) is not type(after) or base != after:
        out.append(f"{where}: {base!r} in the base, {after!r} after")


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--base", required=True, type=pathlib.Path)
    ap.add_argument("--after", required=True, type=pathlib.Path)
    ap.add_argument("--base-root", required=True)
    ap.add_argument("--after-root", required=True)
    ap.add_argument("--changed", action="append", default=[],
                    help="a summary.json field (top level, e.g. hold) a change meant to move: "
                         "not compared, and named in the result")
    a = ap.parse_args()
    WALL_CLOCK.update(a.changed)
    diffs, compared = [], 0
    for b in sorted(a.base.rglob("*")):
        rel = b.relative_to(a.base)
        if not b.is_file():
            continue
        af = a.after / rel
        if b.name in BYTE_FILES:
            compared += 1
            if not af.exists():
                diffs.append(f"{rel}: missing after")
            elif b.read_bytes() != af.read_bytes():
                bl, al = b.read_bytes().splitlines(), af.read_bytes().splitlines()
                first = next((i for i, (x, y) in enumerate(zip(bl, al)) if x != y), min(len(bl), len(al)))
                diffs.append(f"{rel}: differs from line {first + 1} ({len(bl)} lines in the base, {len(al)} after)")
        elif b.name == "summary.json":
            compared += 1
            if not af.exists():
                diffs.append(f"{rel}: missing after")
                continue
            jb = normalize(json.loads(b.read_text()), [a.base_root])
            ja = normalize(json.loads(af.read_text()), [a.after_root])
            out = []
            compare_json(jb, ja, str(rel), out)
            diffs.extend(out)
    if compared == 0:
        print(f"compare_outputs: no outputs found under {a.base}", file=sys.stderr)
        return 1
    if diffs:
        print(f"compare_outputs: {len(diffs)} difference(s) in {compared} files:")
        for d in diffs:
            print("  " + d)
        return 1
    skipped = f" (summary.json fields not compared: {', '.join(a.changed)})" if a.changed else ""
    print(f"compare_outputs: {compared} files identical{skipped}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
