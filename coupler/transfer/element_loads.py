"""The DEM's load on the belt per FE element: the facet forces of each element summed (the first
step of the seed's transfer, before its weight factors split them over the nodes) and divided by
the element's wall area, as a traction and as its pressure and shear on the wall.

Why a file of its own: the element traction is what another FE code takes as a surface load (one
value per element, ANSYS' SFE), and the pressure across the belt is what the analytic models
(Krause/Hettler's, DIN 22101's trough loading) describe; the nodal forces of nodal_forces.csv
depend on the transfer method, these do not.

    element_loads(facets, forces) -> ElementLoads   # plain arrays, one row per element with facets
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ElementLoads:
    element: np.ndarray  # (E,) int64 global element number (the STL's element ids)
    centroid: np.ndarray  # (E, 3) area-weighted centroid of its wall facets [m]
    area: np.ndarray  # (E,) wall area of its facets [m^2]
    force: np.ndarray  # (E, 3) the bulk's force on it [N]
    normal: np.ndarray  # (E, 3) unit normal of its wall (the facets' area vectors summed)
    pressure: np.ndarray  # (E,) -force . normal / area [Pa]: positive where the bulk presses along -normal
    shear: np.ndarray  # (E,) |tangential force| / area [Pa]

    @property
    def traction(self) -> np.ndarray:
        """(E, 3) force / area [Pa]."""
        return self.force / self.area[:, None]


def element_loads(facets, forces: np.ndarray) -> ElementLoads:
    """Sum the facet forces (F, 3) [N] of ``facets`` (a FacetMesh: vertices, parent) per parent element.
    The wall normal of an element is the sum of its facets' area vectors (the STL's orientation: the
    belt's side the bulk rests on for the scenes' walls)."""
    forces = np.asarray(forces, dtype=float).reshape(-1, 3)
    if len(forces) != len(facets):
        raise ValueError(f"{len(forces)} facet forces for {len(facets)} facets")
    elements, which = np.unique(facets.parent, return_inverse=True)

    def per_element(w):  # (F,) or (F, 3) summed over each element's facets
        out = np.zeros((len(elements),) + w.shape[1:])
        np.add.at(out, which, w)
        return out

    av = facets.area_vectors()
    a = np.linalg.norm(av, axis=1)
    area, force = per_element(a), per_element(forces)
    normal = per_element(av)
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    centroid = per_element(a[:, None] * facets.centroids()) / area[:, None]
    fn = np.einsum("ij,ij->i", force, normal)
    tangential = force - fn[:, None] * normal
    # + 0.0: an unloaded element's pressure is 0, not -0
    return ElementLoads(elements, centroid, area, force, normal, -fn / area + 0.0,
                        np.linalg.norm(tangential, axis=1) / area)
