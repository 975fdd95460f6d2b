"""The seed's static belt test rig (its section 3.1): a section of belt bolted to two end
frames shaped as three-roll idler sets, one frame fixed and the other sliding on the base
frame so that threaded bars pre-tension the belt; loaded with gravel in a CEMA
cross-section (edge clearance, surcharge angle), Perspex screens at the ends.

Model: the belt between the frames (x = 0 fixed frame, x = length sliding frame), its end
sections held in the frames' trough shape (bolted: translations and rotations; the
sliding frame free along x). The pre-tension is a dead load at the sliding frame: in the
linear pre-stressed shell it is the membrane force N0 = T / B; the frame reactions are
that force plus the reactions of the load. No belt speed. The polydisperse bed is poured
between the screens (DEM side walls at x = 0 and x = length) in the amount of the CEMA
cross-section and settles; the empty belt is the FE model alone, the loaded one is coupled
two-way by the shared loop.

Modules: schema.py (sections, check), dem.py (the load, the particles, the DemScene), model.py
(the FE belt between the frames), run.py (the coupled run), report.py (sag, frame reactions,
profiles, the picture).
"""
from __future__ import annotations

from ...case import belt_section
from ...case.sections import COUPLING, DEM, OUTPUT, TRANSFER
from ...preflight import budget
from .. import Scene, deferred
from . import schema
from .dem import material, particle_estimate
from .report import picture, study_outputs

RUN, MODEL = f"{__name__}.run", f"{__name__}.model"  # the engines' side: imported when a hook is called


def estimate(case) -> budget.Estimate:
    sim, windows = budget.coupled_time(case, case["dem"]["settle_time"])
    b = case["belt"]
    return budget.estimate(case, particle_estimate(case), case["rig"]["length"] * b["width"], b["element_size"], sim,
                           windows)


PLUGIN = Scene(kind="test_rig", doc="the seed's static test rig: a belt between two end frames, pre-tensioned, "
                                    "loaded with gravel",
               sections={"rig": schema.RIG, "belt": schema.BELT, "belt_section": belt_section.SECTION,
                         "bulk": schema.BULK, "dem": DEM, "transfer": TRANSFER, "coupling": COUPLING, "output": OUTPUT},
               run=deferred(RUN, "run"), check=schema.check,
               particles=lambda case: {"radius": material(case).radius, **case["bulk"]},
               budget=estimate, structure=deferred(MODEL, "structure"),
               transfer_keys=("bulk", "diameters", "belt"), picture=picture, moved_sections={"gravel": "bulk"},
               resumable=True, study_outputs=study_outputs, sag_history_key="sag_max_m",
               figures=(("deflection_longitudinal.png", "Centre-line deflection against the string value"),))
