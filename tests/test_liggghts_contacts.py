"""Particle-belt contacts from the real LIGGGHTS 3.8 binary (compute wall/gran/local +
dump local): on a settled bed they carry the same load as the mesh's per-triangle forces,
lie on the belt, map to nodal forces without losing force, and leave the belt swappable; in a
periodic box a contact with a periodic image of a facet comes back on the facet itself."""
import numpy as np
import pytest

from adapters import liggghts_scripts as S
from adapters.liggghts_adapter import LiggghtsDEM, facet_image_shift
from adapters.liggghts_dump_local import read_local_dump
from adapters.interfaces import DemMaterial, DemScene, Plane
from coupler.transfer import Contacts, nodal_forces
from coupler.transfer.contact import reference_coords
from meshes.facets import facets_from_mesh
from meshes.plate_geometry import plate_mesh

R = 0.006


def scene():
    L, W = 0.2, 0.1
    mat = DemMaterial(R, 2650.0, 5e7, 0.25, 0.4, 0.5, 0.0)
    return DemScene(np.array([[-0.02, L + 0.02], [-0.02, W + 0.02], [-0.02, 0.15]]), mat, 4e-5,
                    side_walls=[Plane(0, 0.0), Plane(0, L), Plane(1, 0.0), Plane(1, W)],
                    fill_region=np.array([[0, L], [0, W], [2 * R, 0.1]]), fill_fraction=0.3)


def _check_contacts(cs, n_facets):
    assert cs.facet.min() >= 0 and cs.facet.max() < n_facets
    # The belt is the plane z = 0: contact points lie on it (within the particle radius; in
    # fact exactly, they are the closest points of the triangles to the particle centres) ...
    assert np.all(np.abs(cs.point[:, 2]) <= R)
    assert np.all(np.abs(cs.point[:, 2]) < 1e-9)
    # ... below the centre, at the centre-to-wall distance radius - overlap.
    assert np.allclose(cs.centre[:, 2] - cs.point[:, 2], R - cs.overlap, atol=1e-9)
    assert np.allclose(cs.centre[:, :2], cs.point[:, :2], atol=1e-9)
    # Force of the particles ON the belt: pushed down.
    assert cs.force[:, 2].sum() < 0
    assert np.allclose(cs.force.sum(axis=0), cs.totals.mean(axis=0), rtol=1e-12, atol=1e-12)


def test_contacts_carry_the_mesh_load_and_keep_swap_working(tmp_path):
    mesh = plate_mesh(0.2, 0.1, 0.025, "quad9")
    fac = facets_from_mesh(mesh, "coarse")
    nf = len(fac.parent)
    dem = LiggghtsDEM(tmp_path, scene())
    try:
        dem.start(fac)
        dem.advance(0.3, "settle")
        weight = dem.atoms * 4 / 3 * np.pi * R**3 * 2650.0 * 9.81
        ff = dem.average_forces(0.02, 0.002)
        start = dem.step
        cs = dem.average_contacts(0.02, 0.002)
        assert cs.n_samples == ff.n_samples == 10
        # The set-up step of the run (start) is discarded: one sample per interval after it.
        assert start % 50 == 0 and cs.steps.tolist() == [start + 50 * k for k in range(1, 11)]
        _check_contacts(cs, nf)
        F_mesh, F_cont = ff.mean.sum(axis=0), cs.force.sum(axis=0)
        # Two different windows of a settled bed, not the same time samples: the total
        # fluctuates by ~0.2-0.9 % of the weight per sample (std_total) and relaxes slowly;
        # 10-sample means of successive windows agree to ~0.05 % here. 1 % of |F| is well
        # clear of that noise yet catches a sign or 1/n_samples error, a spurious set-up
        # sample (+10 %) or contacts missing from the dump (one contact ~ 1 % of the load).
        assert np.linalg.norm(F_cont - F_mesh) <= 0.01 * np.linalg.norm(F_mesh)
        assert F_cont[2] == pytest.approx(-weight, rel=0.01)
        # The contact transfer conserves the total force.
        f_nodes = nodal_forces(mesh, fac, method="contact", contacts=Contacts(cs.facet, cs.point, cs.force))
        assert np.allclose(f_nodes.sum(axis=0), F_cont, rtol=1e-12, atol=1e-12 * np.linalg.norm(F_cont))
        # The compute and dump are gone: the belt can be swapped, contacts sampled again
        # (now on the new mesh's ids), and forces averaged as before.
        fac2 = facets_from_mesh(mesh, "fine")
        nf2 = len(fac2.parent)
        dem.set_wall(fac2, relax=0.01)
        cs2 = dem.average_contacts(0.02, 0.002)
        _check_contacts(cs2, nf2)
        assert cs2.force.sum(axis=0)[2] == pytest.approx(-weight, rel=0.01)
        dem.set_wall(fac, relax=0.01)
        ff2 = dem.average_forces(0.02, 0.002)
        assert ff2.mean.sum(axis=0)[2] == pytest.approx(-weight, rel=0.01)
    finally:
        dem.close()
    # Every contact dump holds the 13 documented columns.
    snap = read_local_dump(sorted((tmp_path / "contacts").glob("*.txt"))[0])[0]
    assert len(snap.columns) == S.N_CONTACT_COLUMNS == snap.data.shape[1]


