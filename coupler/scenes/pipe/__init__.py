"""The pipe conveyor scene: the belt formed into a closed tube with its edges overlapping, held
by hexagonal stations of six rolls, the bulk inside it to a filling ratio, two-way coupled to
steady state on a periodic cell of equal spans.

Modules: schema.py (sections, check), dem.py (particle count, the tube's DemScene),
run.py (the FE structure, the empty belt, the coupled run), report.py (roll forces, equilibrium,
symmetry, ovality, files). The tube's mesh and rolls are geometry.py's (``pipe_mesh``; a case's
tube and the nodes its rolls hold, which run and report both read: mesh.py), the ring's closed
form ring.py's.
"""
from __future__ import annotations

import math

from ...preflight import budget
from .. import BedOutputs, Scene
from . import dem, schema


def estimate(case) -> budget.Estimate:
    p, d, b = case["pipe"], case["dem"], case["belt"]
    sim, windows = budget.coupled_time(case, d["settle_time"] + d["accelerate_time"])
    # the cells of the tube: element_size along it, belt.width / n_circ around it
    h = math.sqrt(p["element_size"] * b["width"] / p["n_circ"])
    return budget.estimate(case, dem.particle_estimate(case), dem.period(case) * b["width"], h, sim, windows)


def _run(case, out, summary, quiet=False, resume=None):
    from .run import run  # the engines' side, imported when a run starts

    return run(case, out, summary, quiet, resume)


def _structure(case):
    from .run import build_model

    pm, model = build_model(case)
    return pm.mesh, model


def _picture(case, summary, out):
    from .report import picture

    return picture(case, summary, out)


def _choose(path, case, ch):
    from .fidelity import choose

    return choose(path, case, ch)


def _study_outputs(summary):
    from .report import study_outputs

    return study_outputs(summary)


def _bed_files(case, summary):
    from .report import bed_files

    return bed_files(case, summary)


PLUGIN = Scene(kind="pipe_conveyor", doc="a pipe conveyor: the belt formed into a tube over hexagonal six-roll "
                                         "stations, the bulk inside, periodic cell",
               sections=schema.SECTIONS, run=_run, check=schema.check, particles=lambda case: case["bulk"],
               budget=estimate, structure=_structure, bed_pressure=dem.bed_pressure,
               transfer_keys=("bulk", "radius", "pipe"), picture=_picture, seed_key=("bulk", "seed"),
               bed_files=_bed_files, choose=_choose,
               target_outputs=r"^(metrics\.roll_contact_N\.s\d+_r\d+|metrics\.sag_mid_m)$",
               target_groups=r"^metrics\.roll_contact_N\.(s\d+)_r\d+$",  # a station's rolls
               resumable=True,
               study_outputs=_study_outputs, sag_history_key="sag_mid_m",
               # a multi-bed run's mean: the metrics; the FE model and the belt the same in every bed; the membrane
               # forces of the bed with the least
               bed_outputs=BedOutputs(combined=("metrics",), same_in_every_bed=("mode", "fe", "belt_section"),
                                      least=(("metrics.membrane_forces", "n_min_N_per_m"),)))
