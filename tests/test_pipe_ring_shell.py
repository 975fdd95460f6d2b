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

The layered EP800/4 preset (LAYERED below; docs/pipe-conveyor.md, "The layered section"): the
scene's forming (run.forming_strain: the flat belt formed without membrane force, N = 0,
M = (D - B A^-1 B) k0), the scene's geometry (mesh.neutral_offset: W is the developed length of
the neutral surface, 1.42 mm outside the mid-surface), the inner layer's rotations about y and z
held as every other node's (a sliding tie's node may hold its rotations; left free, the inner
layer bends along x by its Poisson coupling and the sliding forming forces are 2 % off at every
mesh). The ring: plane strain (eps11 = kappa11 = 0) with the section's A22, B22, D22 and its
transverse shear S23 (the rubber's: it halves the welded overlap's composite stiffness),
prestress (N0, M0) = (0, D*22 / R), D*22 = 4.096 N m. Its tolerances as the isotropic rows'
(MEASURED_LAYERED: 3.4 to 10 x smaller per halving), and 1 % at n_circ = 96 (the measured
differences there are 2.4e-5 to 3.0e-3).
"""
import math

import numpy as np
import pytest

from conftest import need

need("dolfinx")  # the project installs DOLFINx (./setup.sh): a failing import fails this module, with how to fix it
from adapters import dolfinx_shell, interfaces  # noqa: E402

from coupler.case import belt_section  # noqa: E402
from coupler.scenes.pipe.geometry import ring_mesh  # noqa: E402
from coupler.scenes.pipe.mesh import neutral_offset  # noqa: E402
from coupler.scenes.pipe.ring import ring_solution  # noqa: E402
from coupler.scenes.pipe.run import forming_strain  # noqa: E402

D, W, T = 0.25, 1.0, 0.0112  # m: the default pipe, an 11.2 mm belt
E = 12 * 8.16 / T ** 3  # Pa: D22 = 8.16 N m, the EP800/4 preset's
MASS = 13.0  # kg/m^2
LENGTH = 0.02  # m, the slice
LAYERED = belt_section.section_from_case({"preset": "EP800/4"}, {"thickness": None, "mass_per_area": MASS})


def shell_forces(n_circ, overlap_model, forming, weight, layered=False, membrane_free=True, model_class=None,
                 scale=1.0):
    """``overlap_model``: "none" (seamless), "overlap" (sliding, unilateral) or "welded". ``layered``: the
    EP800/4 preset, formed without membrane force (``membrane_free``, the scene's) or about its mid-surface
    (the curvature alone, N = B k0: the scene's forming before), on the scene's geometry (neutral_offset).
    ``model_class``: the shell (default the linear ShellModel); ``scale``: the forming and the weight
    scaled (gravity and k0, e0), the ring's closed form not (tests/test_shell_nonlinear_contact.py)."""
    from adapters.dolfinx_shell import ShellMaterial, ShellModel, Support, Tie, cylinder_forming_curvature

    tie_model = "welded" if overlap_model == "welded" else "sliding"
    overlap_model = "none" if overlap_model == "none" else "overlap"
    mat = LAYERED if layered else ShellMaterial(E, E, E / 2, 50 * E, 50 * E, 0.0, T, mass_per_area=MASS)
    offset = neutral_offset(mat) if layered and membrane_free else 0.0
    rm = ring_mesh(D, W, T, length=LENGTH, n_x=1, n_circ=n_circ, overlap_model=overlap_model, neutral_offset=offset)
    x = rm.mesh.nodes
    n = len(x)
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
    if layered and tie_model == "sliding" and len(inner):
        sup.append(Support(inner, components=(), rotations=(1, 2)))
    ties = [Tie(rm.overlap_pairs, rm.pair_normal, model=tie_model, unilateral=True)] if len(inner) else None
    k0 = scale * cylinder_forming_curvature(rm.mesh, (0, 0, 0), (1, 0, 0), rm.radius) if forming else None
    e0 = forming_strain(mat, k0) if forming and layered and membrane_free else None
    model = (model_class or ShellModel)(rm.mesh, mat, sup, ties=ties, initial_curvature=k0, initial_strain=e0,
                                        gravity=(0.0, 0.0, -interfaces.G * scale))
    sol = model.solve(self_weight=weight)
    force = dict(zip(sol.contact.nodes.tolist(), sol.contact.force.tolist()))
    per_roll = np.array([sum(force[int(i)] for i in r.nodes) for r in rm.rolls]) / LENGTH
    assert sol.contact.converged
    # the ring's section: the shell's (its +z into the pipe, the ring's curvature positive inwards: B -> -B22)
    sec = mat if layered else mat.section()
    d_star = (sec.D - sec.B @ np.linalg.solve(sec.A, sec.B))[1, 1]
    layer = {"coupling": -sec.B[1, 1], "shear_stiffness": sec.S[1, 1],
             "forming_resultants": (0.0, d_star / rm.radius) if membrane_free else None} if layered else {}
    ring = ring_solution(rm.radius, sec.D[1, 1], MASS, overlap_model="none" if overlap_model == "none" else tie_model,
                         overlap_angle=rm.overlap_angle, forming=forming, weight=weight,
                         layer_offset=0.0 if overlap_model == "none" else T,
                         step_angle=0.0 if overlap_model == "none" else 4 * T / rm.radius,
                         membrane_stiffness=sec.A[1, 1], unilateral_links=True, forming_profile="cylinder",
                         link_angles=np.unique(np.round(th[inner], 12)) if len(inner) else None,
                         restraint_angles=[psi_r], roll_angles=[r.angle for r in rm.rolls], **layer)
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


def test_seamless_ring_shell_needs_no_forming_force():
    f, ring, sol, rm = shell_forces(48, "none", True, False)
    M0 = E * T ** 3 / 12 / rm.radius
    # a uniformly bent closed ring is in equilibrium by itself: no contact force, no motion
    assert np.abs(f).max() < 1e-8 * M0 / rm.radius
    assert np.abs(sol.u).max() < 1e-10 * rm.radius
    assert np.abs(ring.force).max() < 1e-9 * M0 / rm.radius


# the layered EP800/4 preset formed without membrane force on the scene's geometry, n_circ = 48 / 96 / 192 (the
# 192 row run once): shell and ring within 0.31 % at 96, 0.091 % at 192
MEASURED_LAYERED = {("overlap", "forming"): (2.18e-3, 4.87e-4, 1.41e-4),
                    ("overlap", "weight"): (3.72e-4, 3.59e-5, 3.53e-6),
                    ("overlap", "both"): (2.27e-3, 5.13e-4, 1.50e-4),
                    ("none", "weight"): (3.60e-4, 2.35e-5, 1.85e-6),
                    ("welded", "forming"): (1.40e-2, 3.03e-3, 9.06e-4),
                    ("welded", "weight"): (1.17e-3, 3.16e-4, 7.56e-5),
                    ("welded", "both"): (9.93e-3, 2.47e-3, 7.27e-4)}


@pytest.mark.parametrize("layered,model,load", [(False, *k) for k in sorted(MEASURED)]
                         + [(True, *k) for k in sorted(MEASURED_LAYERED)])
def test_shell_ring_slice_equals_the_ring(layered, model, load):
    errs = []
    for n_circ in (48, 96):
        f, ring, sol, rm = shell_forces(n_circ, model, load != "weight", load != "forming", layered=layered)
        errs.append(np.abs(f - ring.force).max() / ring.force.max())
        # the same rolls touch (a lifted roll carries nothing in both)
        big = 1e-6 * ring.force.max()
        assert np.array_equal(f > big, ring.force > big)
        # statics: the rolls and the restraint carry the weight of the slice
        if load != "forming":
            assert np.sum(f * -np.sin(ring.roll_angles)) + ring._restraint_z == pytest.approx(ring.weight, rel=1e-2)
    print(model, load, "layered" if layered else "", "relative error at n_circ 48, 96:", errs)
    assert errs[0] < (MEASURED_LAYERED if layered else MEASURED)[(model, load)][0] * 1.5
    assert errs[1] < errs[0] / 3  # measured 3.4 .. 10 x smaller per halving
    if layered:
        assert errs[1] < 0.01
        if model == "welded" and load != "weight":  # the forming presses the upper side rolls again (30, 150 deg)
            assert min(f[2], f[4]) > 0.5 * ring.weight / 6


def test_layered_belt_bent_about_its_mid_surface_lifts_off_its_upper_rolls_in_both():
    """The scene's forming before: the curvature alone (e0 = 0), so the layered belt is bent about its
    mid-surface and carries N = B22 k0 = 21.9 kN/m round the pipe as prestress; released, its circumference
    shrinks 1.1 % and the welded pipe (its overlap fixed) hangs on its lower rolls: the upper three carry nothing,
    in the shell and in the ring with that prestress (B k0, D k0). Measured: 71.0, 56.8, 0, 0, 0, 56.2 N/m
    (shell, n_circ 48; the ring 71.1, 56.8, 0, 0, 0, 56.2, 1.2e-3 apart). Under the forming alone every roll
    lifts: the shell is a mechanism."""
    from adapters.contact_supports import MechanismError

    f, ring, sol, rm = shell_forces(48, "welded", True, True, layered=True, membrane_free=False)
    assert np.abs(f - ring.force).max() < 1.5 * 1.17e-3 * ring.force.max()
    assert np.all(f[2:5] <= 1e-9 * f.max()) and np.all(ring.force[2:5] <= 1e-9 * f.max())
    with pytest.raises(MechanismError):
        shell_forces(48, "welded", True, False, layered=True, membrane_free=False)
