"""Read (and write) gmsh ``.msh`` shell meshes through meshio: triangle6, quad8, quad9, mixed.

Only the quadratic surface cells are kept (lines, points and linear cells are boundary or
geometry entities); blocks keep the file's order, so global element numbers are the file's
quadratic surface cells concatenated block by block. Node indices are meshio's point rows;
unused points (e.g. geometry vertices) are kept so that indices stay those of the file.
"""
from __future__ import annotations

import numpy as np

from .shell_mesh import NODES_PER_CELL, CellBlock, ShellMesh


def read_gmsh(path) -> ShellMesh:
    import meshio

    m = meshio.read(str(path))
    pts = np.asarray(m.points, dtype=np.float64)
    if pts.shape[1] == 2:  # 2D files: the shell lies in z = 0
        pts = np.concatenate([pts, np.zeros((len(pts), 1))], axis=1)
    blocks = [CellBlock(c.type, np.asarray(c.data, dtype=np.int64))
              for c in m.cells if c.type in NODES_PER_CELL and len(c.data)]
    if not blocks:
        found = sorted({c.type for c in m.cells})
        raise ValueError(f"{path}: no triangle6/quad8/quad9 cells (found {found})")
    return ShellMesh(pts, blocks)


def write_gmsh(path, mesh: ShellMesh) -> None:
    """gmsh 2.2 ASCII file (readable by gmsh, meshio and DOLFINx's gmsh tools)."""
    import meshio

    cells = [(b.cell_type, b.cells) for b in mesh.blocks]
    meshio.write(str(path), meshio.Mesh(mesh.nodes, cells), file_format="gmsh22", binary=False)
