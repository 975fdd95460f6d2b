"""The lost-particle guard: particles behind the wall or out of the domain.

Walls are two-sided and re-imported whole, so a shape update that moves the surface
past a particle centre puts the particle behind the belt, where it falls away; a jump
into the bed launches particles out of the box (the DEM deletes them). Both are counted
every iteration against the particles that were on the wall when it started moving.
"""
from __future__ import annotations

import numpy as np


def count(particles, facets, reference: int, radius: float) -> dict:
    """Particles whose centre is more than radius/2 behind the nearest facet (within the
    wall's horizontal extent), and the deficit against `reference` (left the domain)."""
    from scipy.spatial import cKDTree

    p = particles.position
    left = max(0, reference - len(p))
    behind = 0
    if len(p):
        c, n = facets.centroids(), facets.normals()
        lo = facets.vertices[:, :, :2].reshape(-1, 2).min(axis=0)
        hi = facets.vertices[:, :, :2].reshape(-1, 2).max(axis=0)
        _, idx = cKDTree(c[:, :2]).query(p[:, :2])
        signed = np.einsum("ij,ij->i", p - c[idx], n[idx])
        inside = np.all((p[:, :2] >= lo) & (p[:, :2] <= hi), axis=1)
        behind = int(np.count_nonzero(inside & (signed < -0.5 * radius)))
    return {"particles": int(len(p)), "behind_wall": behind, "left_domain": int(left),
            "lost_fraction": (behind + left) / max(reference, 1)}
