"""What the run's watcher (coupler/run/supervisor.py) costs a run: the same short command timed
watched (``python -m coupler CASE``, the default) and unwatched (the child alone, as the watcher
starts it), alternately, in one run of this script; prints the medians, their difference and
ratio. The command is a run that the case refuses at once (a key out of range), so what is timed
is everything but the engines: interpreter start, imports, DOLFINx/PETSc and gmsh loading,
the watcher's own start and its stderr pass-through.

    .venv/bin/python benchmarks/bench_watcher.py [REPEATS]
"""
from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _time(cmd, env) -> float:
    t0 = time.perf_counter()
    res = subprocess.run(cmd, env=env, capture_output=True, text=True)
    dt = time.perf_counter() - t0
    assert res.returncode == 2 and "belt.tension" in res.stderr, res.stderr[-2000:]
    return dt


def main(repeats: int = 10) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        case = Path(tmp) / "case"
        case.mkdir()
        text = (ROOT / "cases" / "three_idlers_quick" / "case.toml").read_text()
        bad = [ln for ln in text.splitlines() if ln.startswith("tension")]
        (case / "case.toml").write_text(text.replace(bad[0], "tension = -1.0"))
        cmd = [sys.executable, "-m", "coupler", str(case), "--out", str(Path(tmp) / "out"), "--quiet"]
        base = dict(os.environ, PYTHONPATH=str(ROOT))
        # unwatched: the child's own path, told it is watched by this process (its parent)
        alone = dict(base, COUPLER_SUPERVISED=str(os.getpid()))
        watched, unwatched = [], []
        _time(cmd, base)  # warm the file cache
        for _ in range(repeats):
            watched.append(_time(cmd, base))
            unwatched.append(_time(cmd, alone))
    w, u = statistics.median(watched), statistics.median(unwatched)
    print(f"watched   {w:.3f} s (median of {repeats}; min {min(watched):.3f} s)")
    print(f"unwatched {u:.3f} s (median of {repeats}; min {min(unwatched):.3f} s)")
    print(f"the watcher costs {w - u:+.3f} s a run (watched / unwatched = {w / u:.2f})")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 10)
