"""Reader for the plain-text files of LIGGGHTS' ``dump ... local`` (numpy only).

Layout of one snapshot (a file may hold several, one after the other)::

    ITEM: TIMESTEP
    7500
    ITEM: NUMBER OF ENTRIES
    107
    ITEM: BOX BOUNDS ff ff ff
    xlo xhi / ylo yhi / zlo zhi
    ITEM: ENTRIES c_cwl[1] c_cwl[2] ...
    one row per entry (here: per particle-wall contact)

A snapshot with no entries has the header and no rows.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class LocalSnapshot:
    step: int
    columns: list  # column names as in the ENTRIES line
    data: np.ndarray  # (n_entries, n_columns)


def read_local_dump(path) -> list[LocalSnapshot]:
    """All snapshots of a LIGGGHTS/LAMMPS ``dump local`` text file."""
    with open(path, "r") as fh:
        lines = fh.read().splitlines()
    out: list[LocalSnapshot] = []
    i = 0
    while i < len(lines):
        if not lines[i].strip():
            i += 1
            continue
        if lines[i].strip() != "ITEM: TIMESTEP":
            raise ValueError(f"{path}:{i + 1}: expected 'ITEM: TIMESTEP', got {lines[i]!r}")
        try:
            step = int(lines[i + 1])
            if lines[i + 2].strip() != "ITEM: NUMBER OF ENTRIES":
                raise ValueError
            n = int(lines[i + 3])
            if not lines[i + 4].startswith("ITEM: BOX BOUNDS"):
                raise ValueError
            head = lines[i + 8]
        except (IndexError, ValueError):
            raise ValueError(f"{path}:{i + 1}: truncated or malformed dump local header") from None
        if not head.startswith("ITEM: ENTRIES"):
            raise ValueError(f"{path}:{i + 9}: expected 'ITEM: ENTRIES ...', got {head!r}")
        columns = head.split()[2:]
        rows = lines[i + 9:i + 9 + n]
        if len(rows) != n:
            raise ValueError(f"{path}: snapshot of step {step} announces {n} entries, holds {len(rows)}")
        data = np.array(" ".join(rows).split(), dtype=np.float64) if n else np.zeros(0)
        if data.size != n * len(columns):
            raise ValueError(f"{path}: snapshot of step {step}: {data.size} values for {n} rows "
                             f"of {len(columns)} columns")
        out.append(LocalSnapshot(step, columns, data.reshape(n, len(columns))))
        i += 9 + n
    return out
