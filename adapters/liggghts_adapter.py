"""The DEM engine façade the coupler talks to: start a scene, advance, swap the belt,
average per-facet forces. Plain numpy out; LIGGGHTS stays behind this module.
"""
from __future__ import annotations

import glob
import re
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from coupler.errors import EngineError
from meshes.vtk_polydata import read_cell_fields

from . import liggghts_scripts as S
from .liggghts_process import LiggghtsProcess

_IMPORT = re.compile(r"mesh (\S+) containing (\d+) triangle")


@dataclass
class FacetForces:
    """Time-averaged force of the particles on every belt facet (N), by LIGGGHTS triangle id."""
    mean: np.ndarray  # (F, 3)
    std_total: np.ndarray  # (3,) standard deviation of the total force over the samples
    totals: np.ndarray  # (n_samples, 3) total force per sample
    n_samples: int
    window: float  # s


class LiggghtsDEM:
    def __init__(self, workdir, scene: S.DemScene, executable="liggghts", ranks=1,
                 progress: Callable[[dict], None] | None = None):
        self.workdir = Path(workdir)
        self.scene = scene
        self.progress = progress
        self.step = 0
        self.atoms = 0
        self.imported: dict[str, int] = {}
        self._run_info = None
        self.wall_time = 0.0
        self.parse_time = 0.0  # s spent reading force dumps (I/O, not DEM)
        self.proc = LiggghtsProcess(self.workdir, executable, ranks, on_line=self._on_line)

    # -- output parsing ----------------------------------------------------------------
    def _on_line(self, line: str):
        m = _IMPORT.search(line)
        if m:
            self.imported[m.group(1)] = int(m.group(2))
            return
        parts = line.split()
        if len(parts) >= 2 and parts[0].isdigit() and parts[1].isdigit():
            self.step, self.atoms = int(parts[0]), int(parts[1])
            if self.progress and self._run_info:
                label, start, n = self._run_info
                self.progress({"phase": label, "done": (self.step - start) / max(n, 1),
                               "sim_time": self.step * self.scene.timestep, "step": self.step,
                               "atoms": self.atoms})

    def _block(self, name, commands, label=None, steps=0):
        self._run_info = (label or name, self.step, steps)
        t0 = time.perf_counter()
        self.proc.run_block(name, commands)
        self.wall_time += time.perf_counter() - t0
        self._run_info = None

    def _steps(self, seconds: float) -> int:
        return max(1, int(round(seconds / self.scene.timestep)))

    # -- the verbs the coupler uses ------------------------------------------------------
    def start(self, belt_stl: str, n_facets: int, surface_vel=None):
        """Set up the box, materials, walls and the belt; pour the particles (no run yet)."""
        lines = S.header(self.scene) + S.belt_mesh(belt_stl, surface_vel)
        if self.scene.fill_region is not None:
            lines += S.pour(self.scene)
        lines += list(self.scene.extra_commands)
        self._block("setup", lines)
        self._check_import(belt_stl, n_facets)

    def advance(self, seconds: float, label: str):
        n = self._steps(seconds)
        self._block(label.replace(" ", "_"), S.run(n, max(1, n // 20)), label, n)

    def swap(self, belt_stl: str, n_facets: int, surface_vel=None, relax: float = 0.0, label="swap"):
        lines = S.swap_belt(belt_stl, surface_vel)
        n = self._steps(relax) if relax > 0 else 0
        if n:
            lines += S.run(n, max(1, n // 5))
        self.imported.pop("belt", None)
        self._block(label.replace(" ", "_"), lines, label, n)
        self._check_import(belt_stl, n_facets)

    def average_forces(self, seconds: float, interval: float, n_facets: int, label="average") -> FacetForces:
        """Mean per-facet force over a window. The set-up step of a run reports a spurious
        force (twice the load, see the reference notes), so its sample is discarded."""
        every = max(1, int(round(interval / self.scene.timestep)))
        n = max(every, every * int(round(seconds / (every * self.scene.timestep))))
        tag = f"{self.proc.n_blocks + 1:03d}"
        folder = self.workdir / "forces"
        folder.mkdir(exist_ok=True)
        pattern = f"forces/w{tag}_*.vtk"
        start = self.step
        self._block(label.replace(" ", "_"), S.sample(pattern, every, n), label, n)
        files = sorted(glob.glob(str(self.workdir / pattern)),
                       key=lambda p: int(re.search(r"_(\d+)\.vtk$", p).group(1)))
        files = [f for f in files if int(re.search(r"_(\d+)\.vtk$", f).group(1)) > start]
        if not files:
            raise EngineError("LIGGGHTS", f"no force samples were written to {folder}.")
        t0 = time.perf_counter()
        acc = np.zeros((n_facets, 3))
        totals = []
        for f in files:
            d = read_cell_fields(f)
            ids = d["meshid"][:, 0].astype(np.int64)
            if len(ids) != n_facets or ids.max() >= n_facets:
                raise EngineError("LIGGGHTS", f"{f} holds {len(ids)} facets, the belt STL has {n_facets}: "
                                  "LIGGGHTS altered the mesh.")
            frc = np.zeros((n_facets, 3))
            frc[ids] = d["f"]
            acc += frc
            totals.append(frc.sum(axis=0))
        totals = np.array(totals)
        self.parse_time += time.perf_counter() - t0
        return FacetForces(acc / len(files), totals.std(axis=0), totals, len(files), n * self.scene.timestep)

    def _check_import(self, stl, n_facets):
        got = self.imported.get("belt")
        if got is not None and got != n_facets:
            raise EngineError("LIGGGHTS", f"imported {got} of the {n_facets} facets of {stl}: it dropped "
                              "degenerate or duplicate facets, which would shift every later facet id.")

    def close(self):
        self.proc.close()
