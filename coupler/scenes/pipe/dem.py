"""The pipe's bulk for the DEM: how many particles a filling ratio is, where they are poured,
and the DemScene of the closed tube (periodic along the pipe, the belt's speed as the wall's
surface velocity)."""
from __future__ import annotations

import math

import numpy as np

from adapters.interfaces import G, DemMaterial, DemScene

from ...case.data import derived

# Random insertion jams near a solid fraction of 0.3: a 75 % fill needs ~0.45, hence several passes.
INSERT_FRACTION = 0.3


def particle_volume(m) -> float:
    return 4.0 / 3.0 * math.pi * m["radius"] ** 3


def period(case) -> float:
    p = case["pipe"]
    return p["pitch"] * p["spans"]


def inner_area(case) -> float:
    """The pipe's inner cross-section (inside the carrying surface), m^2."""
    return math.pi * case["pipe"]["diameter"] ** 2 / 4.0


def bulk_mass_per_metre(case) -> float:
    """kg/m of bulk the filling ratio asks for (at bulk.bulk_density)."""
    m = case["bulk"]
    return m["fill_ratio"] * inner_area(case) * m["bulk_density"]


def fill_ratio_of(case, n_particles: int) -> float:
    """The filling ratio ``n_particles`` make at bulk.bulk_density."""
    m = case["bulk"]
    return n_particles * particle_volume(m) * m["density"] / (m["bulk_density"] * inner_area(case) * period(case))


def particle_estimate(case) -> float:
    m = case["bulk"]
    return bulk_mass_per_metre(case) * period(case) / m["density"] / particle_volume(m)


def particle_count(case) -> int:
    return int(round(particle_estimate(case)))  # sizes checked by the budget first


def segment_height(fraction: float, radius: float) -> float:
    """Depth of the circular segment holding ``fraction`` of a circle of ``radius`` (m)."""
    lo, hi = 0.0, 2.0 * radius
    for _ in range(60):  # bisection on the segment's area fraction, monotone in its depth
        h = 0.5 * (lo + hi)
        phi = 2.0 * math.acos(max(-1.0, min(1.0, 1.0 - h / radius)))
        if (phi - math.sin(phi)) / (2.0 * math.pi) < fraction:
            lo = h
        else:
            hi = h
    return 0.5 * (lo + hi)


def inner_radius(case) -> float:
    return case["pipe"]["diameter"] / 2.0  # the carrying face


def bed_depth(case) -> float:
    """Depth of the bed at rest in the pipe's bottom (a flat surface at the filling ratio), m."""
    return segment_height(case["bulk"]["fill_ratio"], inner_radius(case))


def bed_pressure(case) -> tuple[str, float, str]:
    """The overlap pre-flight's pressure at the bed's bottom: its depth at rest (coupler/preflight/overlap.py)."""
    h = bed_depth(case)
    return "bulk", case["bulk"]["bulk_density"] * G * h, f"bed depth {h:.3g} m at filling ratio {case['bulk']['fill_ratio']:g}"


def pass_time(case) -> float:
    """Settling between two pours (s): 1.5 x the free fall across the pipe, sqrt(2 D / g); a pour
    after only 0.06 s on the quick case (a bed still falling) added 69 particles of the 488 missing."""
    return 1.5 * math.sqrt(2.0 * case["pipe"]["diameter"] / G)


def material(case) -> DemMaterial:
    m = case["bulk"]
    return DemMaterial(m["radius"], m["density"], m["youngs_modulus"], m["poisson_ratio"], m["restitution"],
                       m["friction"], 0.0, belt_friction=m["belt_friction"], rolling_friction=m["rolling_friction"])


def box(case) -> np.ndarray:
    """The DEM box: one period along x, the pipe with its rolls' room across (the wall must lie inside)."""
    p, L = case["pipe"], period(case)
    # room for the wall's deflection: sag and ovality stay within a few % of the pitch
    R = p["diameter"] / 2 + 2 * derived(case).belt_thickness + 2 * case["bulk"]["radius"] + 0.02 * p["pitch"]
    return np.array([[0.0, L], [-R, R], [-R, R]])


def dem_scene(case, n_particles) -> DemScene:
    """The bulk poured into the tube: insertion in a cylinder one radius inside the carrying surface
    (the particles' surfaces at most touching it), topped up in dem.fill_passes passes while the bed
    settles (one random pass holds ~0.3 solid fraction, a 75 % fill about 0.45)."""
    m, d = case["bulk"], case["dem"]
    r, L = m["radius"], period(case)
    rc = inner_radius(case) - 1.05 * r
    b = box(case)
    fill = np.array([[0.0, L], [-rc, rc], [-rc, rc]])
    return DemScene(b, material(case), d["timestep"], fill_region=fill, fill_count=n_particles, seed=m["seed"],
                    fill_cylinder=(0, (0.0, 0.0), rc), fill_passes=d["fill_passes"], fill_pass_time=pass_time(case),
                    periodic=(True, False, False), lost_particles="count", native_commands=list(d["extra_commands"]))
