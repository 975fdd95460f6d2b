"""Reader for the legacy-VTK POLYDATA files that LIGGGHTS' `dump mesh/vtk` writes.

meshio cannot read POLYDATA; this reads exactly the layout LIGGGHTS 3.8 writes
(ASCII, 3 unshared points per triangle, CELL_DATA FIELD arrays such as `meshid`,
`area`, `f`) and nothing more.
"""
from __future__ import annotations

import numpy as np


def read_cell_fields(path) -> dict[str, np.ndarray]:
    """Return the CELL_DATA field arrays of a LIGGGHTS mesh dump, shaped (n_cells, n_comp)."""
    with open(path, "r") as fh:
        text = fh.read()
    pos = text.find("CELL_DATA")
    if pos < 0:
        raise ValueError(f"{path}: no CELL_DATA section (not a LIGGGHTS mesh/vtk dump?)")
    tokens = text[pos:].split()
    n_cells = int(tokens[1])
    out: dict[str, np.ndarray] = {}
    i = 2
    while i < len(tokens):
        if tokens[i] == "FIELD":
            i += 3  # FIELD FieldData n_arrays
            continue
        if tokens[i] in ("SCALARS", "VECTORS", "POINT_DATA", "LOOKUP_TABLE"):
            raise ValueError(f"{path}: unexpected {tokens[i]} section")
        name, ncomp, ntup = tokens[i], int(tokens[i + 1]), int(tokens[i + 2])
        i += 4  # name ncomp ntuples type
        n = ncomp * ntup
        out[name] = np.array(tokens[i:i + n], dtype=np.float64).reshape(ntup, ncomp)
        i += n
    for name, arr in out.items():
        if len(arr) != n_cells:
            raise ValueError(f"{path}: field {name} has {len(arr)} rows, CELL_DATA says {n_cells}")
    return out
