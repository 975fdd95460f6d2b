"""The seed's conveyor scene (its section 3.1): a troughed belt over three-roll idler
stations carrying a steady stream of bulk material, two-way coupled to steady state.

Why a periodic cell: the transport direction x is periodic over `spans` pitches, the
stations sit at x = 0, a, ..., spans*a (the first and last are one station), and the belt
wall carries the belt speed as its surface velocity. Every particle then rides the belt
through idler after idler, the load reaches its steady state without an inflow
transient, and no particle is spent on a feeder or a discharge. The FE belt is the
symmetric cell of an endless chain of equal spans: at the end stations its slope is
fixed by mirror symmetry.

Steps: mesh the belt -> carrying surface (mid-surface + thickness/2) as the DEM wall ->
pour the load cross-section's particles between skirts, settle them on the resting belt
-> start the belt -> the shared coupling loop (coupler/coupling/fixed_point.py) ->
report (report.py): bearing loads, equilibrium, sag, profiles.

Modules: schema.py (sections, check), dem.py (particle count, the DemScene, the bed pressure),
model.py (the FE belt: supports, periodic ties, the shell models' sag ranges), run.py (the coupled
run), report.py (bearing loads, sag, files, the picture), fidelity.py ('auto'); the conveyor's own:
beds.py (the bed library's beds), load.py (the pour topped up to the load), membrane.py (the membrane
force along the belt and its wrinkling), energy.py and resistance.py (the main resistance and its
words), page.py (report.html's tables and charts, what independent beds combine), route.py (what a
route reads of a cell, the return strand by the FE belt alone).
"""
from __future__ import annotations

import math

from ...case import belt_section
from ...case.sections import OUTPUT, TRANSFER
from ...preflight import budget
from .. import RouteCell, Scene, deferred
from . import page, route, schema
from .dem import bed_pressure
from .report import bearing_files, picture, study_outputs

RUN, MODEL = f"{__name__}.run", f"{__name__}.model"  # the engines' side: imported when a hook is called


def estimate(case) -> budget.Estimate:
    b, d = case["belt"], case["dem"]
    sim, windows = budget.coupled_time(case, d["settle_time"] + d["accelerate_time"])
    m = case["bulk"]
    n = m["cross_section"] * b["pitch"] * b["spans"] * m["bulk_density"] / m["density"] / (4.0 / 3.0 * math.pi
                                                                                        * m["radius"] ** 3)
    return budget.estimate(case, n, b["pitch"] * b["spans"] * b["width"], b["element_size"], sim, windows)


def _choose(path, case, ch):
    from .fidelity import choose
    from .model import build_model

    return choose(path, case, ch, build_model)


def _return_strand(case, pitch, tensions, workdir=None):
    from .model import build_model

    return route.return_strand(case, pitch, tensions, build_model, workdir)


PLUGIN = Scene(kind="conveyor", doc="a troughed belt over three-roll idler stations, periodic cell",
               sections={"belt": schema.BELT, "belt_section": belt_section.SECTION, "bulk": schema.BULK,
                         "dem": schema.CONVEYOR_DEM, "transfer": TRANSFER, "coupling": schema.CONVEYOR_COUPLING,
                         "output": OUTPUT},
               run=deferred(RUN, "run"), resumable=True, structure=deferred(MODEL, "structure"),
               check=schema.check, particles=lambda case: case["bulk"],
               budget=estimate, precheck=schema.check_inputs, choose=_choose,
               bed_pressure=bed_pressure, transfer_keys=("bulk", "radius", "belt"), seed_key=("bulk", "seed"),
               picture=picture, bed_files=bearing_files, study_outputs=study_outputs,
               report_tables=page.report_tables, charts=page.charts, figures=page.FIGURES,
               sag_history_key="sag_mid_m", bed_outputs=page.BED_OUTPUTS, load_key="bulk.cross_section",
               route_cell=RouteCell(route.CARRY_NAMES, route.carrying, route.load_per_metre, route.mismatches,
                                    _return_strand),
               spill_advice="Reduce bulk.cross_section, pour it narrower (bulk.fill_width) or widen the belt (belt.width).",
               # the bearing loads' radial components, the sag, the flexure resistance (the axial loads are zero
               # by construction)
               target_outputs=r"^(bearing_loads_middle_station_N\.Fr\w+|metrics\.sag_mid_span_m|"
                              r"flexure_resistance\.resistance_N)$",
               target_groups=r"^bearing_loads_middle_station_N\.(F)r\w+$")  # the idler set's bearings
