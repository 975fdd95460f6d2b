"""What case.fidelity = 'auto' chooses of a DEM bed on a moving belt, whatever the scene (the conveyor's,
the pipe's and the pouch's fidelity.py; coupler/case/fidelity.py): the time step from the Rayleigh time,
the swap margin and the relaxation after a swap, the belt start and the averaging window from one transit
of the periodic cell, the target error, independent beds, and the two-way iterations allowed. Measured
on the conveyor's beds; each rule states its measurement.

``dem.relax_time`` stays at its default while the steady-state test is on: the measured
relaxation after a swap (coupler/preflight/swap_limits.py) is that of a flat bed lifted in one swap, the
worst case, 0.3-0.7 s; a sagging belt's updates mostly move the wall away from the bed, and the
steady-state test discards a window still relaxing. Waiting the worst case after every update
would double a run's DEM time. Without the test (dem.steady_wait_windows = 0) nothing else keeps
a relaxing bed out of the average, and auto waits the measured relaxation. Either way the
pre-flight's relax-time note (swap_limits.check) is not raised against auto's own choice.
"""
from __future__ import annotations

import math

from adapters.interfaces import RAYLEIGH_LIMIT, rayleigh_time

from ..case.schema import AUTO
from ..case.sections import DEM
from ..preflight import swap_limits

# A margin under the refusal limit (adapters/interfaces.py RAYLEIGH_LIMIT, docs/stability.md).
TIMESTEP_SHARE_OF_LIMIT = 0.7
# The DEM's run-to-run scatter of the bearing loads between beds is 1-2 % (README): a window
# known tighter than that buys nothing a second bed would confirm.
TARGET_ERROR = 0.02
SAMPLES_PER_WINDOW = 50
# Beds auto starts with and grows to (coupler/run/beds.py): at 8 beds the 68 % interval's Student t
# factor is 1.08 (1.84 at 2 beds), the 95 % one 2.36 (12.7 at 2).
START_BEDS, MAX_BEDS = 2, 8
# Two-way iterations auto allows: the four geometries needed 1-4 (docs/fidelity_geometries.csv),
# the loop stops at the first that is steady within its noise.
MAX_ITERATIONS = 6


def _round(x: float, digits: int = 2) -> float:
    """Down to ``digits`` significant digits (a time step must not round up past a limit)."""
    e = math.floor(math.log10(abs(x))) - digits + 1
    return round(math.floor(x / 10**e + 1e-9) * 10**e, -e)  # 1e-9: 3e-4 / 1e-5 is 29.999...


def timestep_and_swaps(ch, case, r) -> float:
    """dem.timestep from the Rayleigh time, dem.max_jump and dem.relax_time from the measured swap
    limits: rules of the DEM bed, not of the scene's geometry. Returns the time step."""
    m, d = case["bulk"], case["dem"]
    t_r = rayleigh_time(r, m["density"], m["youngs_modulus"], m["poisson_ratio"])
    dt = ch.set("dem.timestep", _round(TIMESTEP_SHARE_OF_LIMIT * RAYLEIGH_LIMIT * t_r),
                f"{100 * TIMESTEP_SHARE_OF_LIMIT * RAYLEIGH_LIMIT:.0f} % of the Rayleigh time {t_r:.3g} s, "
                f"a margin under the limit of {100 * RAYLEIGH_LIMIT:g} % (docs/stability.md)")

    scale = swap_limits.equivalent_jump(1.0, m["youngs_modulus"], m["density"])
    # floored to 0.001 r: rounded up it would kick past the margin and be warned about (swap_limits.check)
    max_jump = ch.set("dem.max_jump", math.floor(1000 * min(0.25, swap_limits.MAX_JUMP / scale)) / 1000,
           f"the measured swap margin: a jump of {swap_limits.MAX_JUMP:g} r of the seed's bulk (half of the "
           f"{swap_limits.LOSING_JUMP:g} r that threw particles out of a settled bed), scaled to this bulk's "
           "launch speed (coupler/preflight/swap_limits.py)")
    _relax_time(ch, d, max_jump, m)
    return dt


