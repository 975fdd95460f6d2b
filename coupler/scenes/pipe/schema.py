"""The pipe conveyor's case sections and the rules that tie their keys together.

[belt] holds the belt's own properties under the conveyor's names (coupler/case/data.py derives
the belt's section and thickness from [belt] and [belt_section]); [pipe] the formed tube and its
hexagonal idler stations; [bulk] the belt scenes' particle keys (coupler/scenes/bed_keys.py) plus the
filling ratio.

Geometry behind the roll rules (D the pipe's inner diameter, the carrying face's; t the belt
thickness; the mid-surface on D/2 + t/2; rho = D/2 + t the radius at which the rolls touch the
single layer's outer face): the six rolls of a station lie along the sides of the regular hexagon
circumscribing that circle, side s = 2 rho / sqrt(3) = (D + 2 t) / sqrt(3), each centred on its
tangent point. Two adjacent
roll axes (coplanar, at distance rho + R_roll from the pipe axis) meet at 120 degrees at a
corner of the larger hexagon, (rho + R_roll) / sqrt(3) from each tangent point; a roll of length
l ends (rho + R_roll) / sqrt(3) - l / 2 from that corner, and the two rolls' outlines (rectangles
2 R_roll wide in the station plane) stay apart while that is at least R_roll / sqrt(3):
l <= 2 rho / sqrt(3) = s, whatever the roll diameter. Rolls longer than the side collide (real
stations then stagger them in two planes, which this scene does not model).
"""
from __future__ import annotations

import math
from dataclasses import replace

from ...case import belt_section
from ...case.data import derived
from ...case.schema import Key, Section
from ...case.sections import (COUPLING, DEM, MAX_ELEMENT, MAX_LAYER, MAX_SIM_TIME, MAX_TENSION, MIN_LAYER, OUTPUT,
                              TRANSFER, check_layer, check_seed, check_windows)
from ...errors import CaseError
from ..bed_keys import ACCELERATE_TIME, AUTO_DEM, PARTICLE

# Design ranges of pipe conveyors (the manufacturers' rules that Zamiralova & Lodewijks, Bulk Solids
# Handling 2014-2015, quote): belt width about 3.2-4 x the pipe diameter, filling 60-75 % of the
# cross-section, the pipe at least 3 x the largest lump.
LUMP_FACTOR = 3.0  # D >= 3 x the largest lump (particle diameter)
MIN_ROLL_SHARE = 0.5  # a roll covers at least half its hexagon side (see roll_rule)
MIN_OVERLAP_ELEMENTS = 2  # elements across the overlap: the two layers' nodes must pair up

BELT = Section("The belt: width, thickness, self-weight, pre-tension and speed; its stiffness is [belt_section].", {
    "width": Key(float, "belt width B (flat): the mid-surface's circumference pi (D + t) plus the overlap; "
                 "between pi (D + t) and 2 pi (D + t), D = pipe.diameter, t the belt thickness", unit="m", gt=0.0,
                 max=3.0),
    "thickness": Key(float, "belt thickness (the DEM wall, the carrying surface, sits thickness/2 inside the "
                     "mid-surface, on the pipe's inner diameter); for a steel_cord or fabric [belt_section] it follows from the construction and "
                     "may be left out", unit="m", default=None, gt=0.0, max=0.1),
    "mass_per_area": Key(float, "belt mass per area (self-weight)", unit="kg/m^2", gt=0.0, max=200.0),
    "tension": Key(float, "belt pre-tension T (take-up force): the membrane prestress T / B along the pipe",
                   unit="N", gt=0.0, max=MAX_TENSION),
    # pipe conveyors run at 2-5 m/s; 10 m/s is past any of them
    "speed": Key(float, "belt speed (surface velocity of the DEM wall along the pipe)", unit="m/s", min=0.0,
                 max=10.0),
})

