"""The keys of route.toml, each declared once (type, SI unit, range, default) with the case's schema
(coupler/case/schema.py): `coupler route --keys` prints them. Names follow the case files: SI
quantities bare (width in m, speed in m/s), other units in the name (troughing_angle_deg,
capacity_t_per_h). Rules that tie keys together: coupler/route/load.py."""
from __future__ import annotations

from ..case.schema import Key, Section

# Bounds past which a value is a typo, not a conveyor: the longest single flights run some 20 km,
# the fastest belts 10 m/s, the heaviest steel-cord belts ~150 kg/m.
MAX_LENGTH = 5.0e4  # m of one flight along the belt
MAX_FORCE = 1.0e7  # N: the take-up of the strongest belt (coupler/case/sections.py MAX_TENSION)
MAX_PITCH = 10.0  # m

ROUTE = Section("What the route is.", {
    "name": Key(str, "route name, used in summary.json"),
    "description": Key(str, "one line for humans", default=""),
})

BELT = Section("The belt.", {
    "width": Key(float, "belt width B", unit="m", min=0.3, max=3.2),
    "mass_per_area": Key(float, "belt mass per area (q_B = it x width); give it or belt.mass_per_length",
                         unit="kg/m^2", default=None, gt=0.0, max=200.0),
    "mass_per_length": Key(float, "belt mass per metre of belt q_B; give it or belt.mass_per_area", unit="kg/m",
                           default=None, gt=0.0, max=600.0),
    "speed": Key(float, "belt speed v", unit="m/s", gt=0.0, max=10.0),
})

IDLERS = Section("Carrying three-roll sets and return sets.", {
    "carry_pitch": Key(float, "carrying idler pitch a_o", unit="m", gt=0.0, max=MAX_PITCH),
    "return_pitch": Key(float, "return idler pitch a_u", unit="m", gt=0.0, max=MAX_PITCH),
    "troughing_angle_deg": Key(float, "troughing angle lambda of the carrying sets", unit="degree", min=0.0,
                               max=60.0),
    "centre_roll": Key(float, "centre roll length l_M of the carrying sets (wing rolls the same length)",
                       unit="m", gt=0.0, max=3.0),
    "roll_diameter": Key(float, "idler roll diameter (CEMA's A_i)", unit="m", min=0.05, max=0.25),
    "carry_rotating_mass": Key(float, "rotating mass of one carrying set (q_RO = it / carry_pitch)", unit="kg",
                               gt=0.0, max=1000.0),
    "return_rotating_mass": Key(float, "rotating mass of one return set (q_RU = it / return_pitch)", unit="kg",
                                gt=0.0, max=1000.0),
    "return_form": Key(str, "return sets: one flat roll or two rolls in a V", default="flat", choices=("flat", "v")),
    "return_v_angle_deg": Key(float, "angle of the V return rolls to the horizontal", unit="degree", default=10.0,
                              min=0.0, max=30.0),
})

BULK = Section("The bulk and the capacity.", {
    "bulk_density": Key(float, "bulk density rho", unit="kg/m^3", gt=0.0, max=30000.0),
    "capacity_t_per_h": Key(float, "mass flow; give it or the load cross-section", unit="t/h", default=None, gt=0.0,
                            max=1.0e5),
    "cross_section": Key(float, "load cross-section A (mass flow A v rho); give it or the capacity",
                         unit="m^2", default=None, gt=0.0, max=5.0),
    "surcharge_angle_deg": Key(float, "equivalent surcharge angle beta: the fill is then checked against DIN "
                               "22101's theoretical cross-section; none = not checked", unit="degree", default=None,
                               min=0.0, max=45.0),
})

