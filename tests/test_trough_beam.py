"""The closed forms beside the test rig (coupler/baselines/trough_beam.py) against the FE shell where
they must agree, and against the tensioned-beam values of the reference notes.

Shell: the rig's belt (B = 0.8 m between bolted frames 1.5 m apart, quad9, h = 0.05 m,
refined at the frames) under a uniform pressure, FE only. At both limits every strip of
the belt deforms alike, so the shell is the 1D problem the closed form solves: measured
agreement 3e-6 (string limit) and 5e-7 (flat plate); tolerance 1e-4, the quad9 mesh's
discretisation error of the bending boundary layer at the frames bounding it.
"""
import math

import numpy as np
import pytest

from adapters.dolfinx_shell import ShellMaterial, ShellModel
from coupler.baselines import trough_beam as tb
from coupler.scenes.rig.model import supports
from meshes.belt_geometry import belt_mesh

L, B, T, P = 1.5, 0.8, 10e3, 2000.0  # m, m, N, Pa


def _shell_sag(material, troughing_angle):
    bm = belt_mesh(B, L, 1, troughing_angle, 0.315, gap=0.01, h=0.05, layer=0.1, cell_type="quad9")
    case = {"rig": {"length": L}}
    model = ShellModel(bm.mesh, material, supports(case, bm.mesh), tension=T, width=B)
    F = model.area_load((0.0, 0.0, -P))
    sol = model.solve(F)
    cl = np.abs(bm.mesh.nodes[:, 1]) < 1e-9
    q = -F[:, 2].sum() / L
    return float(-sol.u[cl, 2].min()), q, model


def test_vanishing_shear_and_bending_stiffness_gives_the_string():
    mat = ShellMaterial(E_L=2e10, E_T=1e6, G_LT=1e2, G_13=1e2, G_23=1e2, nu_LT=0.0, thickness=0.0005,
                        mass_per_area=1.0)
    sag, q, model = _shell_sag(mat, 30.0)
    ts = tb.section(model.section, B, 0.325, 30.0)
    string = tb.string_sag(q, L, T)
    beam = tb.timoshenko_sag(q, L, T, ts.EI, ts.K)
    assert beam == pytest.approx(string, rel=0.005)  # the closed form's own limit
    assert sag == pytest.approx(string, rel=1e-4)


def test_flat_belt_is_the_tensioned_mindlin_plate():
    mat = ShellMaterial(E_L=1e8, E_T=1e8, G_LT=5e7, G_13=1e6, G_23=1e6, nu_LT=0.0, thickness=0.04,
                        mass_per_area=1.0)
    sag, q, model = _shell_sag(mat, 0.0)
    ts = tb.section(model.section, B, 0.325, 0.0)
    sec = model.section
    assert ts.EI == pytest.approx(sec.D11_neutral * B, rel=1e-12) and ts.K == pytest.approx(sec.S[0, 0] * B, rel=1e-3)
    beam = tb.timoshenko_sag(q, L, T, ts.EI, ts.K, "clamped")
    assert sag == pytest.approx(beam, rel=1e-4)
    # and the bending and shear both matter here: the string is 2x off
    assert beam < 0.8 * tb.string_sag(q, L, T)


def test_timoshenko_limits_match_the_tensioned_beam_values():
    # reference notes: q = 1000 N/m, L = 1 m, EI = 100, T = 10 kN: pinned 11.5135, clamped 7.5669 mm
    q, Lb = 1000.0, 1.0
    assert tb.timoshenko_sag(q, Lb, 10e3, 100.0, 1e12, "pinned") == pytest.approx(11.5135e-3, rel=1e-4)
    assert tb.timoshenko_sag(q, Lb, 10e3, 100.0, 1e12, "clamped") == pytest.approx(7.5669e-3, rel=1e-4)
    assert tb.timoshenko_sag(q, Lb, 5e3, 1000.0, 1e12, "clamped") == pytest.approx(2.3152e-3, rel=1e-4)
    # shear beam (EI -> inf): the shear stiffness adds to the tension
    assert tb.timoshenko_sag(q, Lb, 10e3, 1e12, 5e3) == pytest.approx(q * Lb**2 / (8 * 15e3), rel=1e-4)
    assert tb.timoshenko_sag(q, Lb, 10e3, 100.0, 0.0) == tb.string_sag(q, Lb, 10e3)


def test_cema_cross_section_of_the_seed_rig():
    cs = tb.cema_cross_section(0.8, 0.325, 30.0, 0.08, 25.0)
    s_w = 0.4 - 0.08 - 0.1625
    trough = (0.325 + s_w * math.cos(math.radians(30))) * s_w * 0.5
    chord = 0.325 + 2 * s_w * math.cos(math.radians(30))
    beta = math.radians(25)
    R = chord / 2 / math.sin(beta)
    assert cs["A_m2"] == pytest.approx(trough + R**2 * (beta - math.sin(beta) * math.cos(beta)), rel=1e-12)
    with pytest.raises(ValueError):
        tb.cema_cross_section(0.8, 0.325, 30.0, 0.3, 25.0)
