"""Engines by name: the only place the coupler learns which adapter implements which
interface. Adapters are imported lazily, so a case can be checked on a machine whose
FE engine is missing, and a new engine is one entry here.

    dem = make_dem("liggghts", workdir, scene, executable=..., ranks=..., progress=...)
    fe = make_structure("dolfinx_shell", mesh, section, supports, tension=..., ...)
"""
from __future__ import annotations

import importlib
import os

from .engine_error import EngineError

# name -> (module, class) implementing adapters.interfaces.DemEngine / Structure
DEM_ENGINES = {"liggghts": ("adapters.liggghts_adapter", "LiggghtsDEM")}
STRUCTURE_ENGINES = {"dolfinx_shell": ("adapters.dolfinx_shell", "ShellModel"),
                     "dolfinx_shell_nonlinear": ("adapters.shell_nonlinear", "NonlinearShellModel")}


def _load(table, name, what):
    if name not in table:
        raise EngineError(what, f"no {what} engine named '{name}'; known: {', '.join(table)}.")
    mod, cls = table[name]
    try:
        return getattr(importlib.import_module(mod), cls)
    except ImportError as exc:
        raise EngineError(what, f"the {what} engine '{name}' cannot be loaded ({exc}). Run ./setup.sh, "
                          "which installs the Debian packages it needs.") from None


def make_dem(name: str, workdir, scene, **options):
    return _load(DEM_ENGINES, name, "DEM")(workdir, scene, **options)


def make_structure(name: str, mesh, section, supports, **options):
    return _load(STRUCTURE_ENGINES, name, "structure")(mesh, section, supports, **options)


def load_libraries(structure: str = "dolfinx_shell") -> None:
    """Import a structure engine's libraries now. DOLFINx loads PETSc, which replaces the handlers of
    SIGPIPE, SIGHUP, SIGSEGV, SIGFPE, SIGBUS and SIGILL with its own (an MPI_Abort): a process that
    owns its signals sets them after this (coupler/run/stop_signals.py). A missing engine is said
    where the run needs it, not here."""
    try:
        _load(STRUCTURE_ENGINES, structure, "structure")
    except EngineError:
        pass


def dem_preflight(name: str, executable: str, ranks: int, where: str, launcher: str = "mpirun") -> None:
    """Raise EngineError when the DEM engine could not start (binary, mpirun missing)."""
    import shutil

    if name == "liggghts":
        from .liggghts_process import find_executable

        if find_executable(executable) is None:
            what = ("is a folder, not an executable file" if os.path.isdir(executable) else
                    "is not executable" if os.path.exists(executable) else "was not found")
            raise EngineError("LIGGGHTS", f"the binary '{executable}' ({where}) {what}. Install it "
                              "with 'apt-get install liggghts' (./setup.sh does), or set dem.executable to "
                              "the path of a LIGGGHTS 3.8 binary.")
        if ranks > 1 and shutil.which(launcher) is None:
            raise EngineError("LIGGGHTS", f"dem.ranks = {ranks} ({where}) needs {launcher} ("
                              + ("Debian package openmpi-bin" if launcher == "mpirun" else "a Slurm allocation")
                              + f"); install it, set dem.ranks = 1 or another dem.launcher.")


def versions(dem_name: str = "liggghts", executable: str = "liggghts") -> dict:
    """Engine versions for summary.json; None where an engine cannot be asked."""
    out = {}
    if dem_name == "liggghts":
        from .liggghts_process import liggghts_version

        out["liggghts"] = liggghts_version(executable)
    try:
        from .dolfinx_compat import VERSION_STRING

        out["dolfinx"] = VERSION_STRING
    except ImportError:
        out["dolfinx"] = None
    return out