def test_read_local_dump_empty_and_several_snapshots(tmp_path):
    head = "ITEM: TIMESTEP\n{s}\nITEM: NUMBER OF ENTRIES\n{n}\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\n" \
           "ITEM: ENTRIES c_a[1] c_a[2]\n"
    p = tmp_path / "d.txt"
    p.write_text(head.format(s=10, n=0) + head.format(s=20, n=2) + "1 2\n3 4.5\n")
    a, b = read_local_dump(p)
    assert (a.step, a.data.shape, b.step) == (10, (0, 2), 20)
    assert b.columns == ["c_a[1]", "c_a[2]"] and b.data.tolist() == [[1, 2], [3, 4.5]]
    p.write_text(head.format(s=20, n=3) + "1 2\n")
    with pytest.raises(ValueError):
        read_local_dump(p)


def test_facet_image_shift_moves_points_by_whole_periods_to_their_facet():
    box = np.array([[0.0, 0.4], [-0.1, 0.1], [-0.05, 0.2]])
    # reported point, centroid of its facet (facets 0.02 m: far below half of either period)
    p = np.array([[0.001, 0.0, 0.01],    # facet across the x seam: +0.4
                  [0.399, 0.095, 0.0],   # facet across both seams: -0.4 in x, -0.2 in y
                  [0.2, 0.0, 0.0],       # own facet: no shift
                  [0.1, 0.0, 0.19]])     # z is not periodic: never shifted
    c = np.array([[0.39, 0.0, 0.0], [0.01, -0.09, 0.0], [0.21, 0.01, 0.0], [0.1, 0.0, -0.04]])
    got = facet_image_shift(p, c, box, (True, True, False))
    assert np.array_equal(got, [[0.4, 0, 0], [-0.4, -0.2, 0], [0, 0, 0], [0, 0, 0]])
    assert np.array_equal(facet_image_shift(p, c, box, (False, False, False)), np.zeros((4, 3)))


def test_contacts_across_the_periodic_seam_lie_on_their_facets(tmp_path):
    """A plate bent into a ridge over the periodic x seam (as the deformed two-way plate is, on its
    supports), with particles on the ridge: LIGGGHTS meets the facet on the far side of the seam
    through its periodic image and reports the point beside the particle, a period away from that
    facet (shape functions extrapolated to xi ~ -15 if used as is)."""
    L, W, slope = 0.2, 0.1, 0.1
    mesh = plate_mesh(L, W, 0.025, "quad9")  # x = L / 2 is an element edge: the wall is exactly the V
    mesh.nodes[:, 2] = slope * np.abs(mesh.nodes[:, 0] - L / 2)
    fac = facets_from_mesh(mesh, "coarse")
    top = slope * L / 2
    # Centres 0.3 mm either side of the ridge: inside the wedge (half-width R sin(atan(slope)) = 0.6 mm)
    # where the ridge line is the closest point of both facets; 10 um overlap, a row along y.
    xs = [0.0003, L - 0.0003] * 2
    atoms = [f"create_atoms 1 single {x:.9g} {0.01 + 0.025 * i:.9g} {top + R - 1e-5:.9g} units box"
             for i, x in enumerate(xs)] + [f"set atom * diameter {2 * R}", "set atom * density 2650"]
    mat = DemMaterial(R, 2650.0, 5e7, 0.25, 0.4, 0.5, 0.0)
    sc = DemScene(np.array([[0.0, L], [0.0, W], [-0.02, 0.1]]), mat, 4e-5, periodic=(True, True, False),
                  native_commands=atoms)
    dem = LiggghtsDEM(tmp_path, sc)
    try:
        dem.start(fac)
        dem.advance(0.002, "touch")
        cs = dem.average_contacts(0.004, 0.002)
    finally:
        dem.close()
    assert len(cs.facet) == cs.n_samples * len(xs)  # every particle touches the ridge once in each sample
    # Each point on its own facet: barycentric coordinates in [0, 1] and on its plane (round-off of
    # the dump's 12 digits: 1e-9 of the 0.2 m plate) ...
    v = fac.vertices[cs.facet]
    e1, e2, d = v[:, 1] - v[:, 0], v[:, 2] - v[:, 0], cs.point - v[:, 0]
    n = np.cross(e1, e2)
    n /= np.linalg.norm(n, axis=1)[:, None]
    assert np.abs(np.einsum("nd,nd->n", d, n)).max() < 1e-9
    bary = np.array([np.linalg.lstsq(np.stack([a, b], 1), r, rcond=None)[0] for a, b, r in zip(e1, e2, d)])
    assert bary.min() > -1e-9 and (bary.sum(axis=1)).max() < 1 + 1e-9
    # ... inside its element: quad9 reference coordinates within [-1, 1].
    assert np.abs(reference_coords(mesh, fac, cs.facet, cs.point)).max() < 1 + 1e-9
    # Some contacts were made through the seam (LIGGGHTS 3.8: those right of it, on the facet left
    # of it): their centre is the particle's image one period away, beside the point (both moved
    # together). The particles move by a few um in these 6 ms: 10 um of tolerance.
    across = (cs.centre[:, 0] < 0.0) | (cs.centre[:, 0] > L)
    assert across.sum() >= cs.n_samples
    assert np.allclose(cs.centre[across, 0], L + 0.0003, atol=1e-5)
    assert np.abs(cs.centre - cs.point)[:, :2].max() < R
    # The ridge is an element edge, every contact lies on it: all the load goes to the nodes on the
    # seam (x = 0 or L), none is extrapolated onto interior nodes.
    f_nodes = nodal_forces(mesh, fac, method="contact", contacts=Contacts(cs.facet, cs.point, cs.force))
    seam = np.isclose(mesh.nodes[:, 0], 0.0) | np.isclose(mesh.nodes[:, 0], L)
    total = np.linalg.norm(cs.force.sum(axis=0))
    assert total > 0 and np.abs(f_nodes[~seam]).max() < 1e-9 * total
    assert np.allclose(f_nodes.sum(axis=0), cs.force.sum(axis=0), rtol=1e-12, atol=1e-12 * total)
