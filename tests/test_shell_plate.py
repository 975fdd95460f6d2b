"""Simply supported (hard) square plate under uniform load vs the Navier series.

Reference: Kirchhoff Navier series + the Mindlin shear term M_K/(kappa G h) (Marcus
moment series), docs/analytic-baselines.md. Tolerance 1 %; a/h = 1000 proves the
element does not shear-lock (a locking element is off by tens of percent there).
Meshes: quad9 8x8 (observed error ~1e-4), triangle6 20x20 (observed -0.5 % at
a/h = 1000, converging like h^2: the PSRI share of the full rule stiffens coarse meshes).
"""
import numpy as np
import pytest

from adapters.dolfinx_shell import ShellMaterial, ShellModel, Support
from meshes.plate_geometry import plate_mesh

E, NU, A, Q = 1e9, 0.3, 1.0, 1000.0
KAPPA = 5.0 / 6.0
MESH = {"quad9": 8, "triangle6": 20}


def navier_centre(q, a, D, kGh, terms=199):
    m = np.arange(1, terms + 1, 2, dtype=float)
    M, N = np.meshgrid(m, m)
    s = np.sin(M * np.pi / 2) * np.sin(N * np.pi / 2)
    wk = 16 * q * a ** 4 / (np.pi ** 6 * D) * np.sum(s / (M * N * (M ** 2 + N ** 2) ** 2))
    mk = 16 * q * a ** 2 / np.pi ** 4 * np.sum(s / (M * N * (M ** 2 + N ** 2)))
    return wk + mk / kGh


def test_navier_constants():
    D = 1.0
    assert navier_centre(1, 1, D, np.inf) == pytest.approx(0.00406235, rel=1e-5)


def ss_plate(cell_type, a_over_h):
    h = A / a_over_h
    mat = ShellMaterial.isotropic(E, NU, h, mass_per_area=Q / 9.81)
    m = plate_mesh(A, A, A / MESH[cell_type], cell_type)
    X = m.nodes
    ex = np.where((abs(X[:, 0]) < 1e-9) | (abs(X[:, 0] - A) < 1e-9))[0]
    ey = np.where((abs(X[:, 1]) < 1e-9) | (abs(X[:, 1] - A) < 1e-9))[0]
    # hard simple support: w = 0 and no director tilt along the edge (theta about the edge normal)
    sup = [Support(ex, (0, 1, 2), rotations=(0,)), Support(ey, (0, 1, 2), rotations=(1,))]
    model = ShellModel(m, mat, sup, gravity=(0, 0, -9.81))
    return model, model.solve(self_weight=True), X, h


@pytest.mark.parametrize("cell_type", ["quad9", "triangle6"])
@pytest.mark.parametrize("a_over_h", [10, 100, 1000])
def test_navier_plate(cell_type, a_over_h):
    model, sol, X, h = ss_plate(cell_type, a_over_h)
    D = E * h ** 3 / (12 * (1 - NU ** 2))
    G = E / (2 * (1 + NU))
    ref = navier_centre(Q, A, D, KAPPA * G * h)
    c = np.argmin(np.linalg.norm(X - [A / 2, A / 2, 0], axis=1))
    assert -sol.u[c, 2] == pytest.approx(ref, rel=0.01)
    # equilibrium: supports carry the whole load (LU round-off grows with cond ~ (a/h)^2)
    assert sol.reactions[:, 2].sum() == pytest.approx(Q * A * A, rel=1e-8)


def test_input_node_order_and_write(tmp_path):
    """Nodal forces and displacements are exchanged in the input node order."""
    m = plate_mesh(1.0, 0.5, 0.1, "triangle6")
    X = m.nodes
    mat = ShellMaterial.isotropic(1e9, 0.3, 0.01)
    left, right = np.where(abs(X[:, 0]) < 1e-9)[0], np.where(abs(X[:, 0] - 1) < 1e-9)[0]
    model = ShellModel(m, mat, [Support(left, (0, 1, 2), (0, 1, 2))])
    F = np.zeros_like(X)
    F[right, 0] = 1000.0 / len(right)  # uniform-ish axial pull at the free end
    sol = model.solve(F)
    # the free end moves along +x, the clamped end not at all, displacement grows with x
    assert np.all(sol.u[right, 0] > 0) and np.allclose(sol.u[left], 0.0)
    mid = np.argsort(X[:, 0])
    assert np.corrcoef(X[mid, 0], sol.u[mid, 0])[0, 1] > 0.99
    assert sol.reactions[:, 0].sum() == pytest.approx(-1000.0, rel=1e-10)
    model.write(str(tmp_path / "u.xdmf"), sol)
    model.write(str(tmp_path / "u.pvd"), sol)
    assert (tmp_path / "u.xdmf").exists() and (tmp_path / "u.pvd").exists()
