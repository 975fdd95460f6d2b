"""LIGGGHTS 3.8 as a :class:`adapters.interfaces.DemEngine`: start a scene, advance, set
the belt wall from facets, average per-facet forces. Plain numpy and the neutral
dataclasses out; LIGGGHTS words, STL files and dump formats stay behind this module.
"""
from __future__ import annotations

import glob
import re
import time
from pathlib import Path
from typing import Callable

import numpy as np

from meshes.stl import write_facet_map, write_stl

from . import liggghts_scripts as S
from .engine_error import EngineError
from .interfaces import ContactSamples, DemCheckpoint, FacetForces, Particles
from .liggghts_dump_local import read_local_dump
from .liggghts_process import LiggghtsProcess
from .liggghts_timing import TimingReader
from .liggghts_vtk_polydata import read_cell_fields

_IMPORT = re.compile(r"mesh (\S+) containing (\d+) triangle")
_INSERTED = re.compile(r"^INFO: Particle insertion \S+: inserted (\d+) particle")
_MESH_WALL = re.compile(r"^\s*fix\s+\S+\s+\S+\s+wall/gran\b.*\smesh\s")


def facet_image_shift(points, centroids, box, periodic) -> np.ndarray:
    """(C, 3) whole periods to add to each contact point so it lies on its own facet.

    Across a periodic boundary LIGGGHTS meets a periodic image of a facet but reports the
    contact point at the image (next to the particle) with the original facet's id: the
    point then lies up to one period away from that facet. Along every periodic axis the
    image nearest the facet's centroid is the facet's own, while facets are smaller than
    half the period."""
    shift = np.zeros_like(np.asarray(points, dtype=float))
    for ax, per in enumerate(periodic):
        if per:
            period = float(box[ax][1] - box[ax][0])
            shift[:, ax] = -period * np.round((points[:, ax] - centroids[:, ax]) / period)
    return shift


def _damaged(kind: str, path, exc) -> EngineError:
    return EngineError("LIGGGHTS", f"the {kind} dump {path} is damaged or truncated ({exc!r}); a full disk or a "
                       "killed run leaves such files. Free space and rerun the case.")


