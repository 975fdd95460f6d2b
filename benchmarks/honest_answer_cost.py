"""What an honest answer for the seed scene costs: the wall time
of `cases/auto_seed` with fidelity auto — independent beds side by side, as many as its
target error needs — to a combined standard error (the scatter between beds included) of
<= 1 % on Fr2a and Fr2b and <= 2 % on every other bearing load and the sag; beside it the
same beds one-way (coupling.mode pinned) for the two-way / one-way ratio, and LIGGGHTS'
share of "Other" in its loop time (summary.json dem.timing of every bed). One run, both
variants one after the other on the same machine.

    .venv/bin/python benchmarks/honest_answer_cost.py [OUT_DIR]     (about 4 min on 2 cores)

Goals: <= 60 s on 2 cores, two-way <= 1.15 x one-way, "Other" <= 25 %.
"""
import json
import re
import shutil
import sys
import tempfile
from pathlib import Path

from case_runs import ROOT, run_variant, write_rows

GOALS = {"Fr2a": 0.01, "Fr2b": 0.01, "Fr1a": 0.02, "Fr1b": 0.02, "Fr3a": 0.02, "Fr3b": 0.02, "sag": 0.02}


def relative_errors(s: dict) -> dict:
    out = {}
    for path, o in s["beds"]["outputs"].items():
        m = re.match(r"bearing_loads_middle_station_N\.(Fr\w+)$", path)
        key = m.group(1) if m else ("sag" if path == "metrics.sag_mid_span_m" else None)
        if key in GOALS:
            out[key] = abs(o["se"] / o["mean"])
    return out


def other_share(out: Path) -> float:
    """'Other' over the loop time of every bed's LIGGGHTS runs, %."""
    other = loop = 0.0
    for p in sorted((out / "beds").glob("bed_*/summary.json")):
        t = json.loads(p.read_text())["dem"]["timing"]["total"]
        loop += t["loop_s"]
        other += t["seconds"]["other"] if "seconds" in t else t["share_pct"]["other"] * t["loop_s"] / 100
    return 100 * other / loop


def main(out: Path):
    base = (ROOT / "cases" / "auto_seed" / "case.toml").read_text()
    rows = []
    for label, text in (("two-way (auto)", base),
                        ("one-way", base.replace("[coupling]", '[coupling]\nmode = "one-way"'))):
        s, wall = run_variant(out / label.split()[0], text)
        if s is None:
            print(f"{label}: failed")
            continue
        rel = relative_errors(s)
        met = all(rel[k] <= g for k, g in GOALS.items() if k in rel)
        rows.append({"variant": label, "wall_time_s": round(wall, 1), "beds": s["beds"]["combined"],
                     "grown_by": s["beds"].get("grown_by"), "other_pct": round(other_share(out / label.split()[0]
                                                                                           / "results"), 1),
                     "goals_met": met, **{f"{k}_rel_se": round(v, 5) for k, v in rel.items()}})
        r = rows[-1]
        print(f"{label:16s} {wall:6.1f} s, {r['beds']} beds ({r['grown_by']}), LIGGGHTS 'Other' {r['other_pct']} %, "
              "combined SE: " + ", ".join(f"{k} {100 * v:.2f} %" for k, v in rel.items())
              + f" -> error goals {'met' if met else 'NOT met'}")
    if len(rows) == 2:
        print(f"\ntwo-way / one-way wall time on the same beds: {rows[0]['wall_time_s'] / rows[1]['wall_time_s']:.2f} "
              f"(goal <= 1.15); the honest two-way answer: {rows[0]['wall_time_s']:.0f} s (goal <= 60 s); "
              f"'Other' {rows[0]['other_pct']} % (goal <= 25 %)")
    write_rows(ROOT / "docs" / "honest_answer_cost.csv", rows)


if __name__ == "__main__":
    keep = len(sys.argv) > 1
    where = Path(sys.argv[1]) if keep else Path(tempfile.mkdtemp(prefix="honest_answer_"))
    try:
        main(where)
    finally:
        if not keep:
            shutil.rmtree(where, ignore_errors=True)
