"""The plate's bed: the DemScene (poured over the plate, periodic in x and y or between four side
walls) and the overlap pre-flight's bed pressure."""
from __future__ import annotations

import numpy as np

from adapters.interfaces import G, DemMaterial, DemScene, Plane


def dem_scene(case) -> DemScene:
    p, m, d = case["plate"], case["bulk"], case["dem"]
    L, W, r = p["length"], p["width"], m["radius"]
    sag = max(0.05 * L, 10 * r)
    top = 2 * r + m["fill_height"] + 5 * r
    periodic = m["container"] == "periodic"
    pad = 0.0 if periodic else 3 * r
    box = np.array([[-pad, L + pad], [-pad, W + pad], [-sag, top]])
    fill = np.array([[0.0, L], [0.0, W], [p["thickness"] / 2 + 2 * r, p["thickness"] / 2 + 2 * r + m["fill_height"]]])
    mat = DemMaterial(r, m["density"], m["youngs_modulus"], m["poisson_ratio"], m["restitution"],
                      m["friction"], m["wall_friction"])
    walls = [] if periodic else [Plane(0, 0.0), Plane(0, L), Plane(1, 0.0), Plane(1, W)]
    return DemScene(box, mat, d["timestep"], side_walls=walls, fill_region=fill,
                    periodic=(periodic, periodic, False),
                    fill_fraction=m["fill_fraction"], seed=m["seed"],
                    native_commands=list(d["extra_commands"]))


def bed_pressure(case) -> tuple[str, float, str]:
    """The overlap pre-flight's pressure: the poured mass per plate area, whatever the bed
    settles to (coupler/preflight/overlap.py)."""
    m = case["bulk"]
    return "bulk", m["density"] * m["fill_fraction"] * m["fill_height"] * G, "poured mass per area"

