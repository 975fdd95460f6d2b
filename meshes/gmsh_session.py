"""The two things every gmsh geometry here needs: a model session that cleans up after
itself, and the quadratic surface mesh read back as a ShellMesh."""
from __future__ import annotations

import signal
import threading
from contextlib import contextmanager

import numpy as np

from .shell_mesh import NODES_PER_CELL, CellBlock, ShellMesh

GMSH_TYPES = {9: "triangle6", 16: "quad8", 10: "quad9"}


# How many gmsh_model blocks are open in this process. gmsh < 4.9 (Debian 12 ships 4.8) has no
# isInitialized(), and no API call may stand in for it: called before initialize() (or after
# finalize()) an API function reports "not initialized" through Msg::Error, which reads the
# option General.AbortOnError from a context whose options are not set yet and calls exit(1)
# when that memory happens to hold 4 ("exit on error"): a silent exit 1 of the whole process,
# seen in about 1 coupler run in 30 on a busy machine (docs/running.md).
_open = 0


def _initialized_elsewhere(gmsh) -> bool:
    """gmsh initialised by someone else (a test's own session): gmsh >= 4.9 can tell; 4.8 cannot
    be asked safely, so there it counts as not initialised."""
    return bool(gmsh.isInitialized()) if hasattr(gmsh, "isInitialized") else False


def _sigint():
    """SIGINT's handler now (None outside the main thread, where it cannot be set)."""
    return signal.getsignal(signal.SIGINT) if threading.current_thread() is threading.main_thread() else None


def _restore_sigint(handler) -> None:
    if handler is not None:
        signal.signal(signal.SIGINT, handler)


def load_gmsh():
    """gmsh's Python module, imported with SIGINT left as it was: `import gmsh` (4.8) sets SIGINT
    to SIG_DFL, so a Ctrl-C would kill the process outright, without its clean-up or record."""
    before = _sigint()
    import gmsh

    _restore_sigint(before)
    return gmsh


@contextmanager
def gmsh_model(name: str):
    """A fresh, silent gmsh model; gmsh is finalised afterwards if this opened it. SIGINT keeps its
    handler: gmsh's initialize (4.11+) and finalize (every version) set it to what gmsh saw first."""
    global _open
    before = _sigint()
    gmsh = load_gmsh()
    started = _open > 0 or _initialized_elsewhere(gmsh)
    if not started:
        gmsh.initialize(["-noenv"])
        _restore_sigint(before)
    _open += 1
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add(name)
        yield gmsh
        gmsh.model.remove()
    finally:
        _open -= 1
        if not started:
            gmsh.finalize()
            _restore_sigint(before)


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
