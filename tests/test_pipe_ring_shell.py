"""The shell (DOLFINx) against the ring's closed form (coupler/scenes/pipe/ring.py): a plane
slice of the formed pipe belt (coupler/scenes/pipe/geometry.py, ``ring_mesh``) on its six rolls
as line supports, unilateral, with the forming prestress and its own weight.

The slice: one Q9 cell along x; nu = 0, so nothing couples the ring's bending to x (plane
strain = plane stress, D22 = E t^3 / 12, A22 = E t); u_x and the rotations about y and z held
(the two rotations of the section plane's normal and of the drill), the rotation about x free.
The pipe may turn about its axis on radial rolls: one tangential restraint on the node column
next to the bottom roll, the same in the ring. The ring is given the mesh's geometry (inner
layer on R, the step of 4 t, the outer layer on R + t), EA = A22, and one link at each node
pair of the overlap: radial and unilateral for the shell's sliding ties, a rigid arm (force and
couple) for its welded ties (u_b = u_a + theta_a x (x_b - x_a), theta_b = theta_a): what is left
is the shell's discretisation and its transverse shear (kappa G t with G = 50 E here, so that
shear is negligible: the curved beam has none).

The ring's prestress follows the shell's cylinder_forming_curvature on the step (M0 cos^2 of
its tilt, ``forming_profile="cylinder"``); with a uniform M0 there the forming forces differ by
2.3 % (sliding) and by a third (welded) at every mesh (a modelling choice on the step, not
discretisation).

Tolerances: the differences measured at n_circ = 48 / 96 / 192 (MEASURED below) shrink by a
factor 5 to 6 per halving; the test bounds the coarse mesh at 1.5 x its measured difference and
asks the fine one to be 3 x closer. The slice's statics are checked to 1 % (the restraint's
share is taken from the ring).
"""
import math

import numpy as np
import pytest

from conftest import need

need("dolfinx")  # the project installs DOLFINx (./setup.sh): a failing import fails this module, with how to fix it
from adapters import dolfinx_shell, interfaces  # noqa: E402

from coupler.scenes.pipe.geometry import ring_mesh  # noqa: E402
from coupler.scenes.pipe.ring import ring_solution  # noqa: E402

D, W, T = 0.25, 1.0, 0.0112  # m: the default pipe, an 11.2 mm belt
E = 12 * 8.16 / T ** 3  # Pa: D22 = 8.16 N m, the EP800/4 preset's
MASS = 13.0  # kg/m^2
LENGTH = 0.02  # m, the slice


