"""Independent beds side by side with one DEM rank each, against the same beds one after the
other with every core as DEM ranks: which gives N beds sooner on this machine? One run, both
variants on the same beds (same seeds), one after the other.

    .venv/bin/python benchmarks/beds_vs_ranks.py [CASE_DIR] [OUT_DIR]   (default cases/three_idlers_quick)

Variant "side by side": the case with dem.beds = N (N = the cores), as coupler/run/beds.py runs it
(one rank each when the cores do not hold N x dem.ranks). Variant "in turn": N single-bed runs
with dem.ranks = the cores, each with the seed that bed k of the first variant used. Printed: wall
time of each variant, the ratio, and each bed's Fr2a and sag (equal seeds, equal beds: the
answers differ only by how the particles were split over ranks).
"""
import json
import re
import shutil
import sys
import tempfile
import time
from pathlib import Path

from case_runs import ROOT, run_variant, write_rows

sys.path.insert(0, str(ROOT))
from coupler.run.beds import available_cores  # noqa: E402


def with_dem(text: str, **keys) -> str:
    """case.toml text with keys set in its [dem] section (added after the header)."""
    for k, v in keys.items():
        text, n = re.subn(rf"(?m)^{k} = .*$", f"{k} = {v}", text, count=1)
        if not n:
            text = text.replace("[dem]\n", f"[dem]\n{k} = {v}\n", 1)
    return text


def dem_ranks(text: str, ranks: int) -> str:
    """A bed's case.toml with dem.ranks = ``ranks`` (the [dem] section's line only: [fe] has its own)."""
    head, dem = text.split("\n[dem]\n", 1)
    body, rest = (dem.split("\n[", 1) + [""])[:2]
    body = re.sub(r"(?m)^ranks = \d+$", f"ranks = {ranks}", body)
    return f"{head}\n[dem]\n{body}" + (f"\n[{rest}" if rest else "")


def answer(s: dict) -> tuple:
    return s["bearing_loads_middle_station_N"]["Fr2a"], s["metrics"]["sag_mid_span_m"]


def main(case: Path, out: Path):
    cores = available_cores()
    base = (case / "case.toml").read_text()
    rows = []
    s, wall = run_variant(out / "side", with_dem(base, beds=cores, ranks=1))
    if s is None:
        print("side by side: failed")
        return
    beds = sorted((out / "side" / "results" / "beds").glob("bed_*/summary.json"))
    texts = sorted((out / "side" / "results" / "beds" / "cases").glob("bed_*/case.toml"))
    rows.append({"variant": f"side by side ({cores} beds x 1 rank)", "wall_time_s": round(wall, 1),
                 "beds": [answer(json.loads(p.read_text())) for p in beds]})
    t0 = time.perf_counter()
    turn = []
    for k, t in enumerate(texts):
        bed = dem_ranks(t.read_text(), cores)  # the bed's own seed kept
        s_k, _ = run_variant(out / f"turn_{k}", bed)
        if s_k is None:
            print(f"in turn, bed {k}: failed")
            return
        turn.append(answer(s_k))
    rows.append({"variant": f"in turn ({cores} ranks each)", "wall_time_s": round(time.perf_counter() - t0, 1),
                 "beds": turn})
    for r in rows:
        print(f"{r['variant']:32s} {r['wall_time_s']:7.1f} s   " +
              "  ".join(f"Fr2a {f:.1f} N, sag {1e3 * w:.2f} mm" for f, w in r["beds"]))
    print(f"in turn / side by side: {rows[1]['wall_time_s'] / rows[0]['wall_time_s']:.2f}")
    write_rows(ROOT / "docs" / "beds_vs_ranks.csv",
               [{"variant": r["variant"], "wall_time_s": r["wall_time_s"], "cores": cores,
                 **{f"bed{k}_Fr2a_N": round(f, 2) for k, (f, _) in enumerate(r["beds"])},
                 **{f"bed{k}_sag_mm": round(1e3 * w, 3) for k, (_, w) in enumerate(r["beds"])}} for r in rows])


if __name__ == "__main__":
    case = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "cases" / "three_idlers_quick"
    out = Path(sys.argv[2]) if len(sys.argv) > 2 else Path(tempfile.mkdtemp(prefix="beds_vs_ranks_"))
    try:
        main(case.resolve(), out)
    finally:
        if len(sys.argv) <= 2:
            shutil.rmtree(out, ignore_errors=True)
