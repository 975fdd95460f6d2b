"""The pouch conveyor scene: the belt hung by its two edges from roller pairs at stations a pitch
apart, the bulk carried in the pouch it forms, two-way coupled to steady state on a periodic cell
of equal spans; the geometrically nonlinear belt, formed from flat to the hanging belt's closed form
(coupler/baselines/hanging_belt.py) at the design fill.

Modules: schema.py (sections, check), geometry.py (the reference cross-section, the mesh, the edges),
dem.py (particle count, the pour, the DemScene), run.py (the FE structure, the belt under the closed
form's pressure, the coupled run), report.py (edge roller forces, equilibrium, symmetry, depth, sag,
files, the picture). docs/pouch-conveyor.md.
"""
from __future__ import annotations

import math

from ...preflight import budget
from .. import BedOutputs, Scene, deferred
from . import dem, schema


def _choose(path, case, ch):
    from .fidelity import choose

    return choose(path, case, ch)


def estimate(case) -> budget.Estimate:
    p, d, b = case["pouch"], case["dem"], case["belt"]
    sim, windows = budget.coupled_time(case, d["settle_time"] + d["accelerate_time"])
    h = math.sqrt(p["element_size"] * b["width"] / p["n_across"])
    return budget.estimate(case, dem.particle_estimate(case), dem.period(case) * b["width"], h, sim, windows)


RUN, REPORT = f"{__name__}.run", f"{__name__}.report"  # the engines' side: imported when a hook is called

PLUGIN = Scene(kind="pouch_conveyor", doc="a pouch conveyor: the belt hung by its edges from roller pairs at "
                                          "stations, the bulk in the pouch it forms, periodic cell",
               sections=schema.SECTIONS, run=deferred(RUN, "run"), check=schema.check,
               particles=lambda case: case["bulk"], budget=estimate, structure=deferred(RUN, "structure"),
               bed_pressure=dem.bed_pressure, transfer_keys=("bulk", "radius", "pouch"),
               picture=deferred(REPORT, "picture"), choose=_choose, seed_key=("bulk", "seed"), bed_files=deferred(REPORT, "bed_files"),
               target_outputs=r"^(metrics\.roller_N\.s\d+_(left|right)_r\d|metrics\.depth_mid_m)$",
               target_groups=r"^metrics\.roller_N\.(s\d+)_(?:left|right)_r\d$",  # a station's edge rollers
               study_outputs=deferred(REPORT, "study_outputs"), sag_history_key="sag_mid_m",
               bed_outputs=BedOutputs(combined=("metrics",), same_in_every_bed=("fe", "belt_section", "closed_form",
                                                                               "at_rest")),
               load_key="bulk.cross_section",
               spill_advice="Pour less (bulk.cross_section) or hang the edges further apart (pouch.spacing).")
