"""DEM wall forces -> FE nodal forces (numpy only), chosen by ``transfer.method``.

Methods (see each module's docstring for what it preserves):
- ``paper``: the seed's weight factors (``paper.py``), facet forces summed per element;
- ``consistent``: exact integral N_k t dA, traction constant per facet (``consistent.py``);
- ``contact``: each contact force through N_k at its contact point (``contact.py``).

``nodal_forces`` builds the linear map and applies it; a coupler that keeps the belt shape
for several windows can call ``build_operator`` once and ``.apply`` every window.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .consistent import consistent_operator, facet_images
from .contact import contact_operator, surface_points
from .linear_map import TransferOperator
from .paper import element_weight_centroids, paper_operator, weight_factors

METHODS = ("paper", "consistent", "contact")

__all__ = ["METHODS", "Contacts", "TransferOperator", "build_operator", "nodal_forces", "compare_methods",
           "force_and_moment", "facet_images", "surface_points", "weight_factors",
           "element_weight_centroids"]


@dataclass
class Contacts:
    facet: np.ndarray  # (C,) int64 facet (= LIGGGHTS triangle) id
    point: np.ndarray  # (C, 3) contact point, m
    force: np.ndarray  # (C, 3) force of the particle on the wall, N

    def __post_init__(self):
        self.facet = np.asarray(self.facet, dtype=np.int64).reshape(-1)
        self.point = np.asarray(self.point, dtype=np.float64).reshape(-1, 3)
        self.force = np.asarray(self.force, dtype=np.float64).reshape(-1, 3)
        if not (len(self.facet) == len(self.point) == len(self.force)):
            raise ValueError("Contacts arrays must all have C rows")


def _check_method(method):
    if method not in METHODS:
        raise ValueError(f"unknown transfer method {method!r}; allowed: {', '.join(METHODS)}")


def build_operator(mesh, facets, method: str = "paper", contacts: Contacts | None = None,
                   order: int = 4) -> TransferOperator:
    _check_method(method)
    if method == "paper":
        return paper_operator(mesh, facets)
    if method == "consistent":
        return consistent_operator(mesh, facets, order)
    if contacts is None:
        raise ValueError("method 'contact' needs contacts=Contacts(facet, point, force)")
    return contact_operator(mesh, facets, contacts.facet, contacts.point)


def nodal_forces(mesh, facets, facet_forces=None, method: str = "paper", contacts: Contacts | None = None,
                 order: int = 4) -> np.ndarray:
    """(N, 3) nodal forces, N, on ``mesh.nodes`` (shared nodes summed)."""
    _check_method(method)
    if method == "contact":
        return build_operator(mesh, facets, method, contacts).apply(contacts.force)
    if facet_forces is None:
        raise ValueError(f"method {method!r} needs facet_forces (F, 3)")
    return build_operator(mesh, facets, method, order=order).apply(facet_forces)


def force_and_moment(points, forces, about=(0.0, 0.0, 0.0)):
    """Total force (3,) and moment about ``about`` (3,) of forces (n, 3) acting at points (n, 3)."""
    f = np.asarray(forces, dtype=np.float64).reshape(-1, 3)
    r = np.asarray(points, dtype=np.float64).reshape(-1, 3) - np.asarray(about, dtype=np.float64)
    return f.sum(axis=0), np.cross(r, f).sum(axis=0)


def compare_methods(mesh, facets, facet_forces, order: int = 4) -> dict:
    """How far ``paper`` departs from ``consistent`` for these facet forces (summary figures).

    rel_l2: |f_paper - f_consistent| / |f_consistent| over all nodal components;
    rel_max: largest nodal difference / largest consistent nodal force (vector norms);
    moment_rel: |M_paper - M_consistent| / (|F| * mesh diagonal), moments about the centroid.
    """
    fp = nodal_forces(mesh, facets, facet_forces, "paper")
    fc = nodal_forces(mesh, facets, facet_forces, "consistent", order=order)
    c = mesh.nodes.mean(axis=0)
    Fp, Mp = force_and_moment(mesh.nodes, fp, c)
    Fc, Mc = force_and_moment(mesh.nodes, fc, c)
    diag = float(np.linalg.norm(np.ptp(mesh.nodes, axis=0)))
    scale = max(float(np.linalg.norm(Fc)) * diag, 1e-300)
    d = np.linalg.norm(fp - fc, axis=1)
    return {
        "n_facets": int(len(facets)),
        "n_nodes": int(len(mesh.nodes)),
        "rel_l2": float(np.linalg.norm(fp - fc) / max(np.linalg.norm(fc), 1e-300)),
        "rel_max": float(d.max() / max(np.linalg.norm(fc, axis=1).max(), 1e-300)),
        "worst_node": int(np.argmax(d)),
        "force_rel": float(np.linalg.norm(Fp - Fc) / max(np.linalg.norm(Fc), 1e-300)),
        "moment_rel": float(np.linalg.norm(Mp - Mc) / scale),
    }
