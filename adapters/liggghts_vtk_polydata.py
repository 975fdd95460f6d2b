"""Reader for the legacy-VTK POLYDATA files that LIGGGHTS' `dump mesh/vtk` writes.

meshio cannot read POLYDATA; this reads exactly the layout LIGGGHTS 3.8 writes
(3 unshared points per triangle, CELL_DATA FIELD arrays such as `meshid`, `area`, `f`),
in ASCII or in binary (`dump_modify ... binary yes`: each section's header line, then its
values big-endian, then a newline; VTK 5.1's OFFSETS/CONNECTIVITY polygons), and nothing more.
"""
from __future__ import annotations

import numpy as np


# legacy VTK's type names -> big-endian numpy types
_BINARY_TYPES = {"float": ">f4", "double": ">f8", "int": ">i4", "vtktypeint64": ">i8", "long": ">i8"}


def _binary_cell_fields(data: bytes, path) -> tuple[dict[str, np.ndarray], int]:
    pos = 0

    def line() -> list[str]:
        nonlocal pos
        end = data.index(b"\n", pos)
        words = data[pos:end].decode("ascii").split()
        pos = end + 1
        return words

    def values(n: int, vtk_type: str) -> np.ndarray:
        nonlocal pos
        dt = np.dtype(_BINARY_TYPES[vtk_type])
        values = np.frombuffer(data, dtype=dt, count=n, offset=pos)
        pos += n * dt.itemsize
        if data[pos:pos + 1] == b"\n":
            pos += 1
        return values

    for _ in range(4):  # version, title, BINARY, DATASET POLYDATA
        line()
    out: dict[str, np.ndarray] = {}
    n_cells = None
    while pos < len(data):
        words = line()
        if not words:
            continue
        key = words[0]
        if key == "POINTS":
            values(3 * int(words[1]), words[2])
        elif key == "POLYGONS":
            for n in (int(words[1]), int(words[2])):  # OFFSETS, CONNECTIVITY
                values(n, line()[1])
        elif key == "CELL_DATA":
            n_cells = int(words[1])
        elif key == "FIELD":
            for _ in range(int(words[2])):
                name, ncomp, ntup, vtk_type = line()[:4]
                a = values(int(ncomp) * int(ntup), vtk_type)
                out[name] = a.astype(np.float64).reshape(int(ntup), int(ncomp))
        else:
            raise ValueError(f"{path}: unexpected {key} section")
    if n_cells is None:
        raise ValueError(f"{path}: no CELL_DATA section (not a LIGGGHTS mesh/vtk dump?)")
    return out, n_cells


def read_cell_fields(path) -> dict[str, np.ndarray]:
    """Return the CELL_DATA field arrays of a LIGGGHTS mesh dump, shaped (n_cells, n_comp)."""
    with open(path, "rb") as fh:
        data = fh.read()
    if data[:256].split(b"\n")[2:3] == [b"BINARY"]:  # the third header line
        out, n_cells = _binary_cell_fields(data, path)
    else:
        out, n_cells = _ascii_cell_fields(data.decode("ascii"), path)
    for name, arr in out.items():
        if len(arr) != n_cells:
            raise ValueError(f"{path}: field {name} has {len(arr)} rows, CELL_DATA says {n_cells}")
    return out


def _ascii_cell_fields(text: str, path) -> tuple[dict[str, np.ndarray], int]:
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
    return out, n_cells
