"""The conveyor's case sections and the rules that tie their keys together: [belt] (the belt and its
three-roll idler stations over a periodic cell of `spans` spans), [bulk] (the load cross-section's
monodisperse spheres), the conveyor's [dem] (the belt start, the bed library) and [coupling]."""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from ...baselines import analytic
from ...case import belt_section
from ...case.schema import AUTO, Key, Section
from ...case.sections import (COUPLING, DEM, MAX_CENTRE_ROLL, MAX_ELEMENT, MAX_LAYER, MAX_ROLL_GAP, MAX_TENSION,
    MIN_BELT_WIDTH, MIN_LAYER, check_layer, check_seed, check_windows)
from ...errors import CaseError
from ...run import bed_library
from ..bed_keys import ACCELERATE_TIME, AUTO_DEM, PARTICLE

SHELL_MODELS = ("linear", "nonlinear", "nonlinear_take_up")


BELT = Section("Belt and idlers: a periodic cell of `spans` spans between three-roll idler stations.", {
    "width": Key(float, "belt width B", unit="m", min=MIN_BELT_WIDTH, max=3.0),
    "pitch": Key(float, "idler pitch a", unit="m", gt=0.0, max=10.0),
    # An endless chain of equal spans is periodic over one: with one span the idler the report
    # reads is the cell's seam, whose two halves are the FE belt's ends (report.idler_rolls).
    "spans": Key(int, "spans in the periodic cell (stations at x = 0, a, ..., spans*a; the report reads the "
                 "middle station x = (spans // 2) a, or with 1 span the seam idler, stations 0 and 1 joined)",
                 default=2, min=1, max=24),
    "troughing_angle_deg": Key(float, "troughing angle lambda", unit="degree", min=0.0, max=60.0),
    "centre_roll": Key(float, "centre roll length l_M (wing rolls the same length)", unit="m", gt=0.0,
                       max=MAX_CENTRE_ROLL),
    "roll_gap": Key(float, "gap between centre and wing roll", unit="m", default=0.01, min=0.0, max=MAX_ROLL_GAP),
    "thickness": Key(float, "belt thickness (the DEM wall sits at +thickness/2); for a steel_cord or fabric "
                     "[belt_section] it follows from the construction and may be left out", unit="m",
                     default=None, gt=0.0, max=0.1),
    "mass_per_area": Key(float, "belt mass per area (self-weight)", unit="kg/m^2", gt=0.0, max=200.0),
    "tension": Key(float, "belt pre-tension T (take-up force)", unit="N", gt=0.0, max=MAX_TENSION),
    "speed": Key(float, "belt speed (surface velocity of the DEM wall)", unit="m/s", min=0.0, max=10.0),
    "element_size": Key(float, "FE element size in the middle of the spans", unit="m", gt=0.0, max=MAX_ELEMENT,
                        auto=True),
    "idler_layer": Key(float, "length of the refined layer at each idler (4 elements; at least half "
                       "belt.element_size)", unit="m", min=MIN_LAYER, max=MAX_LAYER, auto=True),
    "cell_type": Key(str, "FE element type", default="quad9", choices=("triangle6", "quad9")),
    # docs/shell-theory.md, 'Beyond the linear shell': which one, and what the two nonlinear ones bound
    "shell_model": Key(str, "the FE belt: 'linear' (linearised about the pre-tensioned shape, measured range: a sag "
                       "of 3.3 % of the pitch), 'nonlinear' (Green-Lagrange membrane, large rotations; the end "
                       "stations free along the belt: each strip's sagging arc fed by the take-up on its own, the "
                       "softer bound) or 'nonlinear_take_up' (every station held along the belt, one take-up strain "
                       "for the whole belt: a strip that sags more stretches against the others, the stiffer "
                       "bound)", default="linear",
                       choices=SHELL_MODELS, auto=True),
    "roll_support": Key(str, "belt on a roll: 'radial' (roll pushes along its radius only, belt free "
                        "along the roll axis), 'friction' (held along the axis by Coulomb friction, "
                        "belt.roll_friction) or 'fixed' (held along the axis, bonded)", default="radial",
                        choices=("radial", "friction", "fixed")),
    # Rubber on steel: DIN 22101's pulley values span 0.1 (wet, dirty) to 0.35-0.4 (dry);
    # docs/analytic-baselines.md, section 'Axial loads'.
    "roll_friction": Key(float, "belt-roll friction coefficient mu along the roll axis (roll_support = "
                         "'friction')", default=0.35, min=0.0, max=2.0),
    # DIN 15207-1 idler roll diameters run 89 ... 219 mm; the seed gives none: 108 mm, the middle
    # of DIN's series 89/108/133 for B = 800 mm (docs/energy.md). Only the energy baselines use it.
    "roll_diameter": Key(float, "idler roll diameter D (indentation rolling resistance only; the FE "
                         "belt rests on the rolls' lines)", unit="m", default=0.108, min=0.089, max=0.219),
}, moved={k: f"belt_section.{k} (with belt_section.form = 'homogeneous')"
          for k in ("E_L", "E_T", "G_LT", "G_13", "G_23", "nu_LT")})

