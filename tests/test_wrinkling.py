"""The wrinkling criterion's closed forms (coupler/baselines/wrinkling.py) against the belt shell's
own linear buckling (ShellModel.buckling_prestress) of flat patches with the belt presets'
sections, simply supported on four sides or on three with a long side free, compressed along
their length.

Tolerances, from the discretisation:
  * four sides, EP800/4, quad9 at 0.01 m: the FE is stiffer by +0.8 %, the same at 0.005 m
    (converged: the share of the fully integrated transverse shear in the element's PSRI
    stiffens it; with the shear made 100 x stiffer FE and closed form agree to 1e-4): 1.5 %;
    ST2500 at 0.02 m: 1e-4 observed (its D22 << D11 mode is shear-free): 0.5 %;
  * one side free, the Ritz form and the FE agree to 0.2 % (EP800/4 at 0.02 and 0.01 m alike,
    ST2500 at 0.01 m): 0.5 %.
Before the prestress's geometric stiffness moved to the reduced rule (adapters/dolfinx_shell.py),
quad9 and triangle6 buckled in a spurious mode (w alternating between vertex and mid-side nodes)
13-89 % below these forces: test_the_geometric_stiffness_leaves_no_spurious_mode keeps it out.
"""
import dataclasses

import numpy as np
import pytest

from adapters.dolfinx_shell import ShellMaterial, ShellModel, Support
from coupler.baselines import wrinkling
from coupler.case import belt_section as bs
from meshes.plate_geometry import plate_mesh


def preset(name):
    return bs.section_from_case({"preset": name}, {"thickness": None, "mass_per_area": 20.0})


def fe_buckling(section, a, b, h, free_edge):
    m = plate_mesh(a, b, h, "quad9")
    X = m.nodes
    ex = np.where((abs(X[:, 0]) < 1e-9) | (abs(X[:, 0] - a) < 1e-9))[0]
    ey = np.where((abs(X[:, 1]) < 1e-9) | ((abs(X[:, 1] - b) < 1e-9) & (not free_edge)))[0]
    c0 = np.where(np.linalg.norm(X, axis=1) < 1e-9)[0]
    c1 = np.where(np.linalg.norm(X - [a, 0, 0], axis=1) < 1e-9)[0]
    # hard simple support (w = 0, the tangential rotation held); the membrane free but for the
    # rigid motions in the plane
    sup = [Support(ex, (2,), rotations=(0,)), Support(ey, (2,), rotations=(1,)), Support(c0, (0, 1)),
           Support(c1, (1,))]
    return ShellModel(m, section, sup, width=b).buckling_prestress(1)[0]


@pytest.mark.parametrize("name, a, b, h, free, tol", [
    ("EP800/4", 0.3, 0.2, 0.01, False, 0.015),
    ("EP800/4", 0.6, 0.2, 0.02, True, 0.005),
    ("ST2500", 0.6, 0.2, 0.02, False, 0.005),
    ("ST2500", 0.3, 0.1, 0.01, True, 0.005),
])
def test_closed_form_matches_the_shells_buckling(name, a, b, h, free, tol):
    sec = preset(name)
    fe = fe_buckling(sec, a, b, h, free)
    assert fe == pytest.approx(wrinkling.critical_compression(sec, a, b, free), rel=tol)


def test_unsymmetric_section_buckles_with_the_reduced_bending_stiffness():
    """B != 0 (EP800/4: covers 5 + 2 mm) buckles as the symmetric section with D* = D - B A^-1 B:
    the same FE eigenvalue to 1e-3 (1.6e-4 observed: the discrete membrane-bending coupling),
    while D itself would be more than 2 x too stiff."""
    sec = preset("EP800/4")
    sym = dataclasses.replace(sec, B=np.zeros((3, 3)), D=wrinkling.reduced_bending(sec))
    assert fe_buckling(sec, 0.6, 0.2, 0.02, True) == pytest.approx(fe_buckling(sym, 0.6, 0.2, 0.02, True), rel=1e-3)
    assert sec.D[0, 0] / wrinkling.reduced_bending(sec)[0, 0] > 2


def test_mindlin_ritz_reduces_to_the_kirchhoff_closed_forms():
    """Stiff transverse shear: the Ritz modes reproduce Lekhnitskii's four-sided form to 1e-4
    (the polynomials approximate sin(pi y / b)) and stay below Timoshenko & Gere's one-mode form
    for the free side (a Ritz upper bound), by the 3 % the one-term mode w ~ y misses for this
    orthotropic section; an isotropic long plate's free-side k = 6 (1 - nu) / pi^2 to 1e-3."""
    sec = preset("EP800/4")
    stiff = dataclasses.replace(sec, S=sec.S * 1e4)
    for a in (0.3, 0.6, 1.7):
        assert wrinkling.critical_compression(stiff, a, 0.2) == pytest.approx(
            wrinkling.critical_compression(sec, a, 0.2, kirchhoff=True), rel=1e-4)
        ritz, one = (wrinkling.critical_compression(stiff, a, 0.2, True, kirchhoff=k) for k in (False, True))
        assert 0.9 * one < ritz <= one
    nu, t = 0.3, 0.01
    iso = ShellMaterial.isotropic(1e9, nu, t, mass_per_area=1.0).section()
    iso = dataclasses.replace(iso, S=iso.S * 1e4)
    D = 1e9 * t ** 3 / (12 * (1 - nu ** 2))
    b = 0.1
    k = wrinkling.critical_compression(iso, 40 * b, b, True) * b ** 2 / (np.pi ** 2 * D)
    assert k == pytest.approx(6 * (1 - nu) / np.pi ** 2 + (1 / 40) ** 2, rel=1e-3)


@pytest.mark.parametrize("cell_type", ["quad9", "triangle6"])
def test_the_geometric_stiffness_leaves_no_spurious_mode_in_quad9(cell_type):
    """ST2500 (bending thickness 2.8 mm) on a coarse mesh (0.02 m): quad9's first buckling mode is the
    plate's, within 0.5 % of the closed form (1e-4 observed), not an element mode (which buckled at
    3.1 kN/m against the plate's 17.8 kN/m with the geometric stiffness on the full rule). triangle6
    keeps its full rule (the string needs it) and its spurious mode: 2.0 kN/m, below a third of the
    plate's - the reason the conveyor's nonlinear belt is meshed with quad9 (docs/stability.md)."""
    sec = preset("ST2500")
    m = plate_mesh(0.6, 0.2, 0.02, cell_type)
    X = m.nodes
    ex = np.where((abs(X[:, 0]) < 1e-9) | (abs(X[:, 0] - 0.6) < 1e-9))[0]
    ey = np.where((abs(X[:, 1]) < 1e-9) | (abs(X[:, 1] - 0.2) < 1e-9))[0]
    c0 = np.where(np.linalg.norm(X, axis=1) < 1e-9)[0]
    c1 = np.where(np.linalg.norm(X - [0.6, 0, 0], axis=1) < 1e-9)[0]
    sup = [Support(ex, (2,), rotations=(0,)), Support(ey, (2,), rotations=(1,)), Support(c0, (0, 1)), Support(c1, (1,))]
    fe = ShellModel(m, sec, sup, width=0.2).buckling_prestress(1)[0]
    plate = wrinkling.critical_compression(sec, 0.6, 0.2)
    if cell_type == "quad9":
        assert fe == pytest.approx(plate, rel=0.005)
    else:
        assert fe < plate / 3
