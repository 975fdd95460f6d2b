"""What case.fidelity = 'auto' chooses for the conveyor scene, and why (coupler/case/fidelity.py).

Each rule states the measurement it rests on; every rule runs even when the case pins
its key, so the summary shows a pinned value beside the rule's. In dependency order:

1. particle radius from the centre roll (the measured convergence of the loads in size);
2. DEM time step from the Rayleigh time; 3. windows from the bed's transit time;
4. mesh from the bending length; 5. the predicted sag — the FE belt under an analytic load before any DEM (the bulk's
   weight over the trough by its depth under a level surface) — against the particle radius
   (one-way or two-way) and against the linear shell's measured range (a refusal past it).

The rules of the DEM bed (2, 3 and the beds, the swaps, the relaxation) are every moving bed's:
coupler/scenes/bed_fidelity.py.
"""
from __future__ import annotations

import csv
import functools
import math
from pathlib import Path

import numpy as np

from adapters.interfaces import G
from meshes.facets import facets_from_mesh

from ... import transfer
from ...baselines import shell_validity, trough_beam
from ...case.data import derived
from . import membrane as membrane_check
from ...case.sections import COUPLING
from ...errors import CaseError
from ..bed_fidelity import MAX_ITERATIONS, independent_beds, timestep_and_swaps, windows
from .report import mid_sag

# README, "Accuracy against cost" (benchmarks/conveyor_cost.py): on the seed scene the
# middle-station bearing loads agree within 2 % (the DEM's run-to-run scatter) and the sag
# within 3 % from d = 20 mm to d = 32 mm, i.e. d / l_M = 0.063 ... 0.10 (l_M = 315 mm). Over four
# geometries (benchmarks/fidelity_geometries.py) auto at d = 0.10 l_M is within 0.8 % of a
# d = 0.08 l_M two-way reference in Fr2a, 1.0 % in the sag and 3.5 % in the outer wing Fr1a.
DIAMETER_PER_CENTRE_ROLL = 0.10
# benchmarks/mesh_convergence.py: with 20 elements per span and 16 across the width the
# sag and the middle station's roll loads are within 0.25 % of a mesh four times finer
# (docs/mesh_convergence.csv; 0.7 % at twice the size).
ELEMENTS_PER_SPAN, ELEMENTS_ACROSS = 20, 16
# One-way only while the belt sags less than 0.3 particle radius (benchmarks/fidelity_geometries.py,
# auto's settings run one-way against two-way): the one-way sag was 4.9 % and 4.4 % too large at
# 0.78 r and 0.97 r (seed, wide), 1.5 % at 0.49 r (narrow), 1.7 % at 0.80 r on the taut 4 m/s belt
# (steep); an effect that grows with the sag stays inside the 2 % target below about 0.3 r. Being
# wrong on the safe side costs little: with the coupled start-up the two-way runs cost what
# startup_cost() reads from the same benchmark's rows.
ONE_WAY_SAG_PER_RADIUS = 0.3
# The sag a coupled run reached over the at-rest FE prediction, over the scene corpus's runs
# (benchmarks/scene_corpus.py, docs/scene_corpus.md): 0.90-1.10 below 3 m/s, up to 1.43 above.
RUN_OVER_PREDICTED_SAG = 1.43
# ... and for a resting bed (it moves less than a particle diameter in a window): its contacts
# rearrange by stick-slip between windows, not by flow. The corpus's standing ore belt (c05)
# spent one window measuring that noise on a held wall and one on an overshoot before the damped
# factor cut in, and converged in its 6th of 6 iterations alone, not in 6 beside another run.
MAX_ITERATIONS_RESTING = 8
RELAXATION_FACTOR = 0.7  # constant relaxation of auto's two-way runs (stability map 4)
# The rows of benchmarks/fidelity_geometries.py: auto, and auto's settings run one-way, per geometry.
GEOMETRY_ROWS = Path(__file__).resolve().parents[3] / "docs" / "fidelity_geometries.csv"


