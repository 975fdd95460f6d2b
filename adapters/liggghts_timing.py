"""LIGGGHTS' own time breakdown of every `run`, read from its output.

After each `run` LIGGGHTS 3.8 prints (src/finish.cpp; the seconds are averages over the
ranks, the percentages shares of the loop time, both with 6 significant digits):

    Loop time of 3.78239 on 1 procs for 2500 steps with 4311 atoms, finish time ...

    Pair  time (%) = 1.62288 (42.9062)
    Neigh time (%) = 0.422793 (11.178)
    Comm  time (%) = 0.0157547 (0.416528)
    Outpt time (%) = 0.00130189 (0.0344197)
    Other time (%) = 1.71966 (45.4649)

"Bond", "Kspce" (molecular, long-range) and "Modfy" (with `modify_timing on`) lines appear
only when those parts exist; "Other" is the loop minus every part printed (fixes: the mesh
wall's contacts and stress, integration, computes), so the parts add up to the loop.
Each block is kept with the label of the coupler's verb that ran it (settle, belt start,
average, relax, swap, ...) and the steps before and after it.
"""
from __future__ import annotations

import re

from .interfaces import DemRunTiming

_LOOP = re.compile(r"^Loop time of (\S+) on (\d+) procs(?: \(\d+ MPI x \d+ OpenMP\))? for (\d+) steps "
                   r"with (\d+) atoms")
_PART = re.compile(r"^(\w+)\s+time \(%\) = (\S+) \((\S+)\)\s*$")
# LIGGGHTS' abbreviations -> the names in summary.json
PARTS = {"Pair": "pair", "Bond": "bond", "Kspce": "kspace", "Neigh": "neigh", "Comm": "comm",
         "Outpt": "output", "Modfy": "modify", "Modify": "modify", "Other": "other"}


class TimingReader:
    """Fed every output line with the label of the block that printed it; ``runs`` holds a
    :class:`DemRunTiming` per finished `run`. "Other" is the last line LIGGGHTS prints for a
    run: the record is complete there."""

    def __init__(self):
        self.runs: list[DemRunTiming] = []
        self._open: DemRunTiming | None = None

    def feed(self, line: str, label: str, step_before: int = 0) -> None:
        m = _LOOP.match(line)
        if m:
            steps = int(m.group(3))
            self._open = DemRunTiming(label, float(m.group(1)), int(m.group(2)), steps, int(m.group(4)),
                                      step_before, step_before + steps, {})
            return
        if self._open is None:
            return
        m = _PART.match(line)
        if m and m.group(1) in PARTS:
            try:
                self._open.seconds[PARTS[m.group(1)]] = float(m.group(2))
            except ValueError:  # a garbled line: this run's breakdown is incomplete, drop it
                self._open = None
                return
            if m.group(1) == "Other":
                self.runs.append(self._open)
                self._open = None


def read_log(text: str, label: str = "") -> list[DemRunTiming]:
    """Every run's breakdown in a LIGGGHTS log (all with ``label``; steps counted from 0)."""
    reader, step = TimingReader(), 0
    for line in text.splitlines():
        reader.feed(line, label, step)
        if reader.runs and reader.runs[-1].step_after > step:
            step = reader.runs[-1].step_after
    return reader.runs
