"""Wall time per phase (dem, fe, transfer, io), reported in summary.json."""
from __future__ import annotations

import time
from contextlib import contextmanager


class Timers:
    PHASES = ("dem", "fe", "transfer", "io")

    def __init__(self):
        self.t0 = time.perf_counter()
        self.seconds = {p: 0.0 for p in self.PHASES}

    @contextmanager
    def phase(self, name: str):
        t = time.perf_counter()
        try:
            yield
        finally:
            self.seconds[name] = self.seconds.get(name, 0.0) + time.perf_counter() - t

    def report(self) -> dict:
        total = time.perf_counter() - self.t0
        out = {k: round(v, 3) for k, v in self.seconds.items()}
        out["total"] = round(total, 3)
        out["other"] = round(total - sum(self.seconds.values()), 3)
        # Coupling overhead: what is neither a LIGGGHTS run nor an FE solve.
        out["overhead_fraction"] = round((total - self.seconds["dem"] - self.seconds["fe"]) / max(total, 1e-9), 4)
        return out
