"""Particle-belt contacts from the real LIGGGHTS 3.8 binary (compute wall/gran/local +
dump local): on a settled bed they carry the same load as the mesh's per-triangle forces,
lie on the belt, map to nodal forces without losing force, and leave the belt swappable."""
import numpy as np
import pytest

from adapters import liggghts_scripts as S
from adapters.liggghts_adapter import LiggghtsDEM
from adapters.liggghts_dump_local import read_local_dump
from adapters.interfaces import DemMaterial, DemScene, Plane
from coupler.transfer import Contacts, nodal_forces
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
