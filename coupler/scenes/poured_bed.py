"""The run of a scene whose bed is poured in passes into a shell it rides in, then runs at the belt's
speed along x (the pipe's and the pouch's): the DEM's opening entries, the pour and settling (or a
resume from a checkpoint), the belt start, the shared coupling loop, the error bars of the last
window, and the result files every such shell writes. Each scene brings its FE model, wall problem,
outputs and words."""
from __future__ import annotations

from pathlib import Path
from typing import Callable

from adapters.interfaces import rayleigh_time

from ..progress import Progress
from ..reports.outputs import ParticleField, ShellField, StructureField, WallField
from ..run import dem_timing
from ..run.timing import Timers
from ..statistics import uncertainty
from .common import (SceneCheckpoints, close_dem, history_reporter, load_tables, loop_settings, record_loop, run_loop_on_bed,
                     settled_dem)
from .bed_fidelity import MAX_ITERATIONS, independent_beds, timestep_and_swaps, windows

SAMPLES_PER_WINDOW = 10  # each sample one FE solve for the error bars (a contact or Newton solve, not a cheap one)


def start(case, scene, n_particles: int, period: float, quiet: bool = False):
    """(timers, loop settings, progress, summary['dem']'s opening entries, Rayleigh time [s]): a moving bed,
    whose kinetic energy must be steady too."""
    b, m, d = case["belt"], case["bulk"], case["dem"]
    settings = loop_settings(case, m["radius"], self_weight=True, surface_velocity=(b["speed"], 0.0, 0.0),
                             steady_signals=("load", "kinetic_energy"))
    prog = Progress(d["settle_time"] + d["accelerate_time"] + settings.work(), quiet=quiet)
    t_r = rayleigh_time(m["radius"], m["density"], m["youngs_modulus"], m["poisson_ratio"])
    dem = {"timestep_s": d["timestep"], "rayleigh_time_s": t_r, "timestep_over_rayleigh": d["timestep"] / t_r,
           "particles_requested": n_particles, "periodic_length_m": period, "fill_passes": d["fill_passes"],
           "fill_pass_time_s": scene.fill_pass_time}
    return Timers(), settings, prog, dem, t_r


def couple(case, out: Path, summary: dict, problem, scene, model, timers, settings, prog, wall0, n_particles: int,
           inserted: Callable, shortfall: Callable, started: tuple, flat: Callable, resume: dict | None = None):
    """Pour and settle the bed (or resume it), start the belt, run the loop, and the error bars through the same
    chain as the mean: (loop result, final particles, standard errors). ``inserted(n)``: summary['dem']'s entries
    of n particles inserted; ``shortfall(n)``: the warning where the pours put in fewer than 99 % of those asked;
    ``started``: the summary['dem'] keys a resume keeps; ``flat(solution)``: the scalar outputs per sample."""
    d = case["dem"]
    warnings = summary.setdefault("warnings", [])
    on_iteration = history_reporter(summary, out, timers, prog)
    ckpt = SceneCheckpoints(case, out, timers, resume)
    if resume is None:
        dem, facets = settled_dem(case, problem, scene, out, prog, timers, wall0), wall0
    else:
        dem, facets = ckpt.resumed_dem(case, problem, scene, out, prog, wall0, settings.surface_velocity)
    try:
        if resume is None:
            with timers.phase("dem"):
                prog.begin("belt start", d["accelerate_time"])
                dem.set_wall(wall0, surface_velocity=settings.surface_velocity, relax=d["accelerate_time"],
                             label="belt start")
                prog.end()
            summary["dem"].update({"particles_inserted": dem.inserted, "particles_at_start": dem.atoms,
                                   **inserted(dem.inserted)})
            if dem.inserted < 0.99 * n_particles:
                warnings.append(shortfall(dem.inserted))
                prog.say("WARNING: " + warnings[-1])
        res = run_loop_on_bed(problem, dem, model, settings, timers, prog, on_iteration, ckpt, summary, started, facets)
        with timers.phase("io"):
            parts = dem.particles("final")
    finally:
        close_dem(dem, timers)
        dem_timing.record(dem, summary, prog)
    record_loop(summary, res, case["coupling"]["mode"])
    summary["dem"]["wall_seam_closed_m"] = problem.seam_closed_m
    with timers.phase("fe"):
        series = uncertainty.per_sample(problem, model, res.facet_forces, res.facets, True, flat)
    for w in res.warnings:
        warnings.append(w)
        prog.say("WARNING: " + w)
    return res, parts, uncertainty.standard_errors(series)


def shell_files(case, mesh, model, res, parts) -> list:
    """The files of every such run: the bulk's load (nodal_forces.csv, element_loads.csv) and, with output.vtk, the belt
    (XDMF and VTU), the wall's traction and the particles for ParaView."""
    files = load_tables(mesh, res)
    if case["output"]["vtk"]:
        files += [StructureField("belt.xdmf", model, res.solution), ShellField("belt.vtu", mesh, res.solution.u),
                  WallField("belt_traction.vtu", res.facets, res.facet_forces.mean), ParticleField("particles.vtu", parts)]
    return files


def choose(ch, case, pass_time: float, period: float, fall: str, outputs: str, two_way: str) -> None:
    """What case.fidelity = 'auto' chooses for such a scene: the measured rules of the DEM bed
    (coupler/scenes/bed_fidelity.py: the time step, the swaps, the windows from one transit of the
    periodic cell, independent beds until ``outputs`` meet the target error), the pours ``pass_time`` [s]
    apart (1.5 x the ``fall``), then twice that fall to settle, ten samples a window, two-way coupling
    (``two_way``: why) and room for the noise's iterations."""
    b, m, d = case["belt"], case["bulk"], case["dem"]
    dt = timestep_and_swaps(ch, case, m["radius"])
    t_fall = pass_time / 1.5
    ch.set("dem.settle_time", round(d["fill_passes"] * pass_time + 2.0 * t_fall, 2),
           f"{d['fill_passes']} pours {pass_time:.2f} s apart (1.5 x the fall {t_fall:.2f} s {fall}), then twice that "
           "fall to settle; the steady-state test discards windows still in the transient")
    v = b["speed"]
    windows(ch, case, dt, period / v if v > 0 else None, SAMPLES_PER_WINDOW, outputs)
    independent_beds(ch, case, outputs)
    ch.set("coupling.mode", "two-way", two_way)
    ch.set("coupling.max_iterations", MAX_ITERATIONS,
           "room for the iterations the noise drives (the conveyor's geometries needed 1-4); the loop ends as soon "
           "as shape and load are steady within their noise")