PIPE = Section("The pipe: the belt formed into a tube of diameter D with its edges overlapping, a periodic cell "
               "of `spans` spans between stations of six rolls on a hexagon.", {
    # pipe conveyors are built from about 100 to 850 mm diameter
    "diameter": Key(float, "pipe diameter D: the inner diameter of the formed belt (its carrying face, the free "
                    "cross-section the bulk fills, as catalogues name pipe sizes)", unit="m", min=0.05, max=1.0),
    "pitch": Key(float, "station pitch a (stations at x = 0, a, ..., spans a)", unit="m", gt=0.0, max=10.0),
    "spans": Key(int, "spans in the periodic cell (the report's middle station is x = (spans // 2) a, so at "
                 "least 2)", default=2, min=2, max=24),
    "roll_diameter": Key(float, "roll diameter (the rolls' outline: the collision rule, the picture)", unit="m",
                         default=0.108, min=0.05, max=0.3),
    "roll_length": Key(float, "roll length l: at most the hexagon side (D + 2 t) / sqrt(3) (longer rolls of one "
                       "station plane collide) and at least half of it", unit="m", gt=0.0, max=1.0),
    "hexagon_offset_deg": Key(float, "rotation of the hexagon about the pipe axis from the position with a roll "
                              "at the bottom (the hexagon repeats every 60 degrees)", unit="degree", default=0.0,
                              min=-30.0, max=30.0),
    "element_size": Key(float, "FE element size along the pipe in the spans", unit="m", gt=0.0, max=MAX_ELEMENT),
    "station_layer": Key(float, "length of the refined layer at each station (4 elements; at least half "
                         "pipe.element_size)", unit="m", min=MIN_LAYER, max=MAX_LAYER),
    "n_circ": Key(int, "FE elements round the circumference (arc pi (D + t) / n_circ each; the overlap adds its own "
                  "at that size)", min=12, max=400),
    "overlap_model": Key(str, "the two layers of the overlap: 'sliding' (normal contact, the layers free to slide "
                         "on each other) or 'welded' (bonded)", default="sliding", choices=("sliding", "welded")),
    # rubber on steel: DIN 22101's values span 0.1 (wet, dirty) to 0.35-0.4 (dry)
    "roll_friction": Key(float, "belt-roll friction coefficient along each roll's axis: 0 for the running belt "
                         "(a roll takes an axial force only through lateral creep, i.e. while the pipe turns: "
                         "frictionless rolls, the turn held at one node whose moment is reported); > 0 Coulomb "
                         "friction of a belt at rest (the rolls hold the turn; the formed state then depends on the "
                         "loading path)", default=0.0, min=0.0, max=2.0),
})

# The belt scenes' particle keys (fidelity 'auto' chooses none here).
BULK = Section("The bulk: monodisperse spheres filling the pipe's inner cross-section to a filling ratio.", {
    **{k: replace(v, auto=False) for k, v in PARTICLE.items()},
    "bulk_density": replace(PARTICLE["bulk_density"], doc="bulk density of the bed at rest (the mass "
                            "a filling ratio holds)"),
    "fill_ratio": Key(float, "filling ratio: the bulk's share of the pipe's inner cross-section pi D^2 / 4 "
                      "at bulk.bulk_density (pipe conveyors are designed for 0.6-0.75)", default=0.75, gt=0.0,
                      max=1.0),
})

# case.fidelity = 'auto' chooses these (coupler/scenes/pipe/fidelity.py); the particle size and the mesh it does not
PIPE_DEM = Section(DEM.doc, {
    **{k: replace(v, auto=True) if k in AUTO_DEM else v for k, v in DEM.keys.items()},
    "accelerate_time": ACCELERATE_TIME,
    "fill_passes": Key(int, "insertion passes: random insertion fills a region to a solid fraction of about 0.3, "
                       "less than a full pipe holds; each further pass tops the bed up where settling freed room",
                       default=4, min=1, max=50),
})

PIPE_COUPLING = Section(COUPLING.doc, {k: replace(v, auto=k in ("mode", "max_iterations"))
                                       for k, v in COUPLING.keys.items()})

SECTIONS = {"belt": BELT, "pipe": PIPE, "belt_section": belt_section.SECTION, "bulk": BULK, "dem": PIPE_DEM,
            "transfer": TRANSFER, "coupling": PIPE_COUPLING, "output": OUTPUT}


def thickness(case) -> float:
    return derived(case).belt_thickness


def hexagon_side(diameter: float, t: float) -> float:
    """Side of the hexagon circumscribing the single layer's outer face (radius D/2 + t), m."""
    return (diameter + 2.0 * t) / math.sqrt(3.0)


def circumference(case) -> float:
    """The mid-surface's circumference pi (D + t), m."""
    return math.pi * (case["pipe"]["diameter"] + thickness(case))


def overlap_width(case) -> float:
    """Arc length of the two belt edges lying on each other (m, about): the width beyond the circumference."""
    return case["belt"]["width"] - circumference(case)