# A moving bed loads its belt like a string of negative tension m' v^2 (the bed carried over the sag
# adds m' v^2 x curvature): the coupling map's gain J = m' v^2 / T (docs/stability.md map 4: 0.35 and
# 0.12 predicted against 0.35 and 0.15 measured at 10 and 30 kN, 6 m/s; the largest measured 0.53).
# At the factor w an update leaves 1 - w (1 - J) of the error: 0.3 at J = 0, where MAX_ITERATIONS
# leaves 4 updates beside the first iteration and one held wall (the noise between windows); a larger
# contraction rho needs log(0.3) / log(rho) times the updates for the same reduction. The corpus's
# c07 (5.84 m/s, J = 0.24 predicted, 0.29 measured) shrank its residual to 0.5 of itself per update
# and stopped at 6 iterations on a skew of its sag that was no noise (docs/scene_corpus.md).
GAIN_MEASURED_MAX = 0.53
UPDATES_AT_NO_GAIN = MAX_ITERATIONS - 2


def coupling_gain(speed: float, bulk_mass_per_m: float, tension: float) -> float:
    """The predicted gain J = m' v^2 / T of the coupling map on a moving bed."""
    return bulk_mass_per_m * speed ** 2 / tension


def iterations_for_gain(gain: float, factor: float = RELAXATION_FACTOR) -> int:
    """Iterations that leave the updates of MAX_ITERATIONS at the contraction this gain gives."""
    j = min(max(gain, 0.0), GAIN_MEASURED_MAX)
    rho = 1.0 - factor * (1.0 - j)
    base = 1.0 - factor
    if rho <= base:
        return MAX_ITERATIONS
    return 2 + round(UPDATES_AT_NO_GAIN * math.log(base) / math.log(rho))


@functools.lru_cache(maxsize=None)
def startup_cost(path: Path = GEOMETRY_ROWS) -> dict | None:
    """Two-way (coupled start-up) over one-way wall time of auto's settings, per geometry of the
    stored benchmark rows: {geometry: (ratio, iterations)}; None where the rows are not there
    (an installation without docs/)."""
    try:
        with open(path, newline="") as fh:
            rows = list(csv.DictReader(fh))
    except OSError:
        return None
    wall = {(r["geometry"], r["variant"]): r for r in rows}
    out = {}
    for (geo, variant), r in wall.items():
        one = wall.get((geo, "auto one-way"))
        if variant == "auto" and r["mode"] == "two-way" and one:
            out[geo] = (float(r["wall_time_s"]) / float(one["wall_time_s"]), int(r["iterations"]))
    return out or None


def startup_cost_text() -> str:
    """What auto's reason for the coupled start-up quotes: the measured range of startup_cost()."""
    got = startup_cost()
    if not got:
        return f"the measured cost is in {GEOMETRY_ROWS.name}, not found here"
    ratios = sorted(r for r, _ in got.values())
    worst = max(got, key=lambda g: got[g][0])
    return (f"two-way at {ratios[0]:.2f}-{ratios[-1]:.2f} x the one-way wall time of the same settings on "
            f"{len(got)} geometries (the most, {worst}, in {got[worst][1]} iterations; docs/{GEOMETRY_ROWS.name})")



def line_load(case) -> float:
    """Weight of belt and bulk per metre of belt, N/m."""
    b, m = case["belt"], case["bulk"]
    return (b["mass_per_area"] * b["width"] + m["cross_section"] * m["bulk_density"]) * G


def estimates(case) -> dict:
    """Closed forms before any mesh: the string's sag q a^2 / (8 T) (tension alone) and the
    bending length sqrt(D11 / N0) of the belt section."""
    b = case["belt"]
    q = line_load(case)
    sec = derived(case).belt_section
    return {"string_m": trough_beam.string_sag(q, b["pitch"], b["tension"]),
            "bending_length_m": sec.bending_length(b["tension"], b["width"]), "line_load_N_per_m": q}


