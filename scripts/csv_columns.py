"""Reads a CSV file with a header row into {column: [float, ...]} (shared by the plot scripts)."""
import csv


def read_columns(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        return {}
    return {k: [float(r[k]) for r in rows] for k in rows[0]}
