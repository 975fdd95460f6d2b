"""The DEM adapter against the real LIGGGHTS 3.8 binary: a settled bed's averaged facet
forces carry its weight, a mesh swap keeps the ids, an input error surfaces with the
log tail and the failing input."""
import numpy as np
import pytest

from adapters.liggghts_adapter import LiggghtsDEM
from adapters.interfaces import DemMaterial, DemScene, Plane
from coupler.errors import EngineError
from meshes.facets import facets_from_mesh
from meshes.plate_geometry import plate_mesh

R = 0.006


def scene(extra=()):
    L, W = 0.2, 0.1
    mat = DemMaterial(R, 2650.0, 5e7, 0.25, 0.4, 0.5, 0.0)
    return DemScene(np.array([[-0.02, L + 0.02], [-0.02, W + 0.02], [-0.02, 0.15]]), mat, 4e-5,
                    side_walls=[Plane(0, 0.0), Plane(0, L), Plane(1, 0.0), Plane(1, W)],
                    fill_region=np.array([[0, L], [0, W], [2 * R, 0.1]]), fill_fraction=0.3,
                    native_commands=list(extra))


def test_bed_weight_and_swap(tmp_path):
    sc = scene()
    mesh = plate_mesh(0.2, 0.1, 0.025, "quad9")
    fac = facets_from_mesh(mesh, "coarse")
    dem = LiggghtsDEM(tmp_path, sc)
    try:
        dem.start(fac)
        dem.advance(0.3, "settle")
        ff = dem.average_forces(0.02, 0.002)
        weight = dem.atoms * 4 / 3 * np.pi * R**3 * 2650.0 * 9.81
        assert dem.atoms > 500
        # A settled bed on frictionless side walls: the belt carries the whole weight.
        # 1 % allows for the residual motion of a bed settled for 0.3 s.
        assert ff.mean.sum(axis=0)[2] == pytest.approx(-weight, rel=0.01)
        assert ff.n_samples == 10
        # Same surface, another triangulation: ids are re-read, the load is unchanged.
        fac2 = facets_from_mesh(mesh, "fine")
        dem.set_wall(fac2, relax=0.01)
        ff2 = dem.average_forces(0.02, 0.002)
        assert ff2.mean.shape == (len(fac2.parent), 3)
        assert ff2.mean.sum(axis=0)[2] == pytest.approx(-weight, rel=0.01)
    finally:
        dem.close()
    assert (tmp_path / "replay.in").read_text().count("include") == 5


def test_liggghts_error_has_log_tail_and_input(tmp_path):
    mesh = plate_mesh(0.2, 0.1, 0.05, "triangle6")
    fac = facets_from_mesh(mesh)
    dem = LiggghtsDEM(tmp_path, scene(extra=["fix broken all no/such/style"]))
    with pytest.raises(EngineError) as err:
        dem.start(fac)
    dem.close()
    msg = str(err.value)
    assert "ERROR" in msg and "no/such/style" in msg
    assert err.value.input_path is not None and err.value.input_path.exists()
    assert "log.liggghts" in msg


@pytest.mark.parametrize("seed", [32452843, 15485867])
def test_a_seed_equal_to_a_template_seed_gets_past_set_up(tmp_path, seed):
    """bulk.seed = 32452843 (the distribution's seed) or 15485867 (the first particle
    template's) is a valid prime and used to abort LIGGGHTS at set-up ("all the random seeds
    ... are different"): the template and distribution seeds now step aside.
    Two size classes, so two templates and a distribution take part."""
    sc = scene()
    sc.seed = seed
    sc.material = DemMaterial(0.8 * R, 2650.0, 5e7, 0.25, 0.4, 0.5, 0.0, size_distribution=((R, 0.5), (0.8 * R, 0.5)))
    sc.fill_fraction = 0.05
    fac = facets_from_mesh(plate_mesh(0.2, 0.1, 0.05, "triangle6"))
    dem = LiggghtsDEM(tmp_path, sc)
    try:
        dem.start(fac)
        dem.advance(0.004, "settle")
        assert dem.atoms > 50  # the pour ran: set-up passed
    finally:
        dem.close()


def test_pour_more_tops_a_bed_up_also_after_a_restart(tmp_path):
    """A bed poured to a count, topped up by pour_more over itself (free space of the fill region
    only): exactly the count asked for joins; and again on a bed read back from a restart, which
    has none of the pour's fixes (pour_more brings its own region, templates and insertion)."""
    import dataclasses

    sc = dataclasses.replace(scene(), fill_fraction=None, fill_count=150)
    fac = facets_from_mesh(plate_mesh(0.2, 0.1, 0.025, "quad9"), "coarse")
    dem = LiggghtsDEM(tmp_path / "a", sc)
    try:
        dem.start(fac)
        dem.advance(0.15, "settle")
        assert dem.atoms == dem.inserted == 150
        assert dem.pour_more(60, 0.1) == 60 and dem.atoms == 210
        cp = dem.checkpoint("topped")
    finally:
        dem.close()
    again = LiggghtsDEM(tmp_path / "b", sc)
    try:
        again.resume(cp, fac)
        assert again.pour_more(40, 0.1) == 40 and again.atoms == 250
        assert again.pour_more(0, 0.1) == 0  # nothing asked: nothing run
    finally:
        again.close()