def analytic_load(mesh, case) -> np.ndarray:
    """(N, 3) nodal forces of the bulk as a fluid at rest: the load cross-section filled to a
    level surface, each facet carrying the weight of the bulk above it (consistent transfer).
    It ignores the surcharge heap, so it puts more of the load on the wings than the DEM."""
    b, m = case["belt"], case["bulk"]
    fac = facets_from_mesh(mesh, "coarse")
    z, area = fac.centroids()[:, 2], np.abs(fac.area_vectors()[:, 2])
    volume = m["cross_section"] * b["pitch"] * b["spans"]
    lo, hi = float(z.min()), float(z.max()) + volume / max(area.sum(), 1e-12)
    for _ in range(60):  # bisection on the surface level: the bulk above the belt is the volume
        zs = 0.5 * (lo + hi)
        lo, hi = (zs, hi) if np.sum(area * np.clip(zs - z, 0.0, None)) < volume else (lo, zs)
    f = np.zeros((len(z), 3))
    f[:, 2] = -m["bulk_density"] * G * area * np.clip(0.5 * (lo + hi) - z, 0.0, None)
    return transfer.nodal_forces(mesh, fac, f, method="consistent")


def predicted_fe_state(case, build_model) -> tuple[float, dict]:
    """(mid-span sag [m], the membrane state of membrane_check.assess) of the FE belt
    under its weight and the analytic load."""
    bm, model = build_model(case)
    try:
        sol = model.solve(analytic_load(bm.mesh, case), self_weight=True)
        state = membrane_check.assess(model.membrane_forces(sol), case["belt"])
    finally:
        model.close()  # an FE engine process of its own: not kept for the run, which makes its own
    return mid_sag(bm.mesh, sol.u, case["belt"]["pitch"]), state


def predicted_fe_sag(case, build_model) -> float:
    """Mid-span sag of the FE belt under its weight and the analytic load, m."""
    return predicted_fe_state(case, build_model)[0]


