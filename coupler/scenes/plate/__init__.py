"""The seed's numerical validation (its section 3): a plate on two line supports under a
settled particle bed, against the same FE model under the equivalent uniform pressure
and against the closed form. The case kind is ``plate_validation``.

Modules: schema.py (sections, check), dem.py (the bed's DemScene, the bed pressure), model.py (the
line supports, the closed form), run.py (per element type the coupled run), report.py (the
comparison, plots, picture, study outputs, report.html's table).
"""
from __future__ import annotations

import numpy as np

from ...case.sections import COUPLING, DEM, OUTPUT, TRANSFER
from ...preflight import budget
from .. import Scene, deferred
from . import schema
from .dem import bed_pressure
from .report import history_of, picture, report_tables, study_outputs

RUN = f"{__name__}.run"  # the engines' side: imported when a run starts


def estimate(case) -> budget.Estimate:
    p, m = case["plate"], case["bulk"]
    contact = 1 + int(case["transfer"]["method"] == "contact") + int("contact" in case["transfer"]["compare"])
    sim, windows = budget.coupled_time(case, case["dem"]["settle_time"], max(1, len(p["cell_types"])), contact)
    n = m["fill_fraction"] * p["length"] * p["width"] * m["fill_height"] / (4.0 / 3.0 * np.pi * m["radius"] ** 3)
    return budget.estimate(case, n, p["length"] * p["width"], p["element_size"], sim, windows)


PLUGIN = Scene(kind="plate_validation", doc="a plate on two line supports under a settled particle bed",
               sections={"plate": schema.PLATE, "bulk": schema.BULK, "dem": DEM, "transfer": TRANSFER,
                         "coupling": COUPLING, "output": OUTPUT},
               run=deferred(RUN, "run"), check=schema.check, budget=estimate, bed_pressure=bed_pressure,
               transfer_keys=("bulk", "radius", "plate"), picture=picture, moved_sections={"particles": "bulk"},
               resumable=True, study_outputs=study_outputs, report_tables=report_tables, history_of=history_of,
               figures=tuple((f"deflection_{ct}.png", f"Deflection line, {ct} elements") for ct in ("triangle6", "quad9")))
