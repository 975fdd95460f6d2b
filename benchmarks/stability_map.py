"""The stability envelope: where each method fails, measured on the real engines.

Each map is a module of benchmarks/stability/ with
  NAME, TITLE        file stem and chart title
  measure(work)      runs the sweep in the scratch folder `work`, returns rows (dicts)
  plot(png, rows)    draws the chart from the rows (also from the CSV: --replot)
  limit(rows)        the edge chosen from the rows: a dict printed and written beside the CSV
The rows go to docs/stability/<name>.csv, the edge to docs/stability/<name>_limit.json and the
chart to docs/img/stability_<name>.png; docs/stability.md shows them and says which limit of
the tool each one sets.

    .venv/bin/python benchmarks/stability_map.py                 every map (about 60 min of engine time on 2 cores)
    .venv/bin/python benchmarks/stability_map.py timestep swaps  some of them
    .venv/bin/python benchmarks/stability_map.py --replot        charts from the CSVs only
"""
import csv
import importlib
import json
import sys
import time
from pathlib import Path

from case_runs import ROOT, write_rows

MAPS = ("timestep", "stiffness", "swaps", "coupling", "linear_shell", "low_tension", "overload",
        "particle_element")
DOCS = ROOT / "docs" / "stability"
IMG = ROOT / "docs" / "img"


def read_rows(path: Path) -> list[dict]:
    """The CSV's rows with numbers as floats (empty cells as None)."""
    def value(v):
        if v == "":
            return None
        try:
            return float(v)
        except ValueError:
            return v

    with open(path, newline="") as fh:
        return [{k: value(v) for k, v in r.items()} for r in csv.DictReader(fh)]


def run_map(name: str, replot: bool, work: Path) -> None:
    mod = importlib.import_module(f"stability.{name}")
    csv_path = DOCS / f"{mod.NAME}.csv"
    t0 = time.perf_counter()
    if replot:
        rows = read_rows(csv_path)
    else:
        rows = mod.measure(work / mod.NAME)
        write_rows(csv_path, rows)
    edge = mod.limit(rows)
    (DOCS / f"{mod.NAME}_limit.json").write_text(json.dumps(edge, indent=2) + "\n")
    mod.plot(IMG / f"stability_{mod.NAME}.png", rows)
    print(f"[{mod.NAME}] {mod.TITLE}: {len(rows)} rows, {time.perf_counter() - t0:.0f} s; edge: "
          + ", ".join(f"{k} = {v}" for k, v in edge.items()), flush=True)


def main(argv):
    names = [a for a in argv if not a.startswith("--")] or list(MAPS)
    bad = [n for n in names if n not in MAPS]
    if bad:
        sys.exit(f"unknown map(s) {', '.join(bad)}; the maps are: {', '.join(MAPS)}")
    DOCS.mkdir(parents=True, exist_ok=True)
    work = ROOT / "benchmarks" / "out" / "stability"
    for n in names:
        run_map(n, "--replot" in argv, work)


if __name__ == "__main__":
    main(sys.argv[1:])
