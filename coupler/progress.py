"""Progress lines for long runs: phase, coupling step, simulated time, elapsed, ETA.

The coupler announces each phase with the amount of simulated work it stands for
(``begin(label, work)``); the DEM adapter reports the fraction of the running phase
done (``update(info)``). Throttled to one line every few seconds so batch logs stay
readable.
"""
from __future__ import annotations

import sys
import time


class Progress:
    def __init__(self, total_work: float, quiet: bool = False, every: float = 5.0, stream=None):
        self.total = max(total_work, 1e-12)
        self.done_before = 0.0  # work units finished in earlier phases
        self.t0 = time.perf_counter()
        self.quiet, self.every = quiet, every
        self.last = -1e9
        self.stream = stream or sys.stderr
        self.context = ""
        self.label, self.work = "", 0.0  # the running phase

    def say(self, text: str):
        if not self.quiet:
            print(f"[{self._clock(time.perf_counter() - self.t0)}] {text}", file=self.stream, flush=True)

    def begin(self, label: str, work: float):
        """A new phase standing for `work` units (s of simulated time); ends the previous one."""
        self.end()
        self.label, self.work = label, float(work)

    def end(self):
        self.done_before += self.work
        self.work = 0.0

    def add_work(self, work: float):
        """More work than planned (e.g. a shape update split into extra swaps)."""
        self.total += work

    def fraction(self, done_in_phase: float = 0.0) -> float:
        return min(1.0, (self.done_before + done_in_phase * self.work) / self.total)

    def update(self, info: dict):
        """`info` from the DEM adapter: phase, done (0..1 of the phase), sim_time, step, atoms."""
        now = time.perf_counter()
        if self.quiet or now - self.last < self.every:
            return
        self.last = now
        frac = self.fraction(info.get("done", 0.0))
        el = now - self.t0
        eta = el * (1 - frac) / frac if frac > 1e-3 else float("nan")
        self.say(f"{self.context}{self.label}: step {info.get('step', 0)}, "
                 f"t_sim = {info.get('sim_time', 0.0):.4f} s, {info.get('atoms', 0)} particles, "
                 f"{100 * frac:.0f} % done, ETA {self._clock(eta)}")

    @staticmethod
    def _clock(s: float) -> str:
        if s != s:
            return "--:--"
        s = int(s)
        return f"{s // 3600:d}:{s % 3600 // 60:02d}:{s % 60:02d}"


def percent(v) -> str:
    """A relative value for a progress line: '3.21 %', or '-' when there is none yet."""
    return "-" if v is None else f"{100 * v:.2f} %"
