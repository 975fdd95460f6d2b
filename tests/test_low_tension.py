"""Membrane stress recovery of the shell (ShellModel.membrane_forces) and the low-tension
check of the conveyor scene (coupler/scenes/conveyor/membrane.py).

Closed forms: a flat strip L x b pulled by a dead end traction T has N11 = T/b, N22 = N12 = 0
everywhere - with a coupling B != 0 too (a simply supported strip under a mid-surface load
is statically determinate: N = (T/b, 0, 0), M = 0, and the strip curves by -D^-1 B eps).
The exact field is uniform strain and curvature, inside the quadratic elements: recovery
and solve are exact up to round-off (tolerance 1e-9 of T/b). The prestress alone (tension
in the model, no load) is N11 = N0 exactly.

On the seed's troughed belt (ST2500, B11 = -2e5 N, curvatures present): a cut across the
belt carries the take-up force. Over a full column of cells, sum(N11 dA) / column length
= T x developed width / B up to the geometric stiffness's in-plane part N0 eps11 (relative
size N0 / A11 ~ 6e-5, see the method's docstring): tolerance 2e-4 of N0.

Low tension: under the seed's cross-section (0.07 m^2 x 1400 kg/m^3 x g, uniform), the
force along the belt over the roll gap next to a station turns compressive below 7.9 kN
(docs/stability/low_tension.md): at 3 kN (-9.4 kN/m, more than N0 = 3.75 kN/m) the check
stops the run and names the place; at 7 kN (-1.4 kN/m) it warns; at the seed's 10 kN
(+3.6 kN/m) the belt is in tension.
"""
import dataclasses

import numpy as np
import pytest

from adapters.dolfinx_shell import ShellMaterial, ShellModel, Support
from coupler.scenes.conveyor import membrane as membrane_check
from coupler.case.case import load_case
from coupler.errors import StabilityError
from coupler.scenes.conveyor import model as conveyor_model
from meshes.plate_geometry import plate_mesh

from conftest import ROOT

L, b, T = 1.0, 0.1, 5.0e3
EXACT = 1e-9


def end_traction(mesh, force):
    """Consistent nodal forces of a uniform traction force / b along +x on the x = L edge
    (quadratic edges: 1/6, 4/6, 1/6 of each edge's share)."""
    X = mesh.nodes
    edge = np.flatnonzero(np.abs(X[:, 0] - L) < 1e-9)
    edge = edge[np.argsort(X[edge, 1])]
    F = np.zeros_like(X)
    for k in range(0, len(edge) - 2, 2):
        n0, nm, n1 = edge[k:k + 3]
        h = X[n1, 1] - X[n0, 1]
        for n, w in ((n0, 1 / 6), (nm, 4 / 6), (n1, 1 / 6)):
            F[n, 0] += force / b * h * w
    assert F[:, 0].sum() == pytest.approx(force, rel=1e-12)
    return F


def determinate_supports(mesh):
    """x on the x = 0 edge, y at one corner, z at three corners: no reaction but the pull's."""
    X = mesh.nodes

    def at(x, y):
        return int(np.argmin(np.hypot(X[:, 0] - x, X[:, 1] - y)))

    left = np.flatnonzero(np.abs(X[:, 0]) < 1e-9)
    return [Support(left, (0,)), Support([at(0, 0)], (1, 2)), Support([at(0, b), at(L, 0)], (2,))]


def coupled_section():
    """The homogeneous 10 mm plate with its stiffness moved 3 mm above the mid-surface
    (B = z A, D = D_own + z^2 A): a membrane-bending coupling like a belt's off-centre cords."""
    sec = ShellMaterial.isotropic(2.0e9, 0.3, 0.01).section()
    z = 0.003
    return dataclasses.replace(sec, B=z * sec.A, D=sec.D + z * z * sec.A)


@pytest.mark.parametrize("cell_type", ["quad9", "triangle6"])
def test_strip_under_dead_end_traction(cell_type):
    mesh = plate_mesh(L, b, 0.05, cell_type)
    model = ShellModel(mesh, ShellMaterial.isotropic(2.0e9, 0.3, 0.01), determinate_supports(mesh), tension=0.0)
    mf = model.membrane_forces(model.solve(end_traction(mesh, T)))
    n = T / b
    assert mf.prestress == 0.0
    assert np.abs(mf.N - [n, 0.0, 0.0]).max() < EXACT * n
    assert np.abs(mf.n_max - n).max() < EXACT * n and np.abs(mf.n_min).max() < EXACT * n
    assert mf.area.sum() == pytest.approx(L * b, rel=1e-12)
    assert mf.centroid[:, 0].min() > 0 and mf.centroid[:, 0].max() < L


def test_strip_with_membrane_bending_coupling():
    mesh = plate_mesh(L, b, 0.05, "quad9")
    sec = coupled_section()
    model = ShellModel(mesh, sec, determinate_supports(mesh), tension=0.0)
    sol = model.solve(end_traction(mesh, T))
    n = T / b
    eps_kap = np.linalg.solve(sec.abd(), [n, 0, 0, 0, 0, 0])
    # the test can fail: A eps alone (B kappa left out) misses N11 by a third here
    assert abs((sec.A @ eps_kap[:3])[0] - n) > 0.3 * n
    mf = model.membrane_forces(sol)
    assert np.abs(mf.N - [n, 0.0, 0.0]).max() < EXACT * n
    # and the strip did bend: kappa11 = -w'', w = 0 at x = 0 and L: w(L/2) = kappa11 L^2 / 8
    centre = np.argmin(np.hypot(mesh.nodes[:, 0] - L / 2, mesh.nodes[:, 1]))
    assert sol.u[centre, 2] == pytest.approx(eps_kap[3] * L * L / 8, rel=1e-6)


