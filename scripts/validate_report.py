#!/usr/bin/env python3
"""Report of `twip validate --out DIR`: DIR/report.md with the checks table of
DIR/validation.json and the MuJoCo-versus-model plots of plot_validation.py
(DIR/<series>.png). Run by `twip validate --out DIR` after the plots; by hand:
    .venv/bin/python scripts/validate_report.py DIR
"""
import json
import pathlib
import sys

from plot_validation import TITLES


def main() -> None:
    if len(sys.argv) != 2:
        raise SystemExit("usage: validate_report.py DIR")
    folder = pathlib.Path(sys.argv[1])
    path = folder / "validation.json"
    if not path.exists():
        raise SystemExit(f"validate_report.py: {path}: missing; run `twip validate --out {folder}`")
    v = json.loads(path.read_text())
    lines = ["# Cross-validation: MuJoCo twin against the analytic model", "",
             f"Result: **{'all checks pass' if v.get('pass') else 'some checks FAIL'}** "
             "(`twip validate`, docs/validation.md).", "",
             "| check | analytic | MuJoCo | difference | tolerance | unit | pass |",
             "|---|---|---|---|---|---|---|"]
    for c in v.get("checks", []):
        lines.append(f"| {c['check']} | {c['analytic']:.6g} | {c['mujoco']:.6g} | {c['difference']:.3g} | "
                     f"{c['tolerance']:.3g} | {c['unit']} | {'yes' if c['pass'] else 'NO'} |")
    lines.append("")
    for n in v.get("notes", []):
        lines.append(f"- {n}")
    lines += ["", "## Time series (model dashed over MuJoCo solid, difference in red)", ""]
    for name, title in TITLES.items():
        if (folder / f"{name}.png").exists():
            lines += [f"### {title}", "", f"![{name}]({name}.png)", f"Data: [{name}.csv]({name}.csv)", ""]
    (folder / "report.md").write_text("\n".join(lines))
    print(f"wrote {folder / 'report.md'}")


if __name__ == "__main__":
    main()
