"""The pouch's bulk for the DEM: how many particles the cross-section is, where they are poured
(above the opening between the edges, falling into the pouch), and the DemScene (periodic along
the belt, the belt's speed as the wall's surface velocity)."""
from __future__ import annotations

import math

import numpy as np

from adapters.interfaces import G, DemScene

from ...case.data import derived
from ..pipe.dem import INSERT_FRACTION, material, particle_volume
from .geometry import reference


def period(case) -> float:
    p = case["pouch"]
    return p["pitch"] * p["spans"]


def particle_estimate(case) -> float:
    m = case["bulk"]
    return m["cross_section"] * m["bulk_density"] * period(case) / m["density"] / particle_volume(m)


def particle_count(case) -> int:
    return int(round(particle_estimate(case)))


def cross_section_of(case, n_particles: int) -> float:
    """The bulk's cross-section ``n_particles`` make at bulk.bulk_density [m^2]."""
    m = case["bulk"]
    return n_particles * particle_volume(m) * m["density"] / (m["bulk_density"] * period(case))


def fill_box(case, n_particles: int) -> np.ndarray:
    """Where one pour inserts: over the cell's length, across the opening one particle clear of the edges,
    from a radius above the edges up to the height that holds a pass at the random insertion's solid
    fraction."""
    m, d = case["bulk"], case["dem"]
    r, L = m["radius"], period(case)
    half = case["pouch"]["spacing"] / 2 - 1.5 * r
    per_pass = n_particles / d["fill_passes"] * particle_volume(m)
    height = max(4 * r, per_pass / (INSERT_FRACTION * L * 2 * half))
    return np.array([[0.0, L], [-half, half], [r, r + height]])


def pass_time(case) -> float:
    """Settling between two pours (s): 1.5 x the free fall from the pour's top to the pouch's bottom."""
    ref = reference(case)
    top = fill_box(case, particle_count(case))[2, 1]
    return 1.5 * math.sqrt(2.0 * (top + ref.depth) / G)


def bed_pressure(case) -> tuple[str, float, str]:
    """The overlap pre-flight's pressure at the bed's bottom: the reference fill's depth at rest."""
    ref = reference(case)
    h = ref.depth + ref.level
    return "bulk", case["bulk"]["bulk_density"] * G * h, f"bed depth {h:.3g} m in the pouch at rest"


def box(case) -> np.ndarray:
    """The DEM box: one period along x; across and below the pouch with room for its deflection, above
    it the pours."""
    ref, L = reference(case), period(case)
    y, z, _, _ = ref.shape(np.linspace(0.0, case["belt"]["width"], 201))
    room = 2 * derived(case).belt_thickness + 2 * case["bulk"]["radius"] + 0.05 * case["pouch"]["pitch"]
    top = fill_box(case, particle_count(case))[2, 1] + 2 * case["bulk"]["radius"]
    return np.array([[0.0, L], [y.min() - room, y.max() + room], [z.min() - room, top]])


def dem_scene(case, n_particles) -> DemScene:
    m, d = case["bulk"], case["dem"]
    return DemScene(box(case), material(case), d["timestep"], fill_region=fill_box(case, n_particles),
                    fill_count=n_particles, seed=m["seed"], fill_passes=d["fill_passes"], fill_pass_time=pass_time(case),
                    periodic=(True, False, False), lost_particles="count", native_commands=list(d["extra_commands"]))