def choose(path, case, ch, build_model) -> None:
    """``build_model(case) -> (BeltMesh, Structure)``: the scene's FE side, for the prediction."""
    b, m, d = case["belt"], case["bulk"], case["dem"]
    L = b["pitch"] * b["spans"]

    r = ch.set("bulk.radius", round(DIAMETER_PER_CENTRE_ROLL * b["centre_roll"] / 2, 4),
               f"particle diameter {DIAMETER_PER_CENTRE_ROLL:g} x the centre roll: Fr2a within 0.8 %, sag 1.0 %, "
               "outer wing Fr1a 3.5 % of a finer two-way reference on four geometries "
               "(benchmarks/fidelity_geometries.py)")

    dt = timestep_and_swaps(ch, case, r)

    # The pour falls from a region about (solid volume) / (0.22 fill_width L) high.
    fill_h = m["cross_section"] * m["bulk_density"] / m["density"] / (0.22 * m["fill_width"])
    t_fall = math.sqrt(2 * (fill_h + 2 * r) / G)
    ch.set("dem.settle_time", round(max(0.2, 2 * t_fall), 2),
           f"twice the fall time {t_fall:.2f} s of the pour (height {fill_h:.2f} m); the steady-state test "
           "discards windows still in the transient")
    v = b["speed"]
    windows(ch, case, dt, L / v if v > 0 else None)
    independent_beds(ch, case, "every bearing load, the sag and the flexure resistance")

    h = ch.set("belt.element_size", round(min(b["pitch"] / ELEMENTS_PER_SPAN, b["width"] / ELEMENTS_ACROSS), 4),
               f"{ELEMENTS_PER_SPAN} elements per span and {ELEMENTS_ACROSS} across: sag and roll loads within "
               "0.25 % of a mesh four times finer (benchmarks/mesh_convergence.py)")
    pred = estimates(case)
    lam = pred["bending_length_m"]
    # rounded up to 0.1 mm: rounded to nearest, h/2 fell below its own lower bound h/2
    ch.set("belt.idler_layer", math.ceil(1e4 * min(max(lam, h / 2), 0.4 * b["pitch"]) - 1e-9) / 1e4,
           f"the bending length sqrt(D11/N0) = {lam:.3f} m, the boundary layer where the belt bends over a roll "
           "(resolved by 4 elements)")

    sag, membrane = predicted_fe_state(case, build_model)  # the linear FE's: it sags more than the nonlinear one
    limit = shell_validity.sag_ratio_limit(0.01, "idler")
    far = shell_validity.NONLINEAR_SAG_RATIO
    ratio = sag / b["pitch"]
    if ratio > far:
        raise CaseError(path, "belt.tension", b["tension"],
                        f"a tension at which the belt sags less than {100 * far:.0f} % of the pitch, the nonlinear "
                        "shell's tested range (tests/test_shell_nonlinear.py)",
                        f"a predicted sag of {1e3 * sag:.1f} mm = {100 * ratio:.1f} % of the pitch (the FE "
                        "belt under the bulk's weight at rest); raise belt.tension or shorten belt.pitch")
    beyond = ratio * RUN_OVER_PREDICTED_SAG > limit
    # the linear shell's rule refuses a compression beyond N0; the bulk's real load compresses the roll gap
    # more than this uniform one (onset at 8.9 against 7.9 kN on the seed's scene,
    # docs/stability/low_tension.md): half of it already chooses the nonlinear shell
    compressed = membrane["along_belt"]["N_per_m"] < -0.5 * membrane_check.ERROR_FRACTION * membrane["prestress_N_per_m"]
    low = membrane["along_belt"]
    shell = ch.set("belt.shell_model", "nonlinear" if beyond or compressed else "linear",
                   (f"the membrane force along the belt turns compressive beyond the pre-tension's "
                    f"({low['N_per_m']:.0f} N/m at the {low['where']} against {membrane['prestress_N_per_m']:.0f} N/m, "
                    "predicted), past the linear shell's linearisation; the nonlinear shell computes that state and "
                    "judges it by the belt's wrinkling (coupler/baselines/wrinkling.py)" if compressed and not beyond
                    else f"the run may pass the linear shell's range ({100 * limit:.1f} % of the pitch): the coupled runs "
                    f"of the scene corpus sagged up to {RUN_OVER_PREDICTED_SAG:g} x the at-rest prediction, "
                    f"{100 * RUN_OVER_PREDICTED_SAG * ratio:.1f} % here; the nonlinear shell (large rotations, the "
                    f"end stations free along the belt) follows the exact string to {100 * far:.0f} %; "
                    "docs/shell-theory.md for what it changes" if beyond else
                    f"the run stays inside the linear shell's range ({100 * limit:.1f} % of the pitch) even at "
                    f"{RUN_OVER_PREDICTED_SAG:g} x the at-rest prediction ({100 * RUN_OVER_PREDICTED_SAG * ratio:.1f} "
                    "%), where it costs a back-substitution per solve"))
    if shell == "linear" and ratio > limit:
        raise CaseError(path, "belt.tension", b["tension"],
                        f"a tension at which the belt sags less than {100 * limit:.1f} % of the pitch, the linear "
                        f"shell's measured range (1 % error against the catenary, coupler/baselines/shell_validity.py)",
                        f"a predicted sag of {1e3 * sag:.1f} mm = {100 * ratio:.1f} % of the pitch (the FE "
                        "belt under the bulk's weight at rest); raise belt.tension or shorten belt.pitch, or set "
                        "belt.shell_model = 'nonlinear'")
    ch.note("belt.tension", f"predicted mid-span sag {1e3 * sag:.1f} mm (FE under the bulk's weight at rest; string "
            f"{1e3 * pred['string_m']:.1f} mm), {100 * ratio:.2f} % of the pitch; the {shell} shell holds "
            f"to {100 * (limit if shell == 'linear' else far):.1f} %")
    two_way = sag > ONE_WAY_SAG_PER_RADIUS * r
    mode = ch.set("coupling.mode", "two-way" if two_way else "one-way",
                  (f"the predicted sag ({1e3 * sag:.1f} mm) exceeds {ONE_WAY_SAG_PER_RADIUS:g} particle radius "
                   f"({1e3 * ONE_WAY_SAG_PER_RADIUS * r:.1f} mm of r = {1e3 * r:.1f} mm): the belt's shape moves sag "
                   "and loads (one-way sag 1.5-5 % off two-way at 0.5-1 radius, benchmarks/fidelity_geometries.py)"
                   if two_way else
                   f"the predicted sag ({1e3 * sag:.1f} mm) stays below {ONE_WAY_SAG_PER_RADIUS:g} particle "
                   f"radius ({1e3 * ONE_WAY_SAG_PER_RADIUS * r:.1f} mm of r = {1e3 * r:.1f} mm): below it the "
                   "belt's shape moves sag and loads by less than the 2 % "
                   "target (one-way sag 1.5-5 % off at 0.5-1 radius, benchmarks/fidelity_geometries.py)"))
    if mode == "two-way":
        ch.set("coupling.startup", "coupled",
               f"couple while the belt starts (time spent anyway): {startup_cost_text()}; its loads agreed with the "
               "rigid start-up's within the run-to-run scatter (benchmarks/two_way_cost.py)")
        got = startup_cost()
        most = max((it for _, it in got.values()), default=None) if got else None
        ch.set("coupling.relaxation", "damped",
               "a constant factor, lowered only when the iteration overshoots: the coupling map's gain is -0.05 to "
               "+0.53 on the seed scene over 2-30 kN and 0-6 m/s (docs/stability.md, map 4), but -1.3 to -2.1 for a "
               "standing belt under a deep ore bed (the scene corpus's c05), where 0.7 oscillates; Aitken's factor, "
               "estimated from noisy residuals, fell to 0.09-0.13 on a fabric belt and left it 7-10 % from its "
               "answer after 6 iterations (constant 0.7: converged within noise at 3)")
        ch.set("coupling.relaxation_factor", RELAXATION_FACTOR,
               f"{RELAXATION_FACTOR:g}: the error shrinks to 0.3-0.67 of itself per iteration over the measured gains, "
               "and a window's noise reaches the wall damped")
        resting = v * d["average_time"] < 2 * r
        gain = coupling_gain(v, m["cross_section"] * m["bulk_density"], b["tension"])
        fast = iterations_for_gain(gain)
        ch.set("coupling.max_iterations", MAX_ITERATIONS_RESTING if resting else fast,
               f"room for the iterations the noise drives: {most if most else 'up to 4'} at most over the "
               f"benchmark's geometries (docs/{GEOMETRY_ROWS.name}); the loop ends as soon as shape and load are "
               "steady within their noise, so a run rarely uses them (the default 2 stopped a fabric belt one "
               "iteration short, 7.5 % against its bound 6.6 %)"
               + (f"; {fast} on this moving bed: its gain J = m' v^2 / T = {gain:.2f} leaves "
                  f"{1 - RELAXATION_FACTOR * (1 - min(gain, GAIN_MEASURED_MAX)):.2f} of the error per update, not "
                  f"{1 - RELAXATION_FACTOR:.1f} (docs/stability.md map 4)" if fast > MAX_ITERATIONS and not resting
                  else "")
               + (f"; {MAX_ITERATIONS_RESTING} for a resting bed (it moves {1e3 * v * d['average_time']:.0f} mm in a "
                  "window, less than a particle diameter): one window measures its noise between windows, and a "
                  "standing ore belt of the scene corpus needed 6 of 6 and more beside another run"
                  if resting else ""))
    else:
        ch.set("coupling.startup", "rigid", "one-way: the wall stays as built")
        ch.set("coupling.max_iterations", 1, "one-way: one window on the rigid wall")
        ch.set("coupling.relaxation", COUPLING.keys["relaxation"].default, "one-way: the wall never moves")
        ch.set("coupling.relaxation_factor", COUPLING.keys["relaxation_factor"].default, "one-way: the wall never moves")
