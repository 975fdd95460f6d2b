"""The case keys the belt scenes share: the particle keys of [bulk] (the conveyor's, the pipe's, the rig's),
and of a moving bed (the conveyor's, the pipe's) the [dem] keys case.fidelity = 'auto' chooses
(bed_fidelity.py) when the case leaves them out and the belt start's time."""
from __future__ import annotations

from ..case.schema import Key
from ..case.sections import MAX_MODULUS, MAX_SIM_TIME, SEED_DOC

# [bulk]'s keys of the particles, in the order a scene's section lists them
PARTICLE = {
    "radius": Key(float, "particle radius", unit="m", gt=0.0, max=0.2, auto=True),
    "density": Key(float, "particle (solid) density", unit="kg/m^3", gt=0.0, max=30000.0),
    "bulk_density": Key(float, "bulk density the load cross-section is filled to", unit="kg/m^3", gt=0.0,
                        max=30000.0),
    "youngs_modulus": Key(float, "particle Young's modulus (DEM-reduced)", unit="Pa", gt=0.0, max=MAX_MODULUS),
    "poisson_ratio": Key(float, "particle Poisson's ratio", min=0.0, max=0.49),
    "restitution": Key(float, "coefficient of restitution", gt=0.0, max=1.0),
    "friction": Key(float, "particle-particle sliding friction", min=0.0, max=2.0),
    "belt_friction": Key(float, "particle-belt sliding friction", min=0.0, max=2.0),
    "rolling_friction": Key(float, "rolling friction (model cdt); 0 = none", default=0.0, min=0.0, max=1.0),
    "seed": Key(int, SEED_DOC, default=15485863, min=10001),
}

# [dem]'s keys that auto chooses
AUTO_DEM = ("timestep", "settle_time", "average_time", "sample_interval", "target_error", "max_average_time", "beds",
            "max_beds",
            "max_jump", "relax_time")
ACCELERATE_TIME = Key(float, "time with the belt moving before the first window", unit="s", gt=0.0,
                      max=MAX_SIM_TIME, auto=True)