def windows(ch, case, dt, transit, samples: int = SAMPLES_PER_WINDOW,
            what: str = "every bearing load and the sag") -> None:
    """The belt start, the averaging window (one transit L/v of the periodic cell), its samples and
    the target error a window ends at."""
    d = case["dem"]
    if transit:
        ch.set("dem.accelerate_time", round(max(0.5, transit), 2),
               f"one transit of the bed through the periodic cell (L/v = {transit:.2f} s), at least 0.5 s")
        win = ch.set("dem.average_time", round(transit, 3),
                     f"one transit L/v: a shorter window sees part of the bed's passing pattern only, and its "
                     "standard error misses the variation between windows (measured on three_idlers_quick)")
    else:
        ch.set("dem.accelerate_time", 0.1, "the belt does not move: a short rest only")
        win = ch.set("dem.average_time", 0.25, "a resting bed: the window averages contact noise only")
    ch.set("dem.sample_interval", max(dt, _round(win / samples)), f"{samples} samples per window (at least one time step)")
    ch.set("dem.target_error", TARGET_ERROR,
           f"windows end once {what} are known to {100 * TARGET_ERROR:g} % (1 sigma): "
           "the DEM's run-to-run scatter between beds")
    ch.set("dem.max_average_time", round(3 * d["average_time"], 3), "at most three windows' length")


def independent_beds(ch, case, outputs: str) -> None:
    """dem.beds and dem.max_beds: two beds to start, more until ``outputs`` meet the target error."""
    d = case["dem"]
    # Independent beds: a window's error bar misses which packing the bed is (the scatter between
    # beds was 2-6 times the window's own error, six beds of three_idlers_quick); two beds are the
    # fewest whose scatter can be measured, more follow until every output meets the target.
    grow = d["beds"] is AUTO
    ch.set("dem.beds", START_BEDS,
           f"{START_BEDS} independent beds to start: the scatter between beds (which packing a bed is) is in no "
           "window's error bar, two beds are the fewest that measure it (Student t with N - 1 degrees of freedom)")
    ch.set("dem.max_beds", MAX_BEDS if grow else None,
           "exactly dem.beds: the case gives their number" if not grow else
           f"more beds, each round the ones the measured scatter says are missing, until {outputs} are known "
           f"to dem.target_error ({100 * d['target_error']:g} %, 1 sigma, between-bed scatter included), at most "
           f"{MAX_BEDS} beds or case.max_wall_hours")


def _relax_time(ch, d, max_jump, m) -> None:
    """dem.relax_time: the default while the steady-state test discards windows still relaxing;
    without the test the measured relaxation after one swap of dem.max_jump (swap_limits)."""
    need = swap_limits.relax_needed(swap_limits.equivalent_jump(max_jump, m["youngs_modulus"], m["density"]),
                                    m["radius"])
    how = (f"more than the {swap_limits.RECORD_S:g} s measured" if need is None else f"{need:.2g} s")
    if d["steady_wait_windows"] > 0:
        default = DEM.keys["relax_time"].default
        ch.set("dem.relax_time", default,
               f"the default {default:g} s, not the bed's measured relaxation after one swap of dem.max_jump into "
               f"it ({how}; a flat bed lifted in one swap, the worst case of an update, {swap_limits.SOURCE}): a "
               "sagging belt's updates mostly move the wall away from the bed, and the steady-state test discards "
               f"windows still relaxing (dem.steady_wait_windows = {d['steady_wait_windows']}); waiting the worst "
               "case after every update would add it to every update's DEM time")
    else:
        ch.set("dem.relax_time", swap_limits.RECORD_S if need is None else round(math.ceil(100 * need) / 100, 2),
               f"the bed's measured relaxation after one swap of dem.max_jump into it ({how}; {swap_limits.SOURCE}): "
               "with dem.steady_wait_windows = 0 nothing else keeps a relaxing bed out of the average")
