"""Flat rectangular plate meshed by gmsh with quadratic elements.

The plate lies in the plane z = 0, x along the span (0..length), y across (0..width).
``cell_type`` is ``triangle6`` or ``quad9`` (both readable by DOLFINx) or ``quad8``
(serendipity: transfer and STL only).
"""
from __future__ import annotations

import numpy as np

from .gmsh_session import gmsh_model, surface_mesh
from .shell_mesh import ShellMesh


def plate_mesh(length: float, width: float, size: float, cell_type: str = "triangle6",
               distort: float = 0.0, seed: int = 0) -> ShellMesh:
    """Structured-ish quadratic mesh of a ``length`` x ``width`` plate, element size ``size`` (m).

    ``distort`` (0..0.3) moves interior vertices randomly by that fraction of ``size``:
    used to test distorted elements.
    """
    nx = max(1, int(round(length / size)))
    ny = max(1, int(round(width / size)))
    with gmsh_model("plate") as gmsh:
        p = [gmsh.model.geo.addPoint(*xy, 0.0) for xy in ((0, 0), (length, 0), (length, width), (0, width))]
        lines = [gmsh.model.geo.addLine(p[i], p[(i + 1) % 4]) for i in range(4)]
        loop = gmsh.model.geo.addCurveLoop(lines)
        surf = gmsh.model.geo.addPlaneSurface([loop])
        for ln, n in zip(lines, (nx, ny, nx, ny)):
            gmsh.model.geo.mesh.setTransfiniteCurve(ln, n + 1)
        gmsh.model.geo.mesh.setTransfiniteSurface(surf)
        if cell_type in ("quad8", "quad9"):
            gmsh.model.geo.mesh.setRecombine(2, surf)
        gmsh.model.geo.synchronize()
        gmsh.option.setNumber("Mesh.ElementOrder", 2)
        gmsh.option.setNumber("Mesh.SecondOrderIncomplete", 1 if cell_type == "quad8" else 0)
        gmsh.model.mesh.generate(2)
        mesh = surface_mesh(gmsh, (cell_type,))
    if distort > 0.0:
        mesh = _distort(mesh, length, width, distort * size, seed)
    return mesh


def _distort(mesh: ShellMesh, length: float, width: float, amount: float, seed: int) -> ShellMesh:
    """Move interior corner nodes randomly; mid-side nodes follow to stay on straight edges."""
    rng = np.random.default_rng(seed)
    x = mesh.nodes.copy()
    corners = np.unique(np.concatenate([b.cells[:, : (3 if b.cell_type == "triangle6" else 4)].ravel()
                                        for b in mesh.blocks]))
    tol = 1e-9 * max(length, width)
    inner = corners[(x[corners, 0] > tol) & (x[corners, 0] < length - tol)
                    & (x[corners, 1] > tol) & (x[corners, 1] < width - tol)]
    x[inner, :2] += rng.uniform(-amount, amount, size=(len(inner), 2))
    for b in mesh.blocks:
        nc = 3 if b.cell_type == "triangle6" else 4
        c = b.cells
        for e in range(nc):
            a, bb = c[:, e], c[:, (e + 1) % nc]
            x[c[:, nc + e]] = 0.5 * (x[a] + x[bb])
        if b.cell_type == "quad9":
            x[c[:, 8]] = x[c[:, :4]].mean(axis=1)
    return ShellMesh(x, mesh.blocks)

