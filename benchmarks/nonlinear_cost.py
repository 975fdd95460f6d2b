"""What the nonlinear belt costs: cases/three_idlers_quick run with belt.shell_model = 'linear' and
'nonlinear' (and, with --take-up, 'nonlinear_take_up') one after the other in one run of this script,
the bed library off (each run pours its own bed, the same seed); prints each run's wall time, its FE
and DEM seconds, the ratio to the linear run and the answers (sag, Fr2a, Fr1a).

    .venv/bin/python benchmarks/nonlinear_cost.py [--take-up]
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run(model: str, tmp: Path) -> dict:
    case = tmp / model
    case.mkdir()
    text = (ROOT / "cases" / "three_idlers_quick" / "case.toml").read_text() + "\n[output]\nvtk = false\nplots = false\n"
    (case / "case.toml").write_text(text.replace("[belt]\n", f'[belt]\nshell_model = "{model}"\n', 1))
    env = dict(os.environ, PYTHONPATH=str(ROOT), COUPLER_BED_CACHE="off")
    t0 = time.perf_counter()
    res = subprocess.run([sys.executable, "-m", "coupler", str(case), "--quiet"], env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if res.returncode != 0:
        raise SystemExit(f"{model}: exit {res.returncode}\n{res.stderr[-2000:]}")
    s = json.loads((case / "results" / "summary.json").read_text())
    return {"wall": wall, "fe": s["wall_time_s"]["fe"], "dem": s["wall_time_s"]["dem"], "iterations": s["iterations"],
            "sag_mm": 1e3 * s["metrics"]["sag_mid_span_m"], "Fr2a": s["bearing_loads_middle_station_N"]["Fr2a"],
            "Fr1a": s["bearing_loads_middle_station_N"]["Fr1a"]}


def main(argv) -> None:
    models = ["linear", "nonlinear"] + (["nonlinear_take_up"] if "--take-up" in argv else [])
    with tempfile.TemporaryDirectory() as tmp:
        rows = {m: run(m, Path(tmp)) for m in models}
    base = rows["linear"]["wall"]
    for m, r in rows.items():
        print(f"{m:18s} wall {r['wall']:6.1f} s ({r['wall'] / base:.2f} x linear)  FE {r['fe']:5.1f} s  "
              f"DEM {r['dem']:5.1f} s  iterations {r['iterations']}  sag {r['sag_mm']:.2f} mm  "
              f"Fr2a {r['Fr2a']:.1f} N  Fr1a {r['Fr1a']:.1f} N")


if __name__ == "__main__":
    main(sys.argv[1:])