def test_prestress_alone():
    mesh = plate_mesh(L, b, 0.05, "quad9")
    X = mesh.nodes
    sup = [Support(np.flatnonzero(np.abs(X[:, 0]) < 1e-9), (0, 1, 2)), Support(np.flatnonzero(np.abs(X[:, 0] - L) < 1e-9), (1, 2))]
    model = ShellModel(mesh, ShellMaterial.isotropic(2.0e9, 0.3, 0.01), sup, tension=T)
    mf = model.membrane_forces(model.solve())
    assert mf.prestress == pytest.approx(T / b, rel=1e-12)
    assert np.abs(mf.N - [T / b, 0.0, 0.0]).max() < EXACT * T / b
    with pytest.raises(ValueError, match="linear model"):
        model.membrane_forces(dataclasses.replace(model.solve(), dofs=None))


@pytest.fixture(scope="module")
def seed_belt():
    case = load_case(ROOT / "cases" / "three_idlers_quick")
    bm, model = conveyor_model.build_model(case)
    m = case["bulk"]
    p = m["cross_section"] * m["bulk_density"] * 9.81 / (model.area / (case["belt"]["pitch"] * case["belt"]["spans"]))
    return case, bm, model, model.area_load((0.0, 0.0, -p))


def test_a_cut_across_the_troughed_belt_carries_the_take_up_force(seed_belt):
    case, bm, model, F = seed_belt
    model.update_tension(case["belt"]["tension"])
    assert abs(model.section.B[0, 0]) > 1e5  # the ST2500 section is coupled
    mf = model.membrane_forces(model.solve(F, self_weight=True))
    N0 = case["belt"]["tension"] / case["belt"]["width"]
    for x in (0.5, 0.2, 0.05):  # mid-span, the span, the idler layer
        xc = mf.centroid[np.argmin(np.abs(mf.centroid[:, 0] - x)), 0]
        col = np.abs(mf.centroid[:, 0] - xc) < 1e-9
        mean = (mf.N[col, 0] * mf.area[col]).sum() / mf.area[col].sum()
        # 2e-4: the recovery leaves out the in-plane geometric stiffness (N0 / A11 = 6e-5 of the
        # increment) and takes cell means of a field that varies inside each cell
        assert mean == pytest.approx(N0, rel=2e-4), x
        assert np.ptp(mf.N[col, 0]) > 0.1 * N0  # while the force is far from uniform across


def test_low_tension_is_detected_and_located(seed_belt):
    case, bm, model, F = seed_belt
    belt = dict(case["belt"])

    def state(tension):
        model.update_tension(tension)
        belt["tension"] = tension
        return model.membrane_forces(model.solve(F, self_weight=True))

    with pytest.raises(StabilityError, match=r"roll gap, at an idler station \(x = (0\.98|1\.01)\d m") as exc:
        membrane_check.check(state(3e3), belt)
    assert "belt.tension = 3000 N" in str(exc.value)
    warn = membrane_check.check(state(7e3), belt)
    assert warn["verdict"] == "compressive"
    a = warn["along_belt"]
    assert a["N_per_m"] < -0.01 * warn["prestress_N_per_m"] and a["region"] == "roll gap"
    assert a["station_distance_m"] < belt["idler_layer"] and abs(abs(a["y_m"]) - 0.16) < 0.005
    ok = membrane_check.check(state(10e3), belt)
    assert ok["verdict"] == "tension" and ok["along_belt"]["N_per_m"] > 0.2 * ok["prestress_N_per_m"]
    # across the belt the wing rolls push the wings inward at the stations, at any tension
    assert ok["across_belt"]["N_per_m"] < 0 and ok["across_belt"]["station_distance_m"] < belt["idler_layer"]


def test_the_nonlinear_shell_judges_compression_by_wrinkling(seed_belt):
    """With the nonlinear shell the compression is the belt's to carry until a compressed patch
    buckles as a plate (coupler/baselines/wrinkling.py): at 3 kN, where the linear rule refuses,
    the seed's ST2500 belt keeps a margin > 1 over the roll-gap junction (reported with its
    force); the same state on a belt 100 x softer in bending and shear wrinkles, and the error
    names the patch, its critical force and what to change."""
    case, bm, model, F = seed_belt
    belt = dict(case["belt"], tension=3e3, shell_model="nonlinear")
    model.update_tension(3e3)
    mf = model.membrane_forces(model.solve(F, self_weight=True))
    state = membrane_check.check(mf, belt, model.section)
    w = state["wrinkling"]
    assert state["verdict"] == "strongly compressive" and 1 < w["min_margin"] < 100
    j = w["junction"]
    assert j["region"] == "roll gap" and j["N_per_m"] == state["along_belt"]["N_per_m"] and j["margin"] >= w["min_margin"]
    # judged at the plate's scale: the mean over the belt's thickness around the cell, milder than its peak
    assert j["N_per_m"] < j["resolved_N_per_m"] < 0
    p = w["patches"][0]
    # the margin is the critical force of the patch over the compression of its level
    assert p["margin"] == pytest.approx(p["critical_N_per_m"] / p["level_N_per_m"], rel=1e-12)
    assert p["N_per_m"] <= p["level_N_per_m"] < 0 and p["length_m"] > 0 and p["width_m"] > 0
    soft = dataclasses.replace(model.section, D=model.section.D / 100, S=model.section.S / 100)
    with pytest.raises(StabilityError, match=r"the belt wrinkles: .* N/m at the .*margin 0\.\d\d.*raise belt\.tension"):
        membrane_check.check(mf, belt, soft)
    # the linear shell's rule still refuses the same state
    with pytest.raises(StabilityError, match="belt.shell_model = 'nonlinear'"):
        membrane_check.check(mf, dict(belt, shell_model="linear"), model.section)