BULK = Section("The bulk material: monodisperse spheres filling the load cross-section.", {
    **{k: PARTICLE[k] for k in ("radius", "density", "bulk_density")},
    # DIN 22101's cross-section of the widest belt (B = 3 m) is about 1.6 m^2 (0.7 m^2 at B = 2 m)
    "cross_section": Key(float, "load cross-section A (sets the particle count)", unit="m^2", gt=0.0, max=2.0),
    **{k: PARTICLE[k] for k in ("youngs_modulus", "poisson_ratio", "restitution", "friction", "belt_friction",
                                "rolling_friction")},
    "fill_width": Key(float, "width of the region the particles are poured from", unit="m", gt=0.0, max=3.0),
    "seed": PARTICLE["seed"],
})

CONVEYOR_DEM = Section(DEM.doc, {
    **{k: replace(v, auto=True) if k in AUTO_DEM else v for k, v in DEM.keys.items()},
    "accelerate_time": ACCELERATE_TIME,
    # coupler/run/bed_library.py, coupler/scenes/conveyor/beds.py; measured in docs/performance.md
    "bed_library": Key(str, "reuse beds made before (the bed library): 'exact' reads the bed this seed made before "
                       "(poured, settled and belt-started; with coupling.startup = 'coupled' poured and settled) "
                       "instead of pouring it again, and writes it after a pour; 'remix' also starts a seed "
                       "without a bed of its own from another seed's bed, re-mixed (shifted along the belt, "
                       "kicked, relaxed) instead of a new pour: experimental, measured NOT equivalent to a pour "
                       "(biased loads, docs/performance.md), for benchmarks/bed_library.py; 'off' always pours",
                       default="exact", choices=("off", "exact", "remix")),
    "bed_cache": Key(str, "folder of the bed library, absolute (`coupler beds` lists and clears it); none = the "
                     "environment variable COUPLER_BED_CACHE, else $XDG_CACHE_HOME/coupler/beds (~/.cache/coupler/beds); "
                     "'off' (here or in COUPLER_BED_CACHE) disables the library", default=None),
    "bed_cache_limit": Key(float, "size limit of the whole bed library, over all its entries: after a bed is kept the "
                           "least recently used ones are removed; none = the environment variable "
                           f"{bed_library.LIMIT_ENV}, else {bed_library.DEFAULT_LIMIT:g} B",
                           unit="B", default=None, gt=0.0, max=bed_library.MAX_LIMIT),
})
CONVEYOR_COUPLING = Section(COUPLING.doc, {k: replace(v, auto=k in ("mode", "startup", "max_iterations", "relaxation",
                                                                     "relaxation_factor"))
                                           for k, v in COUPLING.keys.items()})


