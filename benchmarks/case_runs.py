"""What the accuracy-vs-cost benchmarks share: run a case folder as a user would, timed,
and write the rows they collect as CSV."""
import csv
import json
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run_timed(case: Path):
    """(summary.json as a dict, wall time in s), or (None, wall time) after printing the error."""
    t0 = time.perf_counter()
    res = subprocess.run([sys.executable, "-m", "coupler", str(case), "--quiet"], cwd=ROOT,
                         capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if res.returncode:
        print(res.stderr[-2000:])
        return None, wall
    return json.loads((case / "results" / "summary.json").read_text()), wall


def write_rows(path: Path, rows: list[dict]):
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
