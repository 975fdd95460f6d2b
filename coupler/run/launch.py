"""One run as its own process: ``python -m coupler RUN_DIR --resume|--fresh``, the command a
user would type, with its output in RUN_DIR/run.log; and the state its folder is in (done,
pending, resume, stale, busy), which decides whether it runs and how.

The same launcher serves the local pool (local.py) — a study's runs (coupler/study/) and the
independent beds of one run (beds.py) — and a Slurm array task, so CI running array tasks by
hand exercises what the cluster runs. A run is its own process (not a call in this one):
DOLFINx's MPI singleton, the JIT cache and the signal handlers are per process, and a crash
of one run cannot take the others with it.
"""
from __future__ import annotations

import ctypes
import json
import re
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Protocol

from .checkpoint import Checkpoints
from .run_folder import is_locked, record_dead_run

LOG = "run.log"
_DONE = re.compile(rb"(\d+) % done")
DONE, PENDING, RESUME, STALE, BUSY = "done", "pending", "resume", "stale", "busy"


class Job(Protocol):
    """What the launcher and the pool ask of a run: a study's (coupler/study/runs.py) or a bed (beds.py)."""
    name: str
    dir: Path  # its case folder (case.toml, run.log)
    results: Path  # its run folder
    text: str  # its case.toml
    ranks: int  # its DEM ranks
    estimate_s: float  # its weight in the pool's progress lines


def command(run: Job, how: str) -> list[str]:
    # --fresh: a run that is not resumed starts again, whatever an earlier attempt left
    return [sys.executable, "-m", "coupler", str(run.dir), "--out", str(run.results),
            "--resume" if how == RESUME else "--fresh"]


def _die_with_parent():
    """In the child before exec: SIGTERM when the study process dies outright (kill -9), so
    no run goes on unwatched (prctl PR_SET_PDEATHSIG = 1)."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)
    except (OSError, AttributeError):
        pass


class Launched:
    """A running run: poll it, ask how far it is, stop it."""

    def __init__(self, run: Job, how: str):
        self.run, self.how = run, how
        self.log = run.dir / LOG
        self.t0 = time.monotonic()
        with open(self.log, "ab") as fh:
            fh.write(f"\n# {time.strftime('%Y-%m-%dT%H:%M:%S')} coupler study: {' '.join(command(run, how))}\n"
                     .encode())
            # A session of its own: Ctrl-C in the terminal reaches the study, which stops each
            # run once (SIGTERM), instead of every run getting SIGINT and SIGTERM at once.
            self.proc = subprocess.Popen(command(run, how), stdout=fh, stderr=subprocess.STDOUT,
                                         stdin=subprocess.DEVNULL, start_new_session=True,
                                         preexec_fn=_die_with_parent)

    def poll(self) -> int | None:
        return self.proc.poll()

    def elapsed(self) -> float:
        return time.monotonic() - self.t0

    def fraction(self) -> float:
        """How far the run is, from its last progress line ('NN % done'); 0 before the first."""
        try:
            with open(self.log, "rb") as fh:
                fh.seek(0, 2)
                fh.seek(max(0, fh.tell() - 4096))
                hits = _DONE.findall(fh.read())
        except OSError:
            return 0.0
        return int(hits[-1]) / 100.0 if hits else 0.0

    def stop(self, timeout: float = 120.0) -> int | None:
        """SIGTERM (the run records 'interrupted' and keeps its checkpoint), then wait."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        try:
            return self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            return self.proc.wait()


def outcome(run: Job) -> str:
    """One line: how the run ended and its headline numbers, from its summary.json."""
    s = summary(run)
    status = s.get("status", "no summary")
    if status != "done":
        err = (s.get("error") or "").strip().splitlines()
        return f"{status}" + (f": {err[-1] if status == 'crashed' else err[0]}" if err else "") + \
            f" (log {run.dir / LOG})"
    bits = [f"{s.get('wall_time_s', {}).get('total', float('nan')):.0f} s"]
    from ..scenes import registry  # the scene's own headline numbers (Scene.study_outputs)

    scene = registry().get(s.get("kind"))
    for o in (scene.study_outputs(s) if scene is not None and scene.study_outputs else []):
        if o.headline and o.value is not None:
            unit, d = o.shown_unit, 2 if o.decimals is None else o.decimals
            bits.append(f"{o.name} {o.value * o.scale:.{d}f}" + (f" ± {o.se * o.scale:.{d}f}" if o.se else "")
                        + ("" if unit == "-" else f" {unit}"))
    return "done: " + ", ".join(bits)


def log_tail(path: Path, lines: int = 5) -> str:
    try:
        return "\n".join(path.read_text(errors="replace").splitlines()[-lines:])
    except OSError:
        return ""


def summary(run: Job) -> dict:
    try:
        return json.loads((run.results / "summary.json").read_text())
    except (OSError, ValueError):
        return {}


def state(run: Job) -> str:
    """done: finished for this very case; busy: another process holds its folder; resume:
    stopped with a checkpoint of this case; stale: finished, but for an older case text;
    pending: anything else (never run, failed, interrupted, crashed) - it runs from the start."""
    if _locked(run.results):
        return BUSY
    said = record_dead_run(run.results)  # 'running' with nobody holding the folder: it died unrecorded
    if said:
        print(f"{run.name}: {said}", file=sys.stderr)
    s = summary(run)
    if not s:
        return PENDING
    try:
        same = (run.results / "case.toml").read_text(encoding="utf-8") == run.text
    except OSError:
        same = False
    if s.get("status") == "done":
        return DONE if same else STALE
    if same and Checkpoints(run.results, run.dir / "case.toml").resumable() is not None:
        return RESUME
    return PENDING


def _locked(results: Path) -> bool:
    return is_locked(results)
