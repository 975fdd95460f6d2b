"""The test rig's case sections ([rig]: the length between the end frames and the profile stations;
[belt]: the belt and the frames' idler sets; [bulk]: the polydisperse gravel of a CEMA load
cross-section) and the rules that tie their keys together."""
from __future__ import annotations

import math

from ...case import belt_section
from ...case.schema import Key, Section
from ...case.sections import (MAX_CENTRE_ROLL, MAX_ELEMENT, MAX_LAYER, MAX_ROLL_GAP, MAX_TENSION, MIN_BELT_WIDTH,
    MIN_LAYER, check_layer, check_seed, check_windows)
from ...errors import CaseError
from ..bed_keys import PARTICLE
from .dem import centre_flat, load_cross_section

# The keys the rig shares with the conveyor carry the conveyor's names (belt.*): they moved out of [rig].
MOVED_TO_BELT = {"tension": "belt.tension", "troughing_angle_deg": "belt.troughing_angle_deg",
                 "centre_roll": "belt.centre_roll", "roll_gap": "belt.roll_gap", "element_size": "belt.element_size",
                 "frame_layer": "belt.idler_layer", "cell_type": "belt.cell_type"}

RIG = Section("The test rig: the belt between a fixed and a sliding end frame, both shaped as three-roll "
              "idler sets (the seed's section 3.1; the paper gives no length).", {
                  "length": Key(float, "distance between the end frames", unit="m", gt=0.0, max=10.0),
                  "profile_stations": Key(list, "x of the reported cross-section profiles (named I, II, ...)",
                                          item=float, default=[], min=0.0, max=10.0),  # inside rig.length
              }, moved=MOVED_TO_BELT)

BELT = Section("The belt and the frames' idler sets: width, thickness, self-weight, pre-tension, trough and "
               "mesh; its stiffness is [belt_section].", {
    "width": Key(float, "belt width B", unit="m", min=MIN_BELT_WIDTH, max=3.0),
    "thickness": Key(float, "belt thickness (the DEM wall sits at +thickness/2); a steel_cord or fabric "
                     "[belt_section] gives it", unit="m", default=None, gt=0.0, max=0.1),
    "mass_per_area": Key(float, "belt mass per area (self-weight)", unit="kg/m^2", gt=0.0, max=200.0),
    "tension": Key(float, "pre-tension T applied at the sliding frame", unit="N", gt=0.0, max=MAX_TENSION),
    "troughing_angle_deg": Key(float, "troughing angle of the frames", unit="degree", min=0.0, max=60.0),
    "centre_roll": Key(float, "centre roll length of the frames (wing rolls the same)", unit="m", gt=0.0,
                       max=MAX_CENTRE_ROLL),
    "roll_gap": Key(float, "gap between centre and wing roll", unit="m", default=0.01, min=0.0, max=MAX_ROLL_GAP),
    "element_size": Key(float, "FE element size away from the frames", unit="m", gt=0.0, max=MAX_ELEMENT),
    "idler_layer": Key(float, "length of the refined layer at each end frame, an idler set (4 elements; at "
                       "least half belt.element_size)", unit="m", min=MIN_LAYER, max=MAX_LAYER),
    "cell_type": Key(str, "FE element type", default="quad9", choices=("triangle6", "quad9")),
})

BULK = Section("The bulk: a polydisperse gravel bed in the amount of a CEMA load cross-section.", {
    # 0.4 m: the conveyor scene's largest particle (bulk.radius <= 0.2 m)
    "diameters": Key(list, "particle diameters of the size classes", item=float, unit="m", gt=0.0, max=0.4),
    "mass_fractions": Key(list, "mass fraction of each size class (sum 1)", item=float, min=0.0, max=1.0),
    "density": PARTICLE["density"],
    "bulk_density": Key(float, "bulk density of the load cross-section", unit="kg/m^3", gt=0.0, max=30000.0),
    "edge_clearance": Key(float, "CEMA edge clearance, along the belt from each edge", unit="m", min=0.0,
                          max=1.5),  # half the widest belt
    "surcharge_angle_deg": Key(float, "CEMA surcharge angle", unit="degree", min=0.0, max=45.0),
    **{k: PARTICLE[k] for k in ("youngs_modulus", "poisson_ratio", "restitution", "friction", "belt_friction")},
    "screen_friction": Key(float, "particle-screen (Perspex) friction", min=0.0, max=2.0),
    **{k: PARTICLE[k] for k in ("rolling_friction", "seed")},
})


def check(path, c):
    r, b, g = c["rig"], c["belt"], c["bulk"]
    check_seed(path, "bulk.seed", g["seed"])
    check_windows(path, c["dem"])
    belt_section.check(path, c["belt_section"], b)  # a construction's thickness: derived(case).belt_thickness
    if b["element_size"] > min(r["length"], b["width"]) / 4:
        raise CaseError(path, "belt.element_size", b["element_size"],
                        f"at most a quarter of length and width ({min(r['length'], b['width']) / 4:g} m)")
    if 2 * b["idler_layer"] >= r["length"]:
        raise CaseError(path, "belt.idler_layer", b["idler_layer"], f"less than half the length ({r['length'] / 2:g} m)")
    check_layer(path, "belt.idler_layer", b["idler_layer"], "belt.element_size", b["element_size"])
    # named as the conveyor's (coupler/scenes/conveyor/schema.py check_inputs): the roll unless the wider gap is at fault
    if b["centre_roll"] + min(b["roll_gap"], BELT.keys["roll_gap"].default) >= b["width"]:
        raise CaseError(path, "belt.centre_roll", b["centre_roll"], f"less than the belt width {b['width']:g} m "
                        f"minus the roll gap ({b['width'] - b['roll_gap']:g} m)")
    if centre_flat(b) >= b["width"]:
        raise CaseError(path, "belt.roll_gap", b["roll_gap"], f"less than belt.width - belt.centre_roll = "
                        f"{b['width'] - b['centre_roll']:g} m")
    for x in r["profile_stations"]:
        if not 0.0 < x < r["length"]:
            raise CaseError(path, "rig.profile_stations", x, f"between 0 and the rig length {r['length']:g} m")
    n, f = len(g["diameters"]), g["mass_fractions"]
    if n == 0 or n > 8 or len(f) != n:
        raise CaseError(path, "bulk.mass_fractions", f, f"one fraction per diameter ({n} given, at most 8 classes)")
    if any(d <= 0 or not math.isfinite(d) for d in g["diameters"]):
        raise CaseError(path, "bulk.diameters", g["diameters"], "positive, finite diameters")
    if any(x < 0 or not math.isfinite(x) for x in f) or abs(sum(f) - 1.0) > 1e-6:
        raise CaseError(path, "bulk.mass_fractions", f, "non-negative fractions that sum to 1")
    if g["bulk_density"] >= g["density"]:
        raise CaseError(path, "bulk.bulk_density", g["bulk_density"], f"less than the particle density {g['density']:g}")
    try:
        cs = load_cross_section(c)
    except ValueError:
        raise CaseError(path, "bulk.edge_clearance", g["edge_clearance"],
                        f"less than half the wing length beside the centre "
                        f"({(b['width'] - centre_flat(b)) / 2:g} m)", "a clearance that leaves no load") from None
    if max(g["diameters"]) > cs["depth_m"] + cs["chord_m"] / 4:
        raise CaseError(path, "bulk.diameters", max(g["diameters"]), "particles that fit the loaded trough "
                        f"(depth {cs['depth_m']:.3f} m)")

