"""A small bed of the seed's bulk on a flat rigid plate, driven through the DEM adapter:
what the DEM-only maps (time step, stiffness, mesh swaps) share."""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from adapters.interfaces import DemMaterial, DemScene, Plane, rayleigh_time
from adapters.liggghts_adapter import LiggghtsDEM
from meshes.facets import facets_from_mesh
from meshes.plate_geometry import plate_mesh

# The reduced seed case's bulk (cases/three_idlers_quick): r = 16 mm, E = 10 MPa.
SEED_BULK = DemMaterial(0.016, 2650.0, 1.0e7, 0.25, 0.4, 0.6, 0.0, belt_friction=0.6, rolling_friction=0.2)
L, W, DEPTH = 0.4, 0.3, 0.16  # m: plate, and the depth of the pour region (a bed ~ 0.1 m deep)


def plate():
    return plate_mesh(L, W, 0.05, "quad9")


def scene(material: DemMaterial = SEED_BULK, dt_over_rayleigh: float = 0.1, seed: int = 15485863) -> DemScene:
    """Frictionless side walls: the plate carries the whole weight of the bed."""
    r = material.radius
    t_r = rayleigh_time(r, material.density, material.youngs_modulus, material.poisson_ratio)
    box = np.array([[-0.02, L + 0.02], [-0.02, W + 0.02], [-0.05, DEPTH + 0.1]])
    return DemScene(box, material, dt_over_rayleigh * t_r,
                    side_walls=[Plane(0, 0.0), Plane(0, L), Plane(1, 0.0), Plane(1, W)],
                    fill_region=np.array([[0, L], [0, W], [2 * r, DEPTH]]), fill_fraction=0.3, seed=seed,
                    lost_particles="count")


def softened(youngs: float) -> DemMaterial:
    return replace(SEED_BULK, youngs_modulus=youngs)


def bed_weight(n: int, material: DemMaterial = SEED_BULK) -> float:
    return n * 4.0 / 3.0 * np.pi * material.radius**3 * material.density * 9.81


def open_bed(work: Path, sc: DemScene):
    """(LiggghtsDEM started on the flat plate, plate mesh)."""
    work.mkdir(parents=True, exist_ok=True)
    mesh = plate()
    dem = LiggghtsDEM(work, sc)
    dem.start(facets_from_mesh(mesh))
    return dem, mesh


def report(head: str, row: dict, skip=()) -> None:
    """One progress line of a run: `head`, then the row's numbers but those named in `skip`."""
    print(f"  {head}: " + ", ".join(f"{k} {v:.3g}" for k, v in row.items() if isinstance(v, float) and k not in skip),
          flush=True)
