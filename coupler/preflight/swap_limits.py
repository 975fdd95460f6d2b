"""Mesh swaps against the bed: the pre-run check of dem.max_jump and dem.relax_time.

Measured by benchmarks/stability/swaps.py (docs/stability/swaps_limit.json): a settled bed
of the reduced seed's bulk (r = 16 mm, E = 10 MPa, rho = 2650 kg/m^3) whose plate is lifted by
a jump j x r in ONE swap. The bed is kicked off the wall and lands again; RELAX_S is the time
until the wall's load (10 ms mean) stays within 1 % of the bed's weight, the longest of two
seeds. A Hertzian overlap j r stores ~ E sqrt(r) (j r)^(5/2), so the launch speed goes as
sqrt(E / rho) j^(5/4), independent of r; another bulk's jump is therefore compared at the seed
bulk's jump of the same launch speed, j_eq = j ((E / rho) / (E_seed / rho_seed))^(2/5) (the map's
E = 50 MPa runs fall on the seed curve at j_eq, launch and relaxation). The relaxation of a
flying bed is its flight time, ~ v / g, in seconds and independent of r: kept in seconds for
r <= r_seed (conservative for smaller particles) and scaled with sqrt(r / r_seed) above it.

The lifted flat plate is the worst case (every bottom contact gets the whole jump at once);
a belt update moves most of the wall away from the bed, and the loop's steadiness test discards
windows still in a transient. So both checks warn, not refuse — and a relax time shorter than
the measured relaxation is only noted while that test is on (dem.steady_wait_windows > 0): it
then costs at most a discarded window. A one-way case never swaps. A relax time fidelity 'auto'
chose is not noted: its reason already says why it is what it is (scenes/bed_fidelity.py _relax_time).
"""
from __future__ import annotations

import math

from ..case import fidelity

SEED_RADIUS, SEED_YOUNGS, SEED_DENSITY = 0.016, 1.0e7, 2650.0
LOSING_JUMP = 0.3  # r: the first one-swap lift that threw particles out of the seed's box (both seeds)
MAX_JUMP = 0.15  # r of the seed's bulk: half of LOSING_JUMP, warned about above
# (jump / r of the seed's bulk, relaxation s); non-decreasing; beyond the last jump a seed had
# not relaxed within the 1 s record
RELAX_S = ((0.01, 0.0936), (0.02, 0.0936), (0.05, 0.2792), (0.1, 0.3182), (0.2, 0.9883), (0.3, 0.9883))
RECORD_S = 1.0
SOURCE = "benchmarks/stability/swaps.py, docs/stability.md"
# A wall moving away from the bed in one swap: the bed falls and lands at about sqrt(2 g j r),
# whatever its stiffness. Measured: a 0.5 r drop gave 0.36 m/s (0.2 r: 0.23 m/s), slower than
# the 0.1 r lift's 0.9 m/s, nothing lost, relaxed in 0.15 s. The largest drop measured.
MAX_DROP = 0.5


def equivalent_jump(jump: float, youngs: float, density: float) -> float:
    """The seed bulk's jump with the same launch speed as `jump` of a bulk (E, rho)."""
    return jump * ((youngs / density) / (SEED_YOUNGS / SEED_DENSITY)) ** 0.4


def relax_needed(jump_eq: float, radius: float) -> float | None:
    """Measured relaxation [s] after one swap of `jump_eq` (seed bulk's radii), linear between the
    measured jumps, the smallest jump's value below them; None beyond the measured range."""
    js, ts = [j for j, _ in RELAX_S], [t for _, t in RELAX_S]
    if jump_eq > js[-1]:
        return None
    if jump_eq <= js[0]:
        t = ts[0]
    else:
        k = next(i for i, j in enumerate(js) if j >= jump_eq)
        t = ts[k - 1] + (jump_eq - js[k - 1]) * (ts[k] - ts[k - 1]) / (js[k] - js[k - 1])
    return t * max(1.0, math.sqrt(radius / SEED_RADIUS))


def check(case: dict, particles: dict) -> str | None:
    """'WARNING: ...' when dem.max_jump kicks harder than the measured margin or dem.relax_time is
    shorter than the measured relaxation after one swap of dem.max_jump; None otherwise."""
    d = case["dem"]
    if case.get("coupling", {}).get("mode") == "one-way":
        return None  # one iteration on the rigid wall: no swap
    j_eq = equivalent_jump(d["max_jump"], particles["youngs_modulus"], particles["density"])
    need = relax_needed(j_eq, particles["radius"])
    said = []
    if j_eq > MAX_JUMP:
        said.append(f"dem.max_jump = {d['max_jump']:g} r kicks this bulk like {j_eq:.2g} r of the seed's bulk, "
                    f"beyond the measured margin of {MAX_JUMP:g} r (half of the {LOSING_JUMP:g} r that threw "
                    f"particles out of a settled bed in one swap); lower dem.max_jump to "
                    f"{MAX_JUMP * d['max_jump'] / j_eq:.2g} or less")
    short = None
    if (need is None or d["relax_time"] < need) and not fidelity.chosen(case, "dem.relax_time"):
        how = (f"more than the {RECORD_S:g} s measured" if need is None else f"{need:.2g} s")
        short = (f"dem.relax_time = {d['relax_time']:g} s is shorter than the bed's measured relaxation after "
                 f"one swap of dem.max_jump = {d['max_jump']:g} r into it ({how}: the load back within 1 % of "
                 "the weight); lengthen dem.relax_time or lower dem.max_jump")
    where = f" ({SOURCE}: a flat bed lifted in one swap, the worst case of an update)"
    if short and d.get("steady_wait_windows", 0) == 0:
        said.append(short)  # nothing else would keep a relaxing bed out of the average
    if said:
        return "WARNING: " + "; ".join(said) + where
    if short:  # the steadiness test discards windows still relaxing: at worst a window's cost
        return (f"note: {short}; the steady-state test discards windows still relaxing (dem.steady_wait_windows = "
                f"{d['steady_wait_windows']}){where}")
    return None
