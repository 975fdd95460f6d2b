"""Tensioned strip (belt span) against the tensioned-beam closed forms of
docs/analytic-baselines.md.

A strip L = 1 m long, b = 0.1 m wide, uniform line load q = 1000 N/m (self-weight),
tension T (prestress T/b along x), nu = 0 (so the strip bends cylindrically like a beam
with EI = E t^3 b / 12). Transverse shear flexibility adds EI/(kappa G A L^2) ~ 1e-5
relative: negligible against the 1 % tolerance of the shell tests, which is also
well above the discretisation error of 20 quadratic elements per span (~1e-4).
"""
import math

import numpy as np
import pytest

from adapters.dolfinx_shell import ShellMaterial, ShellModel, Support
from meshes.plate_geometry import plate_mesh

L, b, q, G_ACC = 1.0, 0.1, 1000.0, 9.81
TOL = 0.01


def pinned(q, L, T, EI):
    k = math.sqrt(T / EI)
    return q * L ** 2 / (8 * T) - q / (T * k ** 2) * (1 - 1 / math.cosh(k * L / 2))


def clamped(q, L, T, EI):
    k = math.sqrt(T / EI)
    return q * L ** 2 / (8 * T) - q * L / (2 * T * k) * math.tanh(k * L / 4)


def strip_deflection(EI, T, clamp, cell_type):
    t = 0.01
    E = 12 * EI / (b * t ** 3)
    mat = ShellMaterial(E, E, E / 2, E / 2, E / 2, 0.0, t, mass_per_area=q / b / G_ACC)
    m = plate_mesh(L, b, 0.05, cell_type)
    X = m.nodes
    left, right = np.where(abs(X[:, 0]) < 1e-9)[0], np.where(abs(X[:, 0] - L) < 1e-9)[0]
    rot = (1,) if clamp else ()
    # x fixed on one end only: the other end carries the dead traction T (take-up)
    sup = [Support(left, (0, 1, 2), rot), Support(right, (1, 2), rot)]
    model = ShellModel(m, mat, sup, tension=T, gravity=(0, 0, -G_ACC))
    sol = model.solve(self_weight=True)
    mid = np.where(abs(X[:, 0] - L / 2) < 1e-9)[0]
    return -sol.u[mid, 2].mean(), sol, model


def test_reference_numbers():
    # docs/analytic-baselines.md: 11.5135 / 7.5669 mm and 8.6284 / 2.3152 mm
    assert pinned(1000, 1, 1e4, 100) == pytest.approx(11.5135e-3, rel=1e-5)
    assert clamped(1000, 1, 1e4, 100) == pytest.approx(7.5669e-3, rel=1e-5)
    assert pinned(1000, 1, 5e3, 1000) == pytest.approx(8.6284e-3, rel=1e-5)
    assert clamped(1000, 1, 5e3, 1000) == pytest.approx(2.3152e-3, rel=1e-4)


@pytest.mark.parametrize("cell_type", ["quad9", "triangle6"])
@pytest.mark.parametrize("EI,T", [(100.0, 1e4), (1000.0, 5e3)])
def test_tensioned_strip_pinned_and_clamped(cell_type, EI, T):
    w, sol, model = strip_deflection(EI, T, False, cell_type)
    assert w == pytest.approx(pinned(q, L, T, EI), rel=TOL)
    assert sol.reactions[:, 2].sum() == pytest.approx(q * L, rel=1e-10)
    w, _, _ = strip_deflection(EI, T, True, cell_type)
    assert w == pytest.approx(clamped(q, L, T, EI), rel=TOL)


def test_string_limit():
    # EI -> 0: the pinned formula's bending correction q EI / T^2 is 1e-5 of qL^2/(8T)
    EI, T = 0.01, 1e4
    w, _, _ = strip_deflection(EI, T, False, "quad9")
    assert w == pytest.approx(q * L ** 2 / (8 * T), rel=TOL)
