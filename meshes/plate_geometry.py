"""Flat rectangular plate meshed by gmsh with quadratic elements.

The plate lies in the plane z = 0, x along the span (0..length), y across (0..width).
``cell_type`` is ``triangle6`` or ``quad9`` (both readable by DOLFINx) or ``quad8``
(serendipity: transfer and STL only).
"""
from __future__ import annotations

import numpy as np

from .shell_mesh import CellBlock, ShellMesh

_GMSH_TYPES = {9: "triangle6", 16: "quad8", 10: "quad9"}


def plate_mesh(length: float, width: float, size: float, cell_type: str = "triangle6",
               distort: float = 0.0, seed: int = 0) -> ShellMesh:
    """Structured-ish quadratic mesh of a ``length`` x ``width`` plate, element size ``size`` (m).

    ``distort`` (0..0.3) moves interior vertices randomly by that fraction of ``size``:
    used to test distorted elements.
    """
    import gmsh

    nx = max(1, int(round(length / size)))
    ny = max(1, int(round(width / size)))
    started = _gmsh_initialized(gmsh)
    if not started:
        gmsh.initialize(["-noenv"] if _supports_noenv() else [])
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("plate")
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
        tags, coords, _ = gmsh.model.mesh.getNodes()
        nodes = coords.reshape(-1, 3)
        index = np.zeros(int(tags.max()) + 1, dtype=np.int64)
        index[tags.astype(np.int64)] = np.arange(len(tags))
        etypes, _, enodes = gmsh.model.mesh.getElements(2)
        blocks = []
        for et, en in zip(etypes, enodes):
            name = _GMSH_TYPES.get(int(et))
            if name is None:
                raise RuntimeError(f"gmsh produced element type {et}, expected {cell_type}")
            k = {"triangle6": 6, "quad8": 8, "quad9": 9}[name]
            blocks.append(CellBlock(name, index[en.astype(np.int64)].reshape(-1, k)))
        gmsh.model.remove()
    finally:
        if not started:
            gmsh.finalize()
    mesh = ShellMesh(nodes, blocks)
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


def _supports_noenv() -> bool:
    return True


def _gmsh_initialized(gmsh) -> bool:
    # gmsh < 4.9 (Debian 12 ships 4.8) has no isInitialized(); there model.list()
    # is empty until initialize() creates the default model, and raises after finalize().
    if hasattr(gmsh, "isInitialized"):
        return bool(gmsh.isInitialized())
    try:
        return len(gmsh.model.list()) > 0
    except Exception:
        return False
