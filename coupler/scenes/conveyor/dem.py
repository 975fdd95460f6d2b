"""The conveyor's bed: the particle count of the load cross-section, the DemScene (the pour between
skirt boards over the periodic cell) and the overlap pre-flight's bed pressure."""
from __future__ import annotations

import math

import numpy as np

from adapters.interfaces import G, DemMaterial, DemScene, Plane

from ...baselines import analytic
from ...case.data import derived


def particle_count(case) -> int:
    b, m = case["belt"], case["bulk"]
    vol = m["cross_section"] * b["pitch"] * b["spans"] * m["bulk_density"] / m["density"]
    return int(round(vol / (4.0 / 3.0 * math.pi * m["radius"] ** 3)))  # sizes checked by the budget first


def dem_scene(case, n_particles) -> DemScene:
    b, m, d = case["belt"], case["bulk"], case["dem"]
    L, B, r, t = b["pitch"] * b["spans"], b["width"], m["radius"], derived(case).belt_thickness
    lam = math.radians(b["troughing_angle_deg"])
    edge_z = (B / 2) * math.sin(lam) + t
    # Random insertion jams near a solid fraction of 0.3: pour from a region filled to 0.22.
    fill_h = n_particles * 4.0 / 3.0 * math.pi * r**3 / (0.22 * m["fill_width"] * L)
    z0 = t + 2 * r
    box = np.array([[0.0, L], [-(B / 2 + 0.15), B / 2 + 0.15],
                    [-0.1 - 0.05 * b["pitch"], max(z0 + fill_h, edge_z) + 5 * r]])
    fill = np.array([[0.0, L], [-m["fill_width"] / 2, m["fill_width"] / 2], [z0, z0 + fill_h]])
    mat = DemMaterial(r, m["density"], m["youngs_modulus"], m["poisson_ratio"], m["restitution"],
                      m["friction"], 0.0, belt_friction=m["belt_friction"],
                      rolling_friction=m["rolling_friction"])
    # Skirt boards along the DIN usable width hold the poured bed until the belt starts,
    # as at a loading point; without them the falling stream spills over the belt edges.
    c = b["centre_roll"] / 2 + b["roll_gap"] / 2
    s_skirt = (0.9 * B - 0.05) / 2
    y_skirt = c + (s_skirt - c) * math.cos(lam) if s_skirt > c else s_skirt
    # Particles may leave an open belt: the coupler counts them (lost-particle guard).
    return DemScene(box, mat, d["timestep"], fill_region=fill, fill_count=n_particles, seed=m["seed"],
                    temporary_walls=[Plane(1, -y_skirt), Plane(1, y_skirt)],
                    periodic=(True, False, False), lost_particles="count",
                    native_commands=list(d["extra_commands"]))


def bed_pressure(case) -> tuple[str, float, str]:
    """The overlap pre-flight's pressure at the deepest point of the load: a triangular profile
    of area A over the usable width (coupler/preflight/overlap.py)."""
    b, m = case["belt"], case["bulk"]
    h = 2.0 * m["cross_section"] / analytic.usable_width(b["width"])
    return "bulk", m["bulk_density"] * G * h, f"bed depth 2 A / b = {h:.3g} m"