def check(path, c):
    """Rules that tie this scene's keys together (the schema checks keys one at a time)."""
    b, p, m = c["belt"], c["pipe"], c["bulk"]
    check_seed(path, "bulk.seed", m["seed"])
    check_windows(path, c["dem"])
    belt_section.check(path, c["belt_section"], b)  # a construction's thickness: derived(case).belt_thickness
    t, D = thickness(c), p["diameter"]
    if t >= D / 4:
        raise CaseError(path, "belt.thickness", t, f"less than a quarter of pipe.diameter ({D / 4:g} m)",
                        "a belt too thick to be formed into this pipe")
    circ = circumference(c)
    if not circ < b["width"] < 2 * circ:
        what = ("no overlap: the edges would not meet" if b["width"] <= circ else
                "an overlap longer than the circumference: the belt would wrap twice")
        raise CaseError(path, "belt.width", b["width"], f"between pi (D + t) = {circ:.4g} m and 2 pi (D + t) = "
                        f"{2 * circ:.4g} m for pipe.diameter D = {D:g} m and the belt thickness t = {t:g} m (the width "
                        f"beyond the mid-surface's circumference is the overlap; pipe conveyors use 3.2-4 D, "
                        f"{3.2 * D:.3g}-{4 * D:.3g} m)", what)
    ov, h_circ = overlap_width(c), circ / p["n_circ"]
    if ov < MIN_OVERLAP_ELEMENTS * h_circ:
        raise CaseError(path, "pipe.n_circ", p["n_circ"], f"at least {math.ceil(MIN_OVERLAP_ELEMENTS * circ / ov)} "
                        f"so that {MIN_OVERLAP_ELEMENTS} elements ({circ:.4g} m / n_circ each) span the "
                        f"{1e3 * ov:.0f} mm overlap (its two layers are tied node to node)",
                        "too few elements across the overlap")
    s = hexagon_side(D, t)
    lo, hi = MIN_ROLL_SHARE * s, s
    if not lo <= p["roll_length"] <= hi:
        why = ("rolls longer than the hexagon side: two neighbours in one station plane collide near the hexagon's "
               "corner" if p["roll_length"] > hi else "rolls too short to close the hexagon around the pipe")
        raise CaseError(path, "pipe.roll_length", p["roll_length"],
                        f"between {lo:.4g} m and {hi:.4g} m: at most the side s = (D + 2 t) / sqrt(3) = {s:.4g} m of "
                        "the hexagon circumscribing the belt's outer face (two adjacent rolls of one plane then stay "
                        f"apart whatever their diameter) and at least {MIN_ROLL_SHARE:g} s, so that the rolls "
                        "enclose the pipe with a gap of at most half a side at each corner", why)
    if p["element_size"] > p["pitch"] / 4:
        raise CaseError(path, "pipe.element_size", p["element_size"], f"at most a quarter of the pitch "
                        f"({p['pitch'] / 4:g} m)")
    if 2 * p["station_layer"] >= p["pitch"]:
        raise CaseError(path, "pipe.station_layer", p["station_layer"], f"less than half the pitch ({p['pitch'] / 2:g} m)")
    check_layer(path, "pipe.station_layer", p["station_layer"], "pipe.element_size", p["element_size"])
    d_lump = 2 * m["radius"]
    if LUMP_FACTOR * d_lump > D:
        raise CaseError(path, "bulk.radius", m["radius"], f"at most D / {2 * LUMP_FACTOR:g} = "
                        f"{D / (2 * LUMP_FACTOR):.4g} m: the pipe's inner diameter at least {LUMP_FACTOR:g} x the "
                        "largest lump (the pipe-conveyor design rule)", "particles too large for the pipe")
    if m["bulk_density"] >= m["density"]:
        raise CaseError(path, "bulk.bulk_density", m["bulk_density"],
                        f"less than the particle density {m['density']:g} kg/m^3")
    from .dem import pass_time

    d, tp = c["dem"], pass_time(c)
    if d["settle_time"] < (d["fill_passes"] + 1) * tp:
        raise CaseError(path, "dem.settle_time", d["settle_time"], f"at least (dem.fill_passes + 1) x {tp:.3g} s = "
                        f"{(d['fill_passes'] + 1) * tp:.3g} s: each pour settles 1.5 x the free fall across the pipe, "
                        "sqrt(2 D / g), before the next, and the last one as long")
    solid = m["fill_ratio"] * m["bulk_density"] / m["density"]
    if solid > RANDOM_CLOSE_PACKING:
        raise CaseError(path, "bulk.fill_ratio", m["fill_ratio"], f"at most {RANDOM_CLOSE_PACKING / solid * m['fill_ratio']:.3g} "
                        f"with this bulk density: fill_ratio x bulk_density / density = {solid:.3g} of the pipe "
                        f"would be solid, more than spheres pack ({RANDOM_CLOSE_PACKING:g}, random close packing)",
                        "more bulk than the pipe holds")


RANDOM_CLOSE_PACKING = 0.64  # solid fraction of monodisperse spheres at random close packing
