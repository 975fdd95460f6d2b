"""Steps every scene shares: facets kept inside a periodic box, facet checks as user
errors, and nodal forces by the chosen transfer method."""
from __future__ import annotations

import numpy as np

from meshes.facets import FacetError, validate_facets

from .. import transfer
from ..errors import MeshError


def keep_in_period(fac, scene):
    """A periodic DEM box is the plate itself: in-plane shell displacements (nm, from
    friction) would push edge vertices out of it, so they are clipped to the period."""
    for ax, per in enumerate(scene.periodic):
        if per:
            np.clip(fac.vertices[:, :, ax], scene.box[ax, 0], scene.box[ax, 1], out=fac.vertices[:, :, ax])
    return fac


def validate(fac, box, path_hint):
    try:
        validate_facets(fac, box=box)
    except FacetError as exc:
        raise MeshError(f"the belt STL for {path_hint} would be altered by LIGGGHTS: {exc}") from None


def nodal_forces(dem, mesh, fac, ff, method, d, nf, timers):
    """Nodal forces by `method`; 'contact' samples the contacts over one more window."""
    if method != "contact":
        return transfer.nodal_forces(mesh, fac, ff.mean, method=method)
    with timers.phase("dem"):
        cs = dem.average_contacts(d["average_time"], d["sample_interval"], nf)
    return transfer.nodal_forces(mesh, fac, method="contact",
                                 contacts=transfer.Contacts(cs.facet, cs.point, cs.force))
