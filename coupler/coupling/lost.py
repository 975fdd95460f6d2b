"""The lost-particle guard: particles behind the wall, out of the domain, or off the belt's width.

Walls are two-sided and re-imported whole, so a shape update that moves the surface
past a particle centre puts the particle behind the belt, where it falls away; a jump
into the bed launches particles out of the box (the DEM deletes them). Both are counted
every iteration against the particles that were on the wall when it started moving.

An overloaded belt loses material over its edges instead, mostly while its bed slumps at the
start (the conveyor's skirts drop): those particles have left the domain before the loop
begins (inserted - reference). In the loop, particles whose centre is more than a radius
beyond the wall's lateral extent (y, across the belt in every scene) are falling off it.
Both are counted apart (``spilled_at_start``, ``outside_width``, ``spill_fraction``), so that
a spilling load is stopped with advice on the load, not on the wall's moves. Only the running
belt's spill is judged (``running_spill_fraction``: falling off it now, of the particles it
started with): what the pour and the bed's slump lost before the loop is the set-up's, and the
scene reports the load the belt actually carries instead.
"""
from __future__ import annotations

import numpy as np

LATERAL = 1  # the axis across the belt (x runs along it in every scene)


def count(particles, facets, reference: int, radius: float, inserted: int | None = None) -> dict:
    """Particles whose centre is more than radius/2 behind the nearest facet (3D; within the
    wall's horizontal extent), the deficit against `reference` (left the domain), the
    particles more than a radius beyond the wall's lateral extent (spilled over its edges),
    and with `inserted` (all the DEM poured) those already gone when the loop began."""
    from scipy.spatial import cKDTree

    p = particles.position
    left = max(0, reference - len(p))
    behind = outside = 0
    if len(p):
        c, n = facets.centroids(), facets.normals()
        lo = facets.vertices[:, :, :2].reshape(-1, 2).min(axis=0)
        hi = facets.vertices[:, :, :2].reshape(-1, 2).max(axis=0)
        # The nearest facet in 3D, not in plan: over a steep trough's crease (45 deg) the nearest
        # centroid in plan can be a wing facet whose plane passes above a particle lying in the
        # valley, which then counted as behind the wall on an undeformed belt.
        _, idx = cKDTree(c).query(p)
        signed = np.einsum("ij,ij->i", p - c[idx], n[idx])
        inside = np.all((p[:, :2] >= lo) & (p[:, :2] <= hi), axis=1)
        behind = int(np.count_nonzero(inside & (signed < -0.5 * radius)))
        y = p[:, LATERAL]
        outside = int(np.count_nonzero((y < lo[LATERAL] - radius) | (y > hi[LATERAL] + radius)))
    before = 0 if inserted is None else max(0, int(inserted) - reference)
    return {"particles": int(len(p)), "behind_wall": behind, "left_domain": int(left),
            "lost_fraction": (behind + left) / max(reference, 1), "spilled_at_start": before,
            "outside_width": outside, "spill_fraction": (before + outside) / max(reference + before, 1),
            "running_spill_fraction": outside / max(reference, 1)}