def shell_forces(n_circ, overlap_model, forming, weight):
    """``overlap_model``: "none" (seamless), "overlap" (sliding, unilateral) or "welded"."""
    from adapters.dolfinx_shell import ShellMaterial, ShellModel, Support, Tie, cylinder_forming_curvature

    tie_model = "welded" if overlap_model == "welded" else "sliding"
    overlap_model = "none" if overlap_model == "none" else "overlap"
    rm = ring_mesh(D, W, T, length=LENGTH, n_x=1, n_circ=n_circ, overlap_model=overlap_model)
    x = rm.mesh.nodes
    n = len(x)
    mat = ShellMaterial(E, E, E / 2, 50 * E, 50 * E, 0.0, T, mass_per_area=MASS)
    roll_nodes = np.concatenate([r.nodes for r in rm.rolls])
    inner = rm.overlap_pairs[:, 0] if len(rm.overlap_pairs) else np.zeros(0, np.int64)
    free = np.setdiff1d(np.arange(n), np.concatenate([roll_nodes, inner]))
    # the column next to the bottom roll's contact line holds the pipe's turning
    psi = rm.node_psi
    th = np.angle(np.exp(1j * psi))
    col = np.unique(np.round(psi[free], 12))
    d = np.abs(np.angle(np.exp(1j * (col + math.pi / 2))))
    psi_r = col[np.argsort(d)[1]] if d.min() < 1e-9 else col[np.argmin(d)]
    res_nodes = free[np.abs(psi[free] - psi_r) < 1e-9]
    e_t = np.array([0.0, -math.sin(psi_r), math.cos(psi_r)])
    sup = [Support(free, components=(0,), rotations=(1, 2)),
           Support(roll_nodes, components=(), rotations=(1, 2)),
           Support(res_nodes, direction=e_t)]
    for r in rm.rolls:
        sup.append(Support(r.nodes, direction=r.normal, unilateral=True, gap=r.gap))
    ties = [Tie(rm.overlap_pairs, rm.pair_normal, model=tie_model, unilateral=True)] if len(inner) else None
    k0 = cylinder_forming_curvature(rm.mesh, (0, 0, 0), (1, 0, 0), rm.radius) if forming else None
    model = ShellModel(rm.mesh, mat, sup, ties=ties, initial_curvature=k0)
    sol = model.solve(self_weight=weight)
    force = dict(zip(sol.contact.nodes.tolist(), sol.contact.force.tolist()))
    per_roll = np.array([sum(force[int(i)] for i in r.nodes) for r in rm.rolls]) / LENGTH
    assert sol.contact.converged
    ring = ring_solution(rm.radius, E * T ** 3 / 12, MASS, overlap_model="none" if overlap_model == "none" else tie_model,
                         overlap_angle=rm.overlap_angle, forming=forming, weight=weight,
                         layer_offset=0.0 if overlap_model == "none" else T,
                         step_angle=0.0 if overlap_model == "none" else 4 * T / rm.radius,
                         membrane_stiffness=E * T, unilateral_links=True, forming_profile="cylinder",
                         link_angles=np.unique(np.round(th[inner], 12)) if len(inner) else None,
                         restraint_angles=[psi_r], roll_angles=[r.angle for r in rm.rolls])
    return per_roll, ring, sol, rm


# measured: largest roll-force difference over the largest roll force, n_circ = 48 / 96 / 192
# (the 192 row run once, not in the test): the shell converges onto the ring
MEASURED = {("overlap", "forming"): (4.69e-3, 9.49e-4, 1.84e-4),
            ("overlap", "weight"): (8.43e-4, 1.53e-4, 6.6e-6),
            ("overlap", "both"): (4.85e-3, 9.85e-4, 1.90e-4),
            ("none", "weight"): (3.01e-3, 5.19e-4, 2.5e-5),
            # welded: the Tie's rigid arm against the ring's (without the arm, u_b = u_a, the shell
            # was 0.38 (forming) and 0.082 / 0.085 (weight) off at 48 / 96, not converging)
            ("welded", "forming"): (2.49e-2, 4.12e-3, 3.67e-4),
            ("welded", "weight"): (6.20e-3, 1.02e-3, 5.1e-5)}


@pytest.mark.parametrize("model,load", sorted(MEASURED))
def test_shell_ring_slice_equals_the_ring(model, load):
    errs = []
    for n_circ in (48, 96):
        f, ring, sol, rm = shell_forces(n_circ, model, load != "weight", load != "forming")
        errs.append(np.abs(f - ring.force).max() / ring.force.max())
        # the same rolls touch (a lifted roll carries nothing in both)
        big = 1e-6 * ring.force.max()
        assert np.array_equal(f > big, ring.force > big)
        # statics: the rolls and the restraint carry the weight of the slice
        if load != "forming":
            assert np.sum(f * -np.sin(ring.roll_angles)) + ring._restraint_z == pytest.approx(ring.weight, rel=1e-2)
    print(model, load, "relative error at n_circ 48, 96:", errs)
    bound = MEASURED[(model, load)][0] * 1.5
    assert errs[0] < bound
    assert errs[1] < errs[0] / 3  # measured 4.9 .. 6.1 x smaller per halving


def test_seamless_ring_shell_needs_no_forming_force():
    f, ring, sol, rm = shell_forces(48, "none", True, False)
    M0 = E * T ** 3 / 12 / rm.radius
    # a uniformly bent closed ring is in equilibrium by itself: no contact force, no motion
    assert np.abs(f).max() < 1e-8 * M0 / rm.radius
    assert np.abs(sol.u).max() < 1e-10 * rm.radius
    assert np.abs(ring.force).max() < 1e-9 * M0 / rm.radius
