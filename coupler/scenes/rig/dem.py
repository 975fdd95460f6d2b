"""The rig's bed: the CEMA load cross-section in the frames' trough, the gravel's size classes, the
particle count and the DemScene (poured between the Perspex screens)."""
from __future__ import annotations

import math

import numpy as np

from adapters.interfaces import DemMaterial, DemScene, Plane

from ...baselines import trough_beam
from ...case.data import derived


def centre_flat(b) -> float:
    """Width of the flat centre of the trough (centre roll plus the gaps to the wings) of [belt]."""
    return b["centre_roll"] + b["roll_gap"]


def load_cross_section(case) -> dict:
    b, g = case["belt"], case["bulk"]
    return trough_beam.cema_cross_section(b["width"], centre_flat(b), b["troughing_angle_deg"],
                                          g["edge_clearance"], g["surcharge_angle_deg"])


def material(case) -> DemMaterial:
    g = case["bulk"]
    radii = [d / 2 for d in g["diameters"]]
    fr = list(g["mass_fractions"])
    return DemMaterial(min(radii), g["density"], g["youngs_modulus"], g["poisson_ratio"], g["restitution"],
                       g["friction"], g["screen_friction"], belt_friction=g["belt_friction"],
                       rolling_friction=g["rolling_friction"], size_distribution=tuple(zip(radii, fr)))


def particle_estimate(case) -> float:
    g = case["bulk"]
    mass = load_cross_section(case)["A_m2"] * case["rig"]["length"] * g["bulk_density"]
    return mass / g["density"] / material(case).mean_particle_volume()


def particle_count(case) -> int:
    return int(round(particle_estimate(case)))  # sizes checked by the budget first


def dem_scene(case, n_particles) -> DemScene:
    r, b, g, d = case["rig"], case["belt"], case["bulk"], case["dem"]
    L, B, t = r["length"], b["width"], derived(case).belt_thickness
    mat = material(case)
    r_max = max(x for x, _ in mat.sizes())
    lam = math.radians(b["troughing_angle_deg"])
    edge_z = (B / 2 - centre_flat(b) / 2) * math.sin(lam) + t
    # Random insertion jams near a solid fraction of 0.3: pour from a region filled to 0.2,
    # over the loaded width, the screens r_max away.
    vol = n_particles * mat.mean_particle_volume()
    chord = load_cross_section(case)["chord_m"]
    z0 = t + 2 * r_max
    fill_h = vol / (0.2 * chord * (L - 2 * r_max))
    box = np.array([[-0.01, L + 0.01], [-(B / 2 + 0.15), B / 2 + 0.15],
                    [-0.1 - 0.05 * L, max(z0 + fill_h, edge_z) + 5 * r_max]])
    fill = np.array([[r_max, L - r_max], [-chord / 2, chord / 2], [z0, z0 + fill_h]])
    return DemScene(box, mat, d["timestep"], fill_region=fill, fill_count=n_particles, seed=g["seed"],
                    side_walls=[Plane(0, 0.0), Plane(0, L)], periodic=(False, False, False),
                    lost_particles="count", native_commands=list(d["extra_commands"]))

