"""The one coupling loop: a Gauss–Seidel fixed-point iteration between a DEM engine and
a structure, the same for every scene.

One iteration::

    DEM window on the current wall -> facet forces -> nodal forces (scene's transfer)
    -> structure solve -> residuals against the wall's shape -> criteria
    -> accelerator (relaxed shape) -> staged wall swaps (jump splitting) -> relax

Iteration 1 runs on the undeformed (rigid) wall: its answer *is* the one-way answer,
and the first update takes it whole (the natural predictor from a rigid belt).
Later updates go through the accelerator (constant relaxation or Aitken).

A scene builds a :class:`CoupledProblem` (its transfer, its wall builder, what it
observes per iteration) and hands it to :class:`FixedPointLoop` with the two engines;
no scene iterates itself. The history keys are documented once, in ``HISTORY_KEYS``.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Callable, Protocol

import numpy as np

from meshes.facets import upward_node_normals

from ..statistics import statistics
from ..errors import StabilityError
from . import convergence, jumps, lost, relaxation

HISTORY_KEYS = {
    "iteration": "coupling iteration, 1-based (1 = rigid wall = the one-way answer)",
    "residual_displacement": "max over nodes |u_fe - u_wall| / max |u_fe|: the unrelaxed FE answer "
                             "against the shape the DEM wall had during this iteration's window",
    "residual_load": "||F_k - F_k-1|| / ||F_k|| of the nodal-force field (relative L2); None in iteration 1",
    "noise_displacement": "largest nodal sampling noise of residual_displacement (one realisation, from the FE "
                          "answers to the two half-window loads; wall noise included); None below 2 samples",
    "noise_load": "expected residual_load between two windows from sampling noise alone (half windows)",
    "noise_between": "the noise between windows, measured on held walls (convergence.held_wall_noise; RMS over "
                     "the held pairs so far): displacement_m (largest nodal noise of the displacement residual) and "
                     "load_N (L2 of the nodal-force change); a floor under the half-window noise for the rest of "
                     "the run (a resting bed's rearrangements do not average out over a longer window); None until "
                     "measured",
    "wall_noise_m": "the largest nodal noise the wall itself carried during the window (m): the answers it was "
                    "relaxed from, each window's or start-up chunk's noise weighted by its update factor "
                    "(convergence.relaxed_wall_noise); 0 for the rigid wall, None where not known",
    "residual_l2": "||u_fe - u_wall|| / ||u_fe|| over all nodes (relative L2): a residual spread over the belt "
                   "against one at a single spot",
    "noise_l2": "the L2 sampling noise of residual_l2, relative (wall noise included); None below 2 samples",
    "residual_at_m": "undeformed position of the node where the displacement residual is largest (x, y, z)",
    "bounds": "what each residual was held to: its tolerance, or 2 x its noise where that is larger "
              "(a tolerance inside the noise cannot be met by iterating), and which of the two it was",
    "criteria_passed": "which criteria passed: {displacement: bool, load: bool}",
    "relaxation_factor": "factor of the shape update made after this iteration (1 after iteration 1: the "
                         "FE answer is taken whole); 0 when the wall was held; None when the loop ended here",
    "wall_held": "the displacement criterion passed but the load criterion did not, or (once per run, before "
                 "the noise between windows is known) the displacement residual is within twice its bound: the "
                 "wall keeps its shape for the next window (a swap would perturb the load it is testing, and two "
                 "windows on one wall measure the noise between windows)",
    "total_force_N": "time-averaged total force of the particles on the wall (x, y, z)",
    "total_force_std_N": "standard deviation of the total force over the window's samples",
    "samples": "force samples in the window",
    "w_max_m": "max downward displacement of the unrelaxed FE answer",
    "w_max_wall_m": "max downward displacement the DEM wall had during the window",
    "swaps": "wall swaps made before this iteration's window (cumulative)",
    "sim_time_s": "simulated DEM time at the end of this iteration's window",
    "steady": "the window's steady-state test (coupler/statistics/statistics.py): steady, MSER truncation point and "
              "drift z per signal, and the DEM time waited (transient windows discarded) before this one",
    "particles": "particles in the domain (lost-particle guard)",
    "behind_wall": "particles whose centre is more than r/2 behind the wall",
    "left_domain": "particles that left the domain since the wall started moving",
    "lost_fraction": "(behind_wall + left_domain) / particles on the wall at the start",
    "spilled_at_start": "particles poured but gone before the loop began (inserted - on the wall at the start: "
                        "the conveyor's bed slumping over the edges when its skirts drop)",
    "outside_width": "particles in the domain whose centre is more than r beyond the wall's lateral edges "
                     "(falling off the belt's edges)",
    "spill_fraction": "(spilled_at_start + outside_width) / particles inserted",
    "running_spill_fraction": "outside_width / particles on the wall at the start: the running belt's spill, "
                              "the one dem.spill_fraction_limit judges",
    "u_scale_m": "max |u_fe| over nodes and components: the scale of residual_displacement (absolute "
                 "residual = residual_displacement x u_scale_m, what the divergence guard watches)",
    "window": "the averaging window: its length (s), what ended it ('fixed' length, the 'target_error' "
              "reached, or 'max_average_time'), and the largest relative standard error of the scene's "
              "outputs (1 sigma) with the output it belongs to",
}


@dataclass
class LoopSettings:
    """Everything the loop needs to know; SI units."""
    max_iterations: int
    tolerance_displacement: float
    tolerance_load: float
    relaxation: str = "aitken"  # coupling.relaxation
    relaxation_factor: float = 0.7
    average_time: float = 0.1  # s, DEM window per iteration
    sample_interval: float = 0.01  # s
    relax_time: float = 0.1  # s of DEM after the last swap of an update
    swap_relax_time: float = 0.025  # s of DEM after each staged swap
    max_jump: float = 0.1  # largest wall move per swap, particle radii
    radius: float = 0.01  # m, particle radius (sets the jump limit)
    mode: str = "two-way"  # or "one-way": one iteration, nothing to converge
    self_weight: bool = False  # structure's own weight in every solve
    surface_velocity: tuple | None = None  # m/s of the wall surface (belt speed)
    lost_fraction_limit: float | None = None  # stop above it; None = no guard
    spill_fraction_limit: float | None = None  # stop when more spills over the belt's edges; None = no guard
    spill_advice: str = "Make the load smaller or pour it narrower."  # the scene's words (Scene.spill_advice)
    load_key: str | None = None  # the case key of the load, named when particles fall off the edges (Scene.load_key)
    label: str = ""  # progress prefix (e.g. the element type)
    extra_window: float = 0.0  # s of DEM per iteration outside the loop's window (contact sampling)
    steady_signals: tuple = ("load",)  # series judged for a transient: 'load', 'kinetic_energy'
    steady_wait_windows: int = 2  # transient windows discarded at most, per iteration
    target_error: float | None = None  # a window ends when every output's relative 1-sigma error is below
    max_average_time: float | None = None  # s, longest window when a target error is set

    def work(self) -> float:
        """Simulated DEM time the loop plans for (one swap per update), s."""
        n = 1 if self.mode == "one-way" else self.max_iterations
        return n * (self.average_time + self.extra_window) + (n - 1) * (self.relax_time + self.swap_relax_time)


class CoupledProblem(Protocol):
    """What a scene hands to the loop."""
    nodes: np.ndarray  # (N, 3) structure nodes, m

    def nodal_forces(self, forces, facets) -> np.ndarray: ...  # (N, 3) N, from averaged facet forces

    def linear_nodal_forces(self, facet_forces: np.ndarray, facets) -> np.ndarray: ...  # (N, 3), linear map
    # optional: output_series(forces, facets, structure, self_weight) -> {name: (n_samples,) series} of the scene's
    # outputs (bearing loads, sag), judged against LoopSettings.target_error

    def wall(self, u: np.ndarray, label: str): ...  # validated facets of the wall for displacement u

    def observe(self, solution) -> dict: ...  # scene-specific history entries of one iteration


@dataclass
class LoopResult:
    history: list
    converged: bool | None  # None in one-way mode
    ended_by: str  # 'converged', 'converged_within_noise', 'max_iterations', 'one-way'
    solution: object  # the last StructureSolution
    nodal_forces: np.ndarray
    facet_forces: object  # the last FacetForces
    facets: object  # the wall the last window ran on
    u_wall: np.ndarray
    accelerator: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)
    notes: list = field(default_factory=list)  # what the user should know but need not act on


@dataclass
class LoopState:
    """Everything the loop carries from one iteration to the next, at the top of iteration
    ``iteration`` (the DEM has relaxed on the wall ``u_wall``): with the DEM's restart file
    it continues a killed run (coupler/run/checkpoint.py)."""
    iteration: int
    u_wall: np.ndarray
    f_old: np.ndarray | None
    history: list
    last_factor: float
    accelerator: dict
    n_swaps: int
    warnings: list
    checkpointed: bool = True  # False for a state the loop has not saved yet (after start-up coupling)
    # the wall's own noise, (largest nodal, L2) std in m, tracked through its updates
    # (convergence.relaxed_wall_noise); None: not known (a state saved before it was tracked)
    wall_noise: tuple | None = None
    old_load_noise: float | None = None  # L2 noise of f_old, N (None: that of a window like this one)
    # what the noise between windows is measured from: the last FE answer (a held wall's pair needs
    # it), the (displacement_m, load_N) pairs so far, whether a wall was held to probe it (None in a
    # state saved before they were kept: the pairs are then the history's RMS, one pair)
    u_fe_prev: np.ndarray | None = None
    between: list | None = None
    probed: bool | None = None


def _residual_where(u_fe, u_wall, nodes, noise) -> dict:
    """Where the displacement residual is largest (the node's undeformed position, m) and its
    relative L2 size with the L2 noise: a residual at one spot against one spread over the belt."""
    r = np.linalg.norm(np.asarray(u_fe, float) - np.asarray(u_wall, float), axis=1)
    scale = max(float(np.linalg.norm(np.asarray(u_fe, float))), 1e-300)
    out = {"residual_l2": float(np.linalg.norm(r)) / scale,
           "noise_l2": None if noise is None else noise.residual_l2 / scale}
    if nodes is not None and len(r) == len(nodes):
        out["residual_at_m"] = [float(v) for v in np.asarray(nodes, float)[int(np.argmax(r))]]
    return out


def _scale(u):
    return float(np.linalg.norm(np.asarray(u, float), axis=1).max(initial=0.0))


class FixedPointLoop:
    def __init__(self, problem: CoupledProblem, dem, structure, settings: LoopSettings, timers, progress,
                 on_iteration: Callable[[list], None] | None = None, lost_reference: int | None = None,
                 on_checkpoint: Callable[[LoopState], None] | None = None):
        self.problem, self.dem, self.structure, self.s = problem, dem, structure, settings
        self.timers, self.progress = timers, progress
        self.on_iteration = on_iteration  # called with the history after every iteration
        self.lost_reference = lost_reference
        self.accelerator = relaxation.make(settings.relaxation, settings.relaxation_factor)
        self.n_swaps = 0
        self.warnings: list[str] = []
        self.on_checkpoint = on_checkpoint  # called at the top of every iteration
        self.between: list = []  # (displacement_m, load_N) per held pair
        self._probed = False

    def run(self, facets, resume: LoopState | None = None) -> LoopResult:
        """Iterate from the wall ``facets``; with ``resume``, from that saved state (``facets``
        is then the wall of its ``u_wall``)."""
        s, dem, prog, tm = self.s, self.dem, self.progress, self.timers
        iters = 1 if s.mode == "one-way" else s.max_iterations
        u_wall = np.zeros_like(np.asarray(self.problem.nodes, float))
        f_old, history = None, []
        last_factor = 0.0  # the rigid wall of iteration 1 carries no noise
        wall_noise, old_load_noise = (0.0, 0.0), None
        first, u_fe_prev = 1, None
        if resume is not None:
            first, u_wall, f_old, history = resume.iteration, resume.u_wall, resume.f_old, list(resume.history)
            last_factor, self.n_swaps, self.warnings = resume.last_factor, resume.n_swaps, list(resume.warnings)
            wall_noise, old_load_noise = resume.wall_noise, resume.old_load_noise
            relaxation.restore(self.accelerator, resume.accelerator)
            u_fe_prev = resume.u_fe_prev
            if resume.between is not None:
                self.between, self._probed = list(resume.between), bool(resume.probed)
            else:
                nb = history[-1].get("noise_between") if history else None
                self.between = [(nb["displacement_m"], nb["load_N"])] if nb else []  # their RMS, as one pair
                self._probed = bool(self.between)
        for it in range(first, iters + 1):
            if self.on_checkpoint and not (resume is not None and it == first and resume.checkpointed):
                self.on_checkpoint(LoopState(it, u_wall, f_old, history, last_factor,
                                             relaxation.state(self.accelerator), self.n_swaps, list(self.warnings),
                                             wall_noise=wall_noise, old_load_noise=old_load_noise,
                                             u_fe_prev=u_fe_prev, between=list(self.between), probed=self._probed))
            prog.context = f"{s.label}iteration {it}/{iters} "
            ff, steady = self._steady_window(it)
            ff, window = self._window_to_target(ff, facets)
            with tm.phase("transfer"):
                fn = self.problem.nodal_forces(ff, facets)
            with tm.phase("fe"):
                sol = self.structure.solve(fn, self_weight=s.self_weight)
            u_fe = self._wall_part(sol.u)
            noise = self._noise(ff, facets, fn, u_fe, last_factor, wall_noise, old_load_noise)
            if noise is not None:
                if history and history[-1].get("wall_held") and u_fe_prev is not None:
                    pair = convergence.held_wall_noise(u_fe, u_fe_prev, fn, f_old, last_factor, wall_noise)
                    self.between.append((pair.displacement * _scale(u_fe), pair.load * float(np.linalg.norm(fn))))
                noise = self._with_floor(noise, u_fe, fn)
            res = convergence.residuals(u_fe, u_wall, fn, f_old, noise and noise.displacement,
                                        noise and noise.load)
            passed = res.passed(s.tolerance_displacement, s.tolerance_load)
            entry = {"iteration": it, "residual_displacement": res.displacement, "residual_load": res.load,
                     "noise_displacement": res.noise_displacement, "noise_load": res.noise_load,
                     "noise_between": self._floor(),
                     "wall_noise_m": None if wall_noise is None else wall_noise[0],
                     "bounds": res.bounds(s.tolerance_displacement, s.tolerance_load),
                     "criteria_passed": passed, "relaxation_factor": None,
                     "total_force_N": ff.mean.sum(axis=0), "total_force_std_N": ff.std_total,
                     "samples": ff.n_samples, "w_max_m": float(-sol.u[:, 2].min()),
                     "w_max_wall_m": float(-u_wall[:, 2].min()), "swaps": self.n_swaps,
                     "sim_time_s": dem.step * dem.scene.timestep, "steady": steady, "window": window,
                     "u_scale_m": float(np.abs(u_fe).max()),
                     **_residual_where(u_fe, u_wall, getattr(self.problem, "nodes", None), noise)}
            if self.lost_reference is not None:
                with tm.phase("io"):
                    entry.update(lost.count(dem.particles("check"), facets, self.lost_reference, s.radius,
                                            getattr(dem, "inserted", None)))
            entry.update(self.problem.observe(sol))
            history.append(entry)
            f_old, u_fe_prev = fn, u_fe
            old_load_noise = noise.load_N if noise is not None else None
            done = s.mode == "two-way" and all(passed.values())
            last = it == iters
            # The shape is right but the load is not yet steady: another window on the same wall.
            # Re-importing the wall resets the contact history and perturbs the load (by ~2 % on
            # a settled bed), which the load criterion would then measure instead.
            hold = passed["displacement"] and it > 1
            b = entry["bounds"]
            near_floor = b["displacement_by"] == "noise" and res.displacement < 2 * b["displacement"]
            # over the measured gains (-0.05..+0.53) a factor of 0.7 shrinks the error to at most 0.67 of
            # itself: a residual that kept more than STALLED of its size is at a floor or overshooting
            stalled = (len(history) >= 3 and not history[-2]["wall_held"]
                       and res.displacement > self.STALLED * history[-2]["residual_displacement"])
            if it > 1 and not hold and not self._probed and (near_floor or stalled):
                # The half windows may underestimate that floor: a swap now would move the wall by
                # what may be noise; a second window on this wall measures the noise between windows.
                hold = self._probed = True
            entry["wall_held"] = bool(hold and not (done or last))
            if not (done or last) and not hold:
                with tm.phase("fe"):  # the accelerator is part of the structure side's update
                    u_next, w = (u_fe.copy(), 1.0) if it == 1 else self.accelerator.update(
                        u_wall, u_fe, noise and noise.residual_l2, noise and noise.displacement * _scale(u_fe))
                entry["relaxation_factor"] = last_factor = w
                wall_noise = (convergence.relaxed_wall_noise(wall_noise, w, noise.answer_m, noise.answer_l2)
                              if noise is not None and wall_noise is not None else None)
            elif entry["wall_held"]:
                entry["relaxation_factor"] = 0.0
            if self.on_iteration:
                self.on_iteration(history)
            self._guard(entry)
            self._diverging(history)
            if done or last:
                break
            if entry["wall_held"]:
                continue
            facets = self._move_wall(u_wall, u_next, it)
            prog.begin("relax", s.relax_time)
            with tm.phase("dem"):
                dem.advance(s.relax_time, "relax")
            prog.end()
            u_wall = u_next
        ended = "one-way" if s.mode == "one-way" else ("converged" if done else "max_iterations")
        warnings, notes = self.warnings, []
        if done and "noise" in (entry["bounds"]["displacement_by"], entry["bounds"]["load_by"]):
            # Steady within the DEM's noise: say so, and how far that is from the tolerance.
            ended = "converged_within_noise"
            for name in ("displacement", "load"):
                tol = s.tolerance_displacement if name == "displacement" else s.tolerance_load
                if entry["bounds"][f"{name}_by"] == "noise" and entry["bounds"][name] > 2 * tol:
                    held = (f"the {name} criterion was held to 2 x its sampling noise, "
                            f"{100 * entry['bounds'][name]:.1f} %, not to its tolerance {100 * tol:g} %")
                    if s.target_error is not None:
                        # the windows end on the outputs' error, not on this field's: the iteration
                        # stopped because shape and load changed less than their noise
                        notes.append(f"{held}: the windows end when the outputs are known to dem.target_error "
                                     f"({100 * s.target_error:g} %), and the {name} field changed less than its "
                                     "noise between the last two iterations")
                    else:
                        warnings.append(f"{held}: the DEM window is too short to resolve that tolerance (lengthen "
                                        "dem.average_time to test it)")
        floor = self._floor()
        if done and floor and getattr(self, "_half", None):
            ratios = {n: floor[f"{n}_{u}"] / h for (n, u), h in zip((("displacement", "m"), ("load", "N")),
                                                                       self._half) if h > 0.0}
            notes.append("the noise between windows, measured on a held wall, was "
                         + " and ".join(f"{k:.2g} x ({n})" for n, k in ratios.items())
                         + " what the half windows of the last one predict: the criteria were judged against it")
        if ended == "max_iterations":
            failed = [n for n, ok in entry["criteria_passed"].items() if not ok]
            warnings.append(f"not converged after {it} iterations (coupling.max_iterations): the "
                            + " and the ".join(f"{n} residual {100 * (entry['residual_' + n] or 0):.2f} % > its bound "
                                               f"{100 * entry['bounds'][n]:.2f} %" for n in failed)
                            + "; the results are those of the last iteration")
        return LoopResult(history, None if s.mode == "one-way" else bool(done), ended, sol, fn, ff, facets,
                          u_wall, {"kind": self.accelerator.kind, "final_factor": self.accelerator.factor,
                                   "clipped": self.accelerator.clipped, "held_within_noise": self.accelerator.held},
                          warnings, notes)

    def _steady_window(self, it):
        """A DEM window that is steady: a window still in a transient (the load or the bulk's
        kinetic energy drifting against its noise) is discarded and another one run, up to
        steady_wait_windows times; after that the loop says it averaged a transient."""
        s, prog, tm = self.s, self.progress, self.timers
        waited = 0
        while True:
            prog.begin("average" if not waited else "average (waiting for steady state)", s.average_time)
            with tm.phase("dem"):
                ff = self.dem.average_forces(s.average_time, s.sample_interval)
            prog.end()
            signals = {}
            if "load" in s.steady_signals and ff.totals is not None:
                signals["load"] = np.linalg.norm(ff.totals, axis=1)
            ke = getattr(ff, "kinetic_energy", None)
            if "kinetic_energy" in s.steady_signals and ke is not None and len(ke):
                signals["kinetic_energy"] = ke[:, 1]
            v = statistics.steadiness(signals)
            if v.steady or waited >= s.steady_wait_windows:
                break
            waited += 1
            prog.add_work(s.average_time)
        if not v.steady:
            self.warnings.append(
                f"iteration {it} averaged a transient: "
                f"{', '.join(f'{k} (by {100 * v.drift_rel[k]:.1f} %)' for k, z in v.drift_z.items() if z > 3)} "
                f"still drifting after {waited} discarded window(s) (dem.steady_wait_windows); lengthen "
                "dem.accelerate_time / dem.relax_time or allow more waiting")
        return ff, {"steady": v.steady, "truncation_samples": v.truncation, "drift_z": v.drift_z,
                    "drift_relative": v.drift_rel,
                    "samples": v.samples, "waited_s": waited * s.average_time}

    def startup(self, facets, duration: float) -> tuple[object, LoopState, list]:
        """Couple while the bed comes up to speed: the start-up time is spent anyway, so the
        wall follows the FE answer to the load of each of its chunks (one average_time long,
        at least four of them, accelerated by the loop's accelerator) instead of staying rigid. Returns the wall, the
        state the loop continues from (iteration 1 then runs on that wall) and one record per
        chunk. The chunks' loads are a transient: they only shape the wall, nothing averages them."""
        s, prog, tm = self.s, self.progress, self.timers
        # at least four updates: the shape must be close when the first steady window starts
        n = max(4, int(round(duration / s.average_time)))
        u_wall = np.zeros_like(np.asarray(self.problem.nodes, float))
        fn, log = None, []
        # The wall leaves the start-up carrying the noise of its chunks' answers, each a mean over
        # a chunk (a quarter window or less) and so noisier than a window's: iteration 1's criteria
        # hold its residual to that noise, not to a window's (convergence.relaxed_wall_noise).
        wall_noise, chunk_load_noise = (0.0, 0.0), None
        acc = (self.accelerator if self.accelerator.learns_from_startup
               else relaxation.make(s.relaxation, s.relaxation_factor))
        for k in range(1, n + 1):
            prog.context = f"{s.label}start-up {k}/{n} "
            prog.begin("belt start (coupled)", duration / n)
            with tm.phase("dem"):
                ff = self.dem.average_forces(duration / n, s.sample_interval, label="startup")
            prog.end()
            with tm.phase("transfer"):
                fn = self.problem.nodal_forces(ff, facets)
            with tm.phase("fe"):
                sol = self.structure.solve(fn, self_weight=s.self_weight)
                u_fe = self._wall_part(sol.u)
            # the chunk's noise, its wall's included: the accelerator tells a chunk's noise from an
            # overshoot by it, as in the loop (a damped factor cut on noise would leave the wall lagging)
            noise = self._noise(ff, facets, fn, u_fe, 0.0, wall_noise or (0.0, 0.0))
            with tm.phase("fe"):
                u_next, w = (u_fe.copy(), 1.0) if k == 1 else acc.update(
                    u_wall, u_fe, noise and noise.residual_l2, noise and noise.displacement * _scale(u_fe))
            if noise is None or wall_noise is None:
                wall_noise = chunk_load_noise = None
            else:
                wall_noise = convergence.relaxed_wall_noise(wall_noise, w, noise.answer_m, noise.answer_l2)
                chunk_load_noise = noise.load_N
            log.append({"chunk": k, "load_N": float(-ff.mean.sum(axis=0)[2]), "w_max_m": float(-sol.u[:, 2].min()),
                        "residual_displacement": convergence.displacement_residual(u_fe, u_wall),
                        "relaxation_factor": w, "sim_time_s": self.dem.step * self.dem.scene.timestep,
                        "wall_noise_m": None if wall_noise is None else wall_noise[0]})
            facets = self._move_wall(u_wall, u_next, 0)
            u_wall = u_next
        prog.begin("relax", s.relax_time)  # as after every update of the loop
        with tm.phase("dem"):
            self.dem.advance(s.relax_time, "relax")
        prog.end()
        state = LoopState(1, u_wall, fn, [], 1.0, relaxation.state(self.accelerator), self.n_swaps,
                          list(self.warnings), checkpointed=False, wall_noise=wall_noise,
                          old_load_noise=chunk_load_noise)
        return facets, state, log

    def _window_to_target(self, ff, facets):
        """Lengthen a steady window by further chunks on the same wall until every scene output
        is known to ``target_error`` (relative, 1 sigma, autocorrelation included), or the
        window reaches ``max_average_time``."""
        s = self.s
        info = {"length_s": ff.window, "ended_by": "fixed", "max_relative_error": None, "worst_output": None}
        series_of = getattr(self.problem, "output_series", None)
        if s.target_error is None or series_of is None:
            return ff, info
        longest = s.max_average_time or 4 * s.average_time
        while True:
            with self.timers.phase("fe"):
                worst, name = _worst_relative_error(series_of(ff, facets, self.structure, s.self_weight))
            info.update(length_s=ff.window, max_relative_error=worst, worst_output=name)
            if worst <= s.target_error:
                info["ended_by"] = "target_error"
                return ff, info
            chunk = min(s.average_time, longest - ff.window)
            if chunk < 0.5 * s.sample_interval:
                info["ended_by"] = "max_average_time"
                return ff, info
            self.progress.add_work(chunk)
            self.progress.begin("average (to the target error)", chunk)
            with self.timers.phase("dem"):
                ff = ff.extended(self.dem.average_forces(chunk, s.sample_interval))
            self.progress.end()

    def _floor(self):
        if not self.between:
            return None
        d, f = np.sqrt(np.mean(np.square(self.between), axis=0))
        return {"displacement_m": float(d), "load_N": float(f)}

    def _with_floor(self, noise, u_fe, fn):
        """The half-window noise, raised to the noise between windows where that was measured."""
        self._half = (noise.displacement * _scale(u_fe), noise.load * float(np.linalg.norm(fn)))
        floor = self._floor()
        if floor is None:
            return noise
        scale, norm = max(_scale(u_fe), 1e-300), max(float(np.linalg.norm(fn)), 1e-300)
        d = max(noise.displacement, floor["displacement_m"] / scale)
        return replace(noise, displacement=d, load=max(noise.load, floor["load_N"] / norm),
                        residual_l2=noise.residual_l2 * d / max(noise.displacement, 1e-300))

    def _noise(self, ff, facets, fn, u_fe, last_factor, wall=None, old_load_noise=None):
        """Sampling noise of both residuals from the two half-window loads (two more
        solves with the factorised structure: cheap against a DEM window)."""
        halves = getattr(ff, "halves", None)
        if halves is None:
            return None
        with self.timers.phase("transfer"):
            f_h = [self.problem.linear_nodal_forces(h, facets) for h in halves]
        with self.timers.phase("fe"):  # a block solve where the structure has one (the linear shell's is
            # bit-identical to a solve each; the nonlinear shell's goes through its tangent: the halves differ
            # from their mean by the noise, its error is of second order in that)
            many = getattr(self.structure, "solve_many", None)
            sols = many(f_h, self_weight=self.s.self_weight, for_noise=True) if many else [
                self.structure.solve(f, self_weight=self.s.self_weight) for f in f_h]
            u_h = [self._wall_part(sol.u) for sol in sols]
        return convergence.half_window_noise(f_h, u_h, fn, u_fe, getattr(ff, "half_samples", None), last_factor,
                                             wall, old_load_noise)

    def _wall_part(self, u):
        """The part of the FE displacement the DEM wall takes (the problem says which; all of
        it by default): the iteration converges on the shape the particles see, not on the
        belt's slide along a periodic axis, which no wall shows."""
        part = getattr(self.problem, "wall_displacement", None)
        return u if part is None else part(u)

    def _bed_normals(self):
        """The wall's node normals towards the bed (the problem's mesh, undeformed: the shape
        changes are small rotations), or None for a problem without a mesh."""
        if not hasattr(self, "_normals"):
            mesh = getattr(self.problem, "mesh", None)
            self._normals = None if mesh is None else upward_node_normals(mesh)
        return self._normals

    def _move_wall(self, u_from, u_to, it):
        """The new shape, in swaps of at most max_jump radii (a jump launches particles)."""
        s, prog, tm = self.s, self.progress, self.timers
        stages = jumps.stages(u_from, u_to, s.radius, s.max_jump, self._bed_normals())
        prog.add_work((len(stages) - 1) * s.swap_relax_time)
        facets = None
        for stage in stages:
            self.n_swaps += 1
            with tm.phase("io"):
                facets = self.problem.wall(stage, f"iteration {it}, swap {self.n_swaps}")
            prog.begin("swap", s.swap_relax_time)
            with tm.phase("dem"):
                self.dem.set_wall(facets, surface_velocity=s.surface_velocity, relax=s.swap_relax_time,
                                  label="swap")
            prog.end()
        return facets

    GROWING = 2  # consecutive growing residuals that stop the loop
    STALLED = 0.8  # a displacement residual above this fraction of the last one has stopped shrinking

    def _diverging(self, history):
        """Stop a coupling iteration whose displacement residual grew in GROWING consecutive
        iterations, each time by more than twice its sampling noise and beyond its bound:
        running on to max_iterations would only move the wall further from a fixed point."""
        if self.s.mode != "two-way" or len(history) < self.GROWING + 2:  # iteration 1's 100 % is no trend
            return
        last = history[-(self.GROWING + 1):]
        # absolute residuals: relative to a growing answer a diverging map can look steady
        r = [h["residual_displacement"] * h["u_scale_m"] for h in last]
        noise = [(h["noise_displacement"] or 0.0) * h["u_scale_m"] for h in last[1:]]
        growing = all(b - a > 2 * n for a, b, n in zip(r, r[1:], noise))
        if growing and last[-1]["residual_displacement"] > last[-1]["bounds"]["displacement"]:
            raise StabilityError(
                f"the coupling iteration diverges: the displacement residual grew in {self.GROWING} consecutive "
                f"iterations ({' -> '.join(f'{1e3 * x:.3g} mm' for x in r)}, iterations "
                f"{last[0]['iteration']}-{last[-1]['iteration']}), each time by more than twice its sampling noise. "
                f"Lower coupling.relaxation_factor (now {self.s.relaxation_factor:g}) or use coupling.relaxation = "
                "'aitken'; a belt at very low tension may need more of dem.relax_time.")

    def _guard(self, entry):
        spill = self.s.spill_fraction_limit
        if spill is not None and entry.get("running_spill_fraction", 0.0) > spill:
            # first: a spilling load also empties the domain, and the lost guard's advice is the wall's
            raise StabilityError(
                f"{entry['outside_width']} particles are falling off the running belt's edges at iteration "
                f"{entry['iteration']}: {100 * entry['running_spill_fraction']:.2f} % of the "
                f"{self.lost_reference} it carried at the start > dem.spill_fraction_limit = {100 * spill:g} % "
                f"({entry['spilled_at_start']} more went over the edges while the bed was poured and started, "
                "before the loop): the belt carries less than the case asks. " + self.s.spill_advice)
        lim = self.s.lost_fraction_limit
        if lim is None or "lost_fraction" not in entry or entry["lost_fraction"] <= lim:
            return
        raise StabilityError(
            f"{entry['behind_wall'] + entry['left_domain']} of {self.lost_reference} particles are behind "
            f"the wall or left the domain after iteration {entry['iteration']} "
            f"({100 * entry['lost_fraction']:.2f} % > dem.lost_fraction_limit = {100 * lim:g} %): reduce "
            "dem.max_jump or dem.timestep, or lengthen dem.relax_time."
            + (f" {entry['outside_width']} particles are falling off the belt's edges now: those that left the domain "
               "may be a load too large for the belt" + (f" ({self.s.load_key})" if self.s.load_key else "") + "."
               if entry.get("outside_width") else ""))


def _worst_relative_error(series: dict) -> tuple[float, str | None]:
    """Largest standard error / |mean| over scalar output series; outputs whose mean is
    below 1e-6 of the largest (an axial load that is zero by construction) are left out."""
    means = {k: abs(float(np.mean(v))) for k, v in series.items() if np.ndim(v) == 1 and len(v) >= 2}
    if not means:
        return 0.0, None
    top = max(means.values())
    worst, name = 0.0, None
    for k, m in means.items():
        if m <= 1e-6 * top:
            continue
        r = statistics.standard_error(series[k]).se / m
        if r > worst:
            worst, name = r, k
    return worst, name
