"""The belt's FE surface mesh as plain numpy arrays, shared by every stage.

Node order inside a cell follows gmsh/meshio:
- ``triangle6``: corners v0, v1, v2 (counter-clockwise seen from the carrying side),
  then mid-edge nodes m01, m12, m20;
- ``quad8``: corners v0..v3 counter-clockwise, then m01, m12, m23, m30;
- ``quad9``: as ``quad8`` plus the centre node.
Element numbers are global: block 0's cells first, then block 1's, and so on.
Units: metres.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

NODES_PER_CELL = {"triangle6": 6, "quad8": 8, "quad9": 9}


@dataclass
class CellBlock:
    cell_type: str  # one of NODES_PER_CELL
    cells: np.ndarray  # (M, k) int64 node indices

    def __post_init__(self):
        self.cells = np.asarray(self.cells, dtype=np.int64)
        k = NODES_PER_CELL.get(self.cell_type)
        if k is None:
            raise ValueError(f"unknown cell type {self.cell_type!r}; allowed: {sorted(NODES_PER_CELL)}")
        if self.cells.ndim != 2 or self.cells.shape[1] != k:
            raise ValueError(f"{self.cell_type} cells must have shape (M, {k}), got {self.cells.shape}")


@dataclass
class ShellMesh:
    nodes: np.ndarray  # (N, 3) float64, m
    blocks: list[CellBlock] = field(default_factory=list)

    def __post_init__(self):
        self.nodes = np.asarray(self.nodes, dtype=np.float64)

    @property
    def n_cells(self) -> int:
        return sum(len(b.cells) for b in self.blocks)

    def block_offsets(self) -> list[int]:
        """Global number of the first element of every block."""
        out, n = [], 0
        for b in self.blocks:
            out.append(n)
            n += len(b.cells)
        return out

    def displaced(self, u: np.ndarray) -> "ShellMesh":
        """The same topology on nodes moved by ``u`` (N, 3)."""
        return ShellMesh(self.nodes + np.asarray(u, dtype=np.float64), self.blocks)