class LiggghtsDEM:
    def __init__(self, workdir, scene: S.DemScene, executable="liggghts", ranks=1,
                 progress: Callable[[dict], None] | None = None, silence_timeout: float | None = None,
                 launcher: str = "mpirun", launcher_args: tuple = ()):
        self.workdir = Path(workdir)
        self.n_facets = 0  # facets of the current belt wall
        self._centroids = np.zeros((0, 3))  # their centroids (periodic images of contacts)
        self.n_walls = 0  # belt STLs written so far
        self.scene = scene
        self.progress = progress
        self.step = 0
        self.atoms = 0
        self.imported: dict[str, int] = {}
        self.inserted = 0  # particles inserted so far (from LIGGGHTS' insertion report)
        self._run_info = None
        self.wall_time = 0.0
        self._timing = TimingReader()  # LIGGGHTS' time breakdown of every run, labelled
        # compute wall/gran/local attaches to the last-defined mesh wall fix: the belt's only
        # while no mesh wall of scene.native_commands (dem.extra_commands) comes after it (true again after a swap).
        self._belt_wall_last = True
        self.parse_time = 0.0  # s spent reading force dumps (I/O, not DEM)
        self._ke = None  # (time, kinetic energy) thermo samples while a window runs
        self._temporary_walls = bool(scene.temporary_walls)  # still standing
        self._passes_left = max(0, scene.fill_passes - 1) if scene.fill_region is not None else 0  # further pours
        self._more = 0  # top-ups of a bed on the belt (pour_more), each with fixes of its own
        self.proc = LiggghtsProcess(self.workdir, executable, ranks, on_line=self._on_line,
                                    launcher=launcher, launcher_args=tuple(launcher_args),
                                    **({} if silence_timeout is None else {"silence_timeout": silence_timeout}))

    # -- output parsing ----------------------------------------------------------------
    @property
    def timing(self):
        """:class:`adapters.interfaces.DemRunTiming` of every run so far."""
        return self._timing.runs

    def _on_line(self, line: str):
        if self._run_info:
            self._timing.feed(line, self._run_info[0], self._run_info[1])
        m = _IMPORT.search(line)
        if m:
            self.imported[m.group(1)] = int(m.group(2))
            return
        m = _INSERTED.search(line)
        if m:
            self.inserted += int(m.group(1))
            return
        parts = line.split()
        if len(parts) >= 2 and parts[0].isdigit() and parts[1].isdigit():
            self.step, self.atoms = int(parts[0]), int(parts[1])
            if self._ke is not None and len(parts) >= 3:  # thermo_style: step atoms ke c_rke
                try:
                    self._ke.append((self.step * self.scene.timestep, float(parts[2])))
                except ValueError:
                    pass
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
    def _write_wall(self, facets) -> str:
        """The belt as STL plus its facet map (LIGGGHTS keeps file order as triangle id)."""
        path = self.workdir / f"belt_{self.n_walls:03d}.stl"
        self.n_walls += 1
        write_stl(path, facets)
        write_facet_map(path.with_suffix(".facets.csv"), facets)
        self.n_facets = len(facets.vertices)
        self._centroids = np.asarray(facets.vertices, dtype=float).mean(axis=1)
        return path.name

    def start(self, facets, surface_velocity=None):
        """Set up the box, materials, walls and the belt; pour the particles (no run yet)."""
        stl = self._write_wall(facets)
        lines = S.header(self.scene) + S.belt_mesh(stl, surface_velocity, S.contact_model(self.scene.material))
        if self.scene.fill_region is not None:
            lines += S.pour(self.scene)
        lines += list(self.scene.native_commands)
        self._belt_wall_last = not any(_MESH_WALL.match(c) for c in self.scene.native_commands)
        self._block("setup", lines)
        self._check_import(stl)

    def checkpoint(self, name: str) -> DemCheckpoint:
        """Write a restart file now; returns what :meth:`resume` needs besides the wall."""
        path = f"{name}.restart"
        self._block("checkpoint", S.write_restart(path))
        return DemCheckpoint(str(self.workdir / path), {
            "step": self.step, "inserted": self.inserted, "atoms": self.atoms, "n_walls": self.n_walls,
            "n_blocks": self.proc.n_blocks, "temporary_walls": self._temporary_walls})

    def resume(self, state: DemCheckpoint, facets, surface_velocity=None):
        """Continue a checkpointed run: particles and contact histories from its restart file,
        the belt wall from `facets` (the wall the checkpoint was written on)."""
        e = state.engine_state
        self.step, self.inserted, self.atoms = int(e["step"]), int(e["inserted"]), int(e["atoms"])
        self.n_walls, self._temporary_walls = int(e["n_walls"]), bool(e["temporary_walls"])
        self._passes_left = 0  # the pour was done before the checkpoint
        self.proc.n_blocks = int(e["n_blocks"])  # new input blocks and dumps get new numbers
        stl = self._write_wall(facets)
        lines = (S.restart_header(self.scene, state.restart, self._temporary_walls)
                 + S.belt_mesh(stl, surface_velocity, S.contact_model(self.scene.material))
                 + list(self.scene.native_commands)
                 # LIGGGHTS re-applies the restart's fix states to every fix of the same id made before
                 # the first run: a wall re-imported next (the belt start of a settled bed) would keep
                 # the contact histories the run that wrote the restart lost at that re-import
                 + ["run 0"])
        self._belt_wall_last = not any(_MESH_WALL.match(c) for c in self.scene.native_commands)
        self._block("resume", lines)
        self._check_import(stl)

    def remix(self, shift, kick_sd: float, seeds, kicks: int, interval: float, relax: float, label="re-mix"):
        """Re-randomise the bed: every particle moved by ``shift`` (m), then ``kicks`` random velocity
        kicks (each component normal, sd ``kick_sd`` m/s) ``interval`` s apart, then ``relax`` s."""
        lines = S.displace(shift)
        n_int, n_relax = self._steps(interval), self._steps(relax)
        for k in range(kicks):
            lines += S.kick(kick_sd, seeds[3 * k:3 * k + 3]) + S.run(n_int, max(1, n_int // 5))
        lines += S.run(n_relax, max(1, n_relax // 5))
        self._block(label.replace(" ", "_").replace("-", "_"), lines, label, kicks * n_int + n_relax)

    def advance(self, seconds: float, label: str):
        seconds = self._top_up(seconds, label)
        if seconds <= 0.0:
            return
        n = self._steps(seconds)
        self._block(label.replace(" ", "_"), S.run(n, max(1, n // 20)), label, n)

    def _top_up(self, seconds: float, label: str) -> float:
        """The scene's further pours (DemScene.fill_passes) at the start of the first advance: after each
        fill_pass_time of settling, the fill region is topped up to the particles still missing."""
        sc = self.scene
        while (self._passes_left > 0 and sc.fill_count and self.inserted < sc.fill_count
               and seconds > sc.fill_pass_time > 0.0):
            n = self._steps(sc.fill_pass_time)
            self._block(label.replace(" ", "_"), S.run(n, max(1, n // 20)), label, n)
            seconds -= sc.fill_pass_time
            self._passes_left -= 1
            if self.inserted >= sc.fill_count:
                break  # the last pass's insertion (made during this run) put the rest in: nothing is missing
            inside = int(S.in_fill_region(sc, self.particles(f"{label}_count".replace(" ", "_")).position).sum())
            # a region the poured bed has fallen out of (a pouch filled from above) is empty: the target is then the
            # missing ones alone, never 0 (3.8's insert/pack refuses particles_in_region 0)
            self._block("top_up", S.top_up(sc, sc.fill_passes - self._passes_left - 1,
                                           inside + sc.fill_count - self.inserted))
        self._passes_left = 0  # top-ups belong to the pour: none after the first advance
        return seconds

    def pour_more(self, count: int, seconds: float, label: str = "top up") -> int:
        """Pour ``count`` more particles into the scene's fill region (above a bed already there:
        only free space is filled) and run ``seconds`` for them to land; returns those inserted."""
        sc = self.scene
        if sc.fill_region is None or count <= 0:
            return 0
        self._more += 1
        inside = int(S.in_fill_region(sc, self.particles(f"{label}_count".replace(" ", "_")).position).sum())
        before = self.inserted
        n = self._steps(seconds)
        self._block(label.replace(" ", "_"), S.pour_more(sc, self._more, inside + int(count)) + S.run(n, max(1, n // 10)),
                    label, n)
        return self.inserted - before

    def set_wall(self, facets, surface_velocity=None, relax: float = 0.0, label="swap",
                 drop_temporary_walls: bool = False):
        """Replace the belt by `facets` (re-import: 3.8 cannot move mesh nodes), then relax."""
        stl = self._write_wall(facets)
        lines = S.swap_belt(stl, surface_velocity, S.contact_model(self.scene.material))
        if drop_temporary_walls and self._temporary_walls:
            lines = S.remove_temporary_walls(self.scene) + lines
            self._temporary_walls = False
        n = self._steps(relax) if relax > 0 else 0
        if n:
            lines += S.run(n, max(1, n // 5))
        self.imported.pop("belt", None)
        self._block(label.replace(" ", "_"), lines, label, n)
        self._belt_wall_last = True
        self._check_import(stl)

    def _window(self, seconds, interval, folder_name, prefix, ext):
        """Sampling of a window: dump every `every` steps over `n` steps (a whole number of
        intervals), into files named after the next block, sampled after step `start`."""
        every = max(1, int(round(interval / self.scene.timestep)))
        n = max(every, every * int(round(seconds / (every * self.scene.timestep))))
        folder = self.workdir / folder_name
        folder.mkdir(exist_ok=True)
        pattern = f"{folder_name}/{prefix}{self.proc.n_blocks + 1:03d}_*.{ext}"
        return every, n, folder, pattern, self.step

    def average_forces(self, seconds: float, interval: float, label="average") -> FacetForces:
        """Mean per-facet force over a window. The set-up step of a run reports a spurious
        force (twice the load, see the reference notes), so its sample is discarded."""
        every, n, folder, pattern, start = self._window(seconds, interval, "forces", "w", "vtk")
        self._ke = []
        try:
            self._block(label.replace(" ", "_"), S.sample(pattern, every, n), label, n)
            ke = np.array(self._ke, dtype=float).reshape(-1, 2)
        finally:
            self._ke = None
        found = sorted((int(re.search(r"_(\d+)\.vtk$", f).group(1)), f) for f in glob.glob(str(self.workdir / pattern)))
        found = [(k, f) for k, f in found if k > start]  # time step of the sample, file
        if not found:
            raise EngineError("LIGGGHTS", f"no force samples were written to {folder}.")
        t0 = time.perf_counter()
        n_facets = self.n_facets
        samples = []
        for _, f in found:
            try:
                d = read_cell_fields(f)
                d["meshid"], d["f"]  # noqa: B018  (both fields must be there)
            except (ValueError, IndexError, KeyError, OSError) as exc:
                raise _damaged("force", f, exc) from None
            ids = d["meshid"][:, 0].astype(np.int64)
            if len(ids) != n_facets or ids.max() >= n_facets:
                raise EngineError("LIGGGHTS", f"{f} holds {len(ids)} facets, the belt STL has {n_facets}: "
                                  "LIGGGHTS altered the mesh.")
            frc = np.zeros((n_facets, 3))
            frc[ids] = d["f"]
            samples.append(frc)
        samples = np.array(samples)
        totals = samples.sum(axis=1)
        m = len(samples)
        self.parse_time += time.perf_counter() - t0
        # Half-window means let the coupler estimate the noise of any derived field.
        n_first = (m + 1) // 2
        halves = np.stack([samples[:n_first].mean(axis=0), samples[n_first:].mean(axis=0)]) if m >= 2 else None
        return FacetForces(samples.mean(axis=0), totals.std(axis=0), totals, m, n * self.scene.timestep,
                           halves=halves, half_samples=(n_first, m - n_first), samples=samples,
                           kinetic_energy=ke[ke[:, 0] > start * self.scene.timestep])

    def average_contacts(self, seconds: float, interval: float, label="contacts") -> ContactSamples:
        """Every particle-belt contact, sampled every `interval` over a window of `seconds`.

        Same window and sampling as average_forces (samples at the multiples of the dump
        interval after the current step; the set-up step of the run is discarded). The compute
        and the dump exist only during this window, so swap() works afterwards. In a periodic
        box each point lies on its own facet (facet_image_shift) and its centre is moved with
        it: the periodic image of the particle that touches that facet.
        """
        if not self._belt_wall_last:
            raise EngineError("LIGGGHTS", "compute wall/gran/local attaches to the last-defined mesh "
                              "wall fix, and dem.extra_commands define a mesh wall/gran after the belt's: "
                              "its contacts would be reported instead. Swap the belt once first, or make "
                              "the other walls primitives.")
        n_facets = self.n_facets
        every, n, folder, pattern, start = self._window(seconds, interval, "contacts", "c", "txt")
        self._block(label.replace(" ", "_"), S.contact_sample(pattern, every, n), label, n)
        t0 = time.perf_counter()
        snaps = []
        for f in glob.glob(str(self.workdir / pattern)):
            try:
                snaps += read_local_dump(f)
            except (ValueError, IndexError, OSError) as exc:
                raise _damaged("contact", f, exc) from None
        snaps = sorted((s for s in snaps if s.step > start), key=lambda s: s.step)
        if not snaps:
            raise EngineError("LIGGGHTS", f"no contact samples were written to {folder}.")
        C = S.CONTACT_COLUMNS
        parts = []
        for k, snap in enumerate(snaps):
            a = snap.data
            if a.shape[1] != S.N_CONTACT_COLUMNS:
                raise EngineError("LIGGGHTS", f"contact dump of step {snap.step} has {a.shape[1]} columns, "
                                  f"expected {S.N_CONTACT_COLUMNS}.")
            if len(a) and (np.any(a[:, C["mesh"]] != 0) or a[:, C["facet"]].min() < 0
                           or a[:, C["facet"]].max() >= n_facets):
                raise EngineError("LIGGGHTS", f"contact dump of step {snap.step} reports triangle ids outside "
                                  f"0..{n_facets - 1} of the belt, or another mesh: wrong wall fix?")
            parts.append((k, a))
        rows = np.concatenate([a for _, a in parts])
        sample = np.concatenate([np.full(len(a), k, dtype=np.int64) for k, a in parts])
        on_wall = -rows[:, C["force_on_particle"]]
        totals = np.array([on_wall[sample == k].sum(axis=0) for k in range(len(snaps))]).reshape(-1, 3)
        m = len(snaps)
        facet = rows[:, C["facet"]].astype(np.int64)
        shift = facet_image_shift(rows[:, C["point"]], self._centroids[facet], self.scene.box, self.scene.periodic)
        self.parse_time += time.perf_counter() - t0
        return ContactSamples(
            facet=facet, point=rows[:, C["point"]] + shift,
            force=on_wall / m, sample=sample, particle=rows[:, C["particle"]].astype(np.int64),
            centre=rows[:, C["centre"]] + shift, overlap=rows[:, C["overlap"]].copy(),
            totals=totals, std_total=totals.std(axis=0), steps=np.array([s.step for s in snaps]),
            n_samples=m, window=n * self.scene.timestep)

    def particles(self, label="snapshot") -> Particles:
        """Every particle now: id, position, velocity, radius (m, m/s)."""
        tag = f"{self.proc.n_blocks + 1:03d}"
        (self.workdir / "particles").mkdir(exist_ok=True)
        rel = f"particles/p{tag}.txt"
        self._block(label, S.particle_snapshot(rel))
        path = self.workdir / rel
        with open(path) as fh:
            lines = fh.readlines()
        start = next(i for i, ln in enumerate(lines) if ln.startswith("ITEM: ATOMS")) + 1
        data = np.loadtxt(lines[start:], ndmin=2) if len(lines) > start else np.zeros((0, 8))
        # columns as written by S.particle_snapshot: id x y z vx vy vz radius
        return Particles(data[:, 0].astype(np.int64), data[:, 1:4].copy(), data[:, 4:7].copy(), data[:, 7].copy())

    def _check_import(self, stl):
        got = self.imported.get("belt")
        n_facets = self.n_facets
        if got is not None and got != n_facets:
            raise EngineError("LIGGGHTS", f"imported {got} of the {n_facets} facets of {stl}: it dropped "
                              "degenerate or duplicate facets, which would shift every later facet id.")

    def close(self):
        self.proc.close()
