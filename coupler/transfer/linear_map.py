"""A linear map from per-facet (or per-contact) forces to nodal forces, applied by bincount.

Every method ends up as: nodal[node[j]] += weight[j] * force[source[j]], the same scalar
weight for the x, y and z components. Building it costs the geometry work once per belt
shape; ``apply`` is then a few bincounts (the coupler calls it every averaging window).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class TransferOperator:
    node: np.ndarray  # (E,) int64 target node
    source: np.ndarray  # (E,) int64 facet (or contact) index
    weight: np.ndarray  # (E,) float64 share of that source's force
    n_nodes: int
    n_sources: int

    def apply(self, forces: np.ndarray) -> np.ndarray:
        f = np.asarray(forces, dtype=np.float64).reshape(-1, 3)
        if len(f) != self.n_sources:
            raise ValueError(f"expected {self.n_sources} force rows, got {len(f)}")
        out = np.empty((self.n_nodes, 3))
        for d in range(3):
            out[:, d] = np.bincount(self.node, self.weight * f[self.source, d], minlength=self.n_nodes)
        return out


def concat(parts, n_nodes: int, n_sources: int) -> TransferOperator:
    """Join (node, source, weight) triples collected block by block."""
    if not parts:
        z = np.zeros(0, dtype=np.int64)
        return TransferOperator(z, z, np.zeros(0), n_nodes, n_sources)
    node, source, weight = (np.concatenate(a) for a in zip(*parts))
    return TransferOperator(node.astype(np.int64, copy=False), source.astype(np.int64, copy=False), weight,
                            n_nodes, n_sources)


def block_selection(mesh, parent: np.ndarray):
    """Yield (block, first element number, indices into ``parent`` of that block's entries)."""
    for first, block in zip(mesh.block_offsets(), mesh.blocks):
        sel = np.flatnonzero((parent >= first) & (parent < first + len(block.cells)))
        if len(sel):
            yield block, first, sel


def check_parents(mesh, parent: np.ndarray) -> None:
    if len(parent) and (parent.min() < 0 or parent.max() >= mesh.n_cells):
        raise ValueError(f"parent element numbers must lie in 0..{mesh.n_cells - 1}, "
                         f"got {parent.min()}..{parent.max()}")