FLIGHT = Section("One flight, from the tail towards the head: [[flights]] tables in order.", {
    "length": Key(float, "length along the belt", unit="m", gt=0.0, max=MAX_LENGTH),
    "lift": Key(float, "rise from its start to its end (negative: downhill); or give angle_deg; none of them: "
                "level", unit="m", default=None, min=-MAX_LENGTH, max=MAX_LENGTH),
    "angle_deg": Key(float, "inclination delta (negative: downhill); or give lift", unit="degree", default=None,
                     min=-30.0, max=30.0),
    "f": Key(float, "DIN 22101 hypothetical friction coefficient f of this flight; none = resistances.f",
             default=None, gt=0.0, max=0.1),
})

LOADING = Section("The loading point and its skirts (DIN 22101's secondary resistances there).", {
    "position": Key(float, "where the bulk lands, along the belt from the tail", unit="m", default=0.0, min=0.0,
                    max=MAX_LENGTH),
    "speed": Key(float, "the bulk's speed along the belt as it lands, v0", unit="m/s", default=0.0, min=0.0,
                 max=10.0),
    "skirt_width": Key(float, "clear width b1 between the skirts; none = no skirts", unit="m", default=None,
                       gt=0.0, max=3.0),
    "belt_friction": Key(float, "friction mu1 of the bulk on the belt (the acceleration length)", default=None,
                         gt=0.0, max=2.0),
    "skirt_friction": Key(float, "friction mu2 of the bulk on the skirts", default=None, gt=0.0, max=2.0),
    "skirt_length": Key(float, "skirt length beyond the acceleration zone (a special resistance)", unit="m",
                        default=0.0, min=0.0, max=MAX_LENGTH),
}, required=False)

RESISTANCES = Section("Primary and secondary resistances (DIN 22101, ISO 5048).", {
    "f": Key(float, "hypothetical friction coefficient f (DIN 22101: 0.02 for normal installations)",
             default=0.02, gt=0.0, max=0.1),
    "secondary": Key(str, "'individual': the loading point's terms (acceleration, skirts in the acceleration "
                     "zone) plus resistances.wrap_and_bearings; 'coefficient': all at once, F_H + F_N = C F_H",
                     default="individual", choices=("individual", "coefficient")),
    "coefficient_c": Key(float, "ISO 5048's C with secondary = 'coefficient'; none = its table by the route's "
                         "length (80 m and longer)", default=None, min=1.0, max=5.0),
    "wrap_and_bearings": Key(float, "belt wrap at the pulleys and pulley bearings together (secondary, "
                             "individual), half at the head and half at the tail pulley", unit="N", default=0.0,
                             min=0.0, max=MAX_FORCE),
}, required=False)

SPECIAL = Section("Special resistances (DIN 22101), as far as the route has them.", {
    "tilt_deg": Key(float, "forward tilt epsilon of the carrying sets' wing rolls", unit="degree", default=0.0,
                    min=0.0, max=5.0),
    "tilt_length": Key(float, "length of the carrying strand with tilted sets, from the tail; none = all of it",
                       unit="m", default=None, min=0.0, max=MAX_LENGTH),
    "tilt_friction": Key(float, "friction mu0 between belt and tilted rolls (DIN 22101: 0.3 ... 0.4)",
                         default=0.35, gt=0.0, max=1.0),
    "return_tilt_deg": Key(float, "forward tilt of the V return sets (idlers.return_form = 'v'), over the whole "
                           "return strand", unit="degree", default=0.0, min=0.0, max=5.0),
    "cleaners": Key(int, "belt cleaners on the return strand just past the head pulley", default=0, min=0,
                    max=20),
    "cleaner_contact_area": Key(float, "contact area of one cleaner on the belt (width x thickness)", unit="m^2",
                                default=None, gt=0.0, max=1.0),
    "cleaner_pressure": Key(float, "pressure of a cleaner on the belt", unit="Pa", default=None, gt=0.0,
                            max=1.0e6),
    "cleaner_friction": Key(float, "friction mu3 between cleaner and belt", default=0.6, gt=0.0, max=2.0),
    "other": Key(float, "any further special resistance, at the head of the carrying strand", unit="N",
                 default=0.0, min=0.0, max=MAX_FORCE),
}, required=False)

