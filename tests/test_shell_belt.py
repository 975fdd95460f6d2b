"""Troughed belt (3 spans, seed geometry B = 0.8, a = 1, λ = 30°, l_M = 0.315) under
self-weight only: global equilibrium and mirrored bearing loads.

Both are exact properties of the discrete linear system (rigid translations lie in the
kernel of K; the mesh and supports are mirror-symmetric about y = 0), so only LU
round-off remains: the bound of 1e-8 relative is ~1e4 times the observed error.
"""
import numpy as np
import pytest

from adapters.dolfinx_shell import ShellMaterial, ShellModel, Support
from coupler.baselines.bearing_loads import bearing_loads
from meshes.belt_geometry import belt_mesh

MAT = ShellMaterial(E_L=1.2e10, E_T=1e8, G_LT=3e7, G_13=1e7, G_23=1e7, nu_LT=0.3,
                    thickness=0.015, mass_per_area=33.0)


@pytest.fixture(scope="module", params=["quad9", "triangle6"])
def belt(request):
    bm = belt_mesh(0.8, 1.0, 3, 30.0, 0.315, gap=0.01, h=0.1, layer=0.1, h_layer=0.05,
                   cell_type=request.param)
    sup = [Support(r.nodes, (1, 2)) for r in bm.rolls]  # rolls: radial + axial, free along x
    sup.append(Support(bm.roll(0, 2).nodes, (0,)))  # one axial fix (rigid-body mode)
    model = ShellModel(bm.mesh, MAT, sup, tension=10e3)
    return bm, model, model.solve(self_weight=True)


def test_weight_balance(belt):
    bm, model, sol = belt
    W = MAT.mass_per_area * 9.81 * bm.width * bm.pitch * bm.n_spans
    assert model.weight[2] == pytest.approx(-W, rel=1e-12)
    assert sol.reactions[:, 2].sum() == pytest.approx(W, rel=1e-8)
    assert abs(sol.reactions[:, 0].sum()) < 1e-8 * W and abs(sol.reactions[:, 1].sum()) < 1e-8 * W
    # the loads seen by the rolls carry the same total
    tot = sum(sum(rl.force[2] for rl in st["rolls"]) for st in bearing_loads(sol.reactions, bm.mesh.nodes, bm.rolls))
    assert -tot == pytest.approx(W, rel=1e-8)


def test_mirrored_bearing_loads(belt):
    bm, model, sol = belt
    for st in bearing_loads(sol.reactions, bm.mesh.nodes, bm.rolls):
        scale = max(st["Fr2a"], abs(st["Fa1"]))
        assert abs(st["Fr1a"] - st["Fr3a"]) < 1e-8 * scale
        assert abs(st["Fr1b"] - st["Fr3b"]) < 1e-8 * scale
        assert abs(st["Fa1"] + st["Fa3"]) < 1e-8 * scale
        assert abs(st["Fr2a"] - st["Fr2b"]) < 1e-8 * scale
        assert abs(st["Fa2"]) < 1e-8 * scale
        assert st["Fa1"] < 0 < st["Fa3"]  # material/belt slides down the wings toward the centre


def test_roll_lines(belt):
    bm, _, _ = belt
    assert len(bm.rolls) == 3 * (bm.n_spans + 1)
    for r in bm.rolls:
        assert len(r.nodes) >= 3
        assert r.axis[1] > 0
        L = np.linalg.norm(r.bearing_a - r.bearing_b)
        assert L == pytest.approx(0.315, rel=1e-9)


def test_many_loads_at_once_give_each_load_alone(belt):
    """solve_many (one multi-right-hand-side solve of the factor, the error bars' samples) against
    solve, load by load: the same LU factor on the same right-hand sides, so the displacements and
    reactions agree to round-off (1e-10 relative; seen: equal to the last bit)."""
    bm, model, _ = belt
    rng = np.random.default_rng(5)
    loads = [np.column_stack([rng.normal(0, 1, len(bm.mesh.nodes)), rng.normal(0, 1, len(bm.mesh.nodes)),
                              -rng.uniform(0, 20, len(bm.mesh.nodes))]) for _ in range(3)]
    one = [model.solve(f, self_weight=True) for f in loads]
    many = model.solve_many(loads, self_weight=True)
    assert len(many) == 3
    for a, b in zip(one, many):
        assert np.abs(a.u - b.u).max() <= 1e-10 * np.abs(a.u).max()
        assert np.abs(a.reactions - b.reactions).max() <= 1e-10 * np.abs(a.reactions).max()
        assert np.abs(a.rotations - b.rotations).max() <= 1e-10 * np.abs(a.rotations).max()
