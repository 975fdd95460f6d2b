"""The two things every gmsh geometry here needs: a model session that cleans up after
itself, and the quadratic surface mesh read back as a ShellMesh."""
from __future__ import annotations

from contextlib import contextmanager

import numpy as np

from .shell_mesh import NODES_PER_CELL, CellBlock, ShellMesh

GMSH_TYPES = {9: "triangle6", 16: "quad8", 10: "quad9"}


def _initialized(gmsh) -> bool:
    # gmsh < 4.9 (Debian 12 ships 4.8) has no isInitialized(); there model.list()
    # raises until initialize() has run.
    if hasattr(gmsh, "isInitialized"):
        return bool(gmsh.isInitialized())
    try:
        return len(gmsh.model.list()) > 0
    except Exception:
        return False


@contextmanager
def gmsh_model(name: str):
    """A fresh, silent gmsh model; gmsh is finalised afterwards if this opened it."""
    import gmsh

    started = _initialized(gmsh)
    if not started:
        gmsh.initialize(["-noenv"])
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add(name)
        yield gmsh
        gmsh.model.remove()
    finally:
        if not started:
            gmsh.finalize()


def surface_mesh(gmsh, expected: tuple[str, ...], drop_unused: bool = False) -> ShellMesh:
    """The generated 2D mesh as a ShellMesh (gmsh node order); raises on other cell types.
    `drop_unused` removes nodes no 2D cell uses (gmsh keeps geometry points of all dims)."""
    tags, coords, _ = gmsh.model.mesh.getNodes()
    nodes = coords.reshape(-1, 3)
    index = np.zeros(int(tags.max()) + 1, dtype=np.int64)
    index[tags.astype(np.int64)] = np.arange(len(tags))
    blocks = []
    for et, en in zip(*gmsh.model.mesh.getElements(2)[::2]):
        name = GMSH_TYPES.get(int(et))
        if name not in expected:
            raise RuntimeError(f"gmsh produced element type {et}, expected {', '.join(expected)}")
        blocks.append(CellBlock(name, index[en.astype(np.int64)].reshape(-1, NODES_PER_CELL[name])))
    if drop_unused:
        used = np.unique(np.concatenate([b.cells.ravel() for b in blocks]))
        renum = -np.ones(len(nodes), dtype=np.int64)
        renum[used] = np.arange(len(used))
        nodes = nodes[used]
        blocks = [CellBlock(b.cell_type, renum[b.cells]) for b in blocks]
    return ShellMesh(nodes, blocks)