TAKE_UP = Section("The take-up: its place and force, or the least force that keeps the limits.", {
    "position": Key(float, "its place on the return strand, along the belt from the tail (0: at the tail "
                    "pulley)", unit="m", default=0.0, min=0.0, max=MAX_LENGTH),
    "force": Key(float, "take-up force (twice the belt tension there: a pulley with both belt ends parallel); "
                 "none = the least that keeps every limit (DIN 22101's minimum tension rule)", unit="N",
                 default=None, gt=0.0, max=MAX_FORCE),
}, required=False)

DRIVE = Section("The drive.", {
    "position": Key(str, "the drive pulley: at the head (the end of the carrying strand) or at the tail",
                    default="head", choices=("head", "tail")),
    "pulley_friction": Key(float, "friction mu between belt and drive pulley: the slack side then keeps "
                           "F_U / (e^(mu alpha) - 1) (Eytelwein); none = not checked", default=None, gt=0.0,
                           max=1.0),
    "wrap_angle_deg": Key(float, "wrap angle alpha of the belt on the drive pulley", unit="degree", default=180.0,
                          gt=0.0, max=480.0),
}, required=False)

LIMITS = Section("The limits judged along the route.", {
    "carry_sag_ratio": Key(float, "largest sag over pitch h/a on the carrying strand (DIN 22101: 0.01)",
                           default=0.01, gt=0.0, max=0.1),
    "return_sag_ratio": Key(float, "largest sag over pitch on the return strand (DIN 22101: 0.02)", default=0.02,
                            gt=0.0, max=0.1),
    "roll_rating": Key(float, "load rating of one idler roll; none = not judged", unit="N", default=None, gt=0.0,
                       max=1.0e6),
}, required=False)

CELLS = Section("The coupled cells along the route (coupler/route/coupled.py): the carrying strand by a "
                "conveyor case run as a study at the route's tensions, the return strand by the FE belt alone.", {
    "base": Key(str, "the carrying cell's case folder, relative to route.toml: its belt, idlers, bulk and speed are "
                "the route's (checked); none = the design code only", default=None),
    "count": Key(int, "cells per pass, log-spaced over the carrying strand's tension range (four or more: the fit's "
                 "T0 is fitted too, coupler/route/fit.py)", default=3, min=3,
                 max=20),
    "return_count": Key(int, "tensions of the return strand's FE belt, log-spaced over its range", default=3,
                        min=3, max=20),
    "folder": Key(str, "the cells' folder, relative to route.toml: a cell already run there for the same base "
                  "case keys and tension is read, not rerun", default="results/cells"),
    "max_passes": Key(int, "passes at most: each resamples where the coupled tension range left the sampled one",
                      default=4, min=1, max=10),
    "slurm_partition": Key(str, "with --executor slurm: the cells' partition (the study's slurm.partition)",
                           default=None),
    "slurm_account": Key(str, "with --executor slurm: the account to charge (slurm.account)", default=None),
    "slurm_time": Key(str, "with --executor slurm: the time of one cell, e.g. '00:30:00' (slurm.time; none: the "
                      "study's estimate)", default=None),
    "slurm_max_running": Key(int, "with --executor slurm: cells at most at once (slurm.max_running)", default=None,
                             min=1, max=10000),
    "range_margin": Key(float, "how far (relative) the coupled tension range may leave the sampled one before it "
                        "is resampled (the fit extrapolates so far)", default=0.02, min=0.0, max=0.5),
}, required=False)

SECTIONS = {"route": ROUTE, "belt": BELT, "idlers": IDLERS, "bulk": BULK, "loading": LOADING,
            "resistances": RESISTANCES, "special": SPECIAL, "take_up": TAKE_UP, "drive": DRIVE, "limits": LIMITS,
            "cells": CELLS}
FLIGHTS = "flights"  # the array of tables, each validated against FLIGHT