def check_inputs(path, c):
    """The rules on keys fidelity 'auto' never chooses: they run before its rules do, so a wrong
    geometry gets its message instead of failing inside the predicted-shape solve."""
    check_seed(path, "bulk.seed", c["bulk"]["seed"])
    b, m = c["belt"], c["bulk"]
    belt_section.check(path, c["belt_section"], b)  # a construction's thickness: derived(case).belt_thickness
    # The wing rolls must meet the belt. The centre roll is named if it is too long even with a typical
    # gap (the default), the gap if it is the wider one's fault.
    gap = min(b["roll_gap"], BELT.keys["roll_gap"].default)
    if b["centre_roll"] + 2 * gap >= b["width"]:
        raise CaseError(path, "belt.centre_roll", b["centre_roll"], f"less than the belt width {b['width']:g} m "
                        f"minus the two roll gaps ({b['width'] - 2 * b['roll_gap']:g} m)")
    if b["centre_roll"] + 2 * b["roll_gap"] >= b["width"]:
        raise CaseError(path, "belt.roll_gap", b["roll_gap"], f"less than (belt.width - belt.centre_roll) / 2 = "
                        f"{(b['width'] - b['centre_roll']) / 2:g} m, so that the wing rolls meet the belt")
    if b["element_size"] is not AUTO and b["idler_layer"] is not AUTO:
        check_layer(path, "belt.idler_layer", b["idler_layer"], "belt.element_size", b["element_size"])
    if m["bulk_density"] >= m["density"]:
        raise CaseError(path, "bulk.bulk_density", m["bulk_density"],
                        f"less than the particle density {m['density']:g} kg/m^3")
    if m["fill_width"] > b["width"]:
        raise CaseError(path, "bulk.fill_width", m["fill_width"], f"at most the belt width {b['width']:g} m")
    cache = c["dem"]["bed_cache"]
    if cache is not None and cache.strip().lower() != "off" and not Path(cache).expanduser().is_absolute():
        # a bed's case file lives elsewhere (coupler/run/beds.py): a relative folder would move with it
        raise CaseError(path, "dem.bed_cache", cache, "an absolute folder, or 'off'")
    bed_library.resolve_limit(c["dem"]["bed_cache_limit"])  # a bad COUPLER_BED_CACHE_LIMIT is said by check, not after LIGGGHTS starts
    _check_capacity(path, c)


def check(path, c):
    """Rules that tie this scene's keys together (the schema checks keys one at a time)."""
    check_inputs(path, c)
    check_windows(path, c["dem"])
    b, m = c["belt"], c["bulk"]
    if b["element_size"] > min(b["pitch"], b["width"]) / 4:
        raise CaseError(path, "belt.element_size", b["element_size"],
                        f"at most a quarter of pitch and width ({min(b['pitch'], b['width']) / 4:g} m)",
                        f"value {b['element_size']!r} m too coarse for the belt")
    if 2 * b["idler_layer"] >= b["pitch"]:
        raise CaseError(path, "belt.idler_layer", b["idler_layer"], f"less than half the pitch ({b['pitch'] / 2:g} m)")
    if 2 * m["radius"] > b["centre_roll"] / 2:
        raise CaseError(path, "bulk.radius", m["radius"], f"at most a quarter of the centre roll "
                        f"({b['centre_roll'] / 4:g} m) so that particles fill the trough", "particles larger than that")


def _check_capacity(path, c):
    """The trough must be able to hold the load."""
    b, m = c["belt"], c["bulk"]
    try:
        # DIN 22101 cross-section with a generous 30 deg surcharge: more does not stay on the belt
        cap = analytic.din_cross_section(b["width"], b["centre_roll"], b["troughing_angle_deg"], 30.0).A
    except ValueError:
        return  # a centre roll wider than the usable width: the belt rules above speak for it
    if m["cross_section"] > cap:
        raise CaseError(path, "bulk.cross_section", m["cross_section"], f"at most {cap:.4g} m^2, what this "
                        f"trough holds (DIN 22101 with a 30 deg surcharge)", "more load than the belt can carry")

