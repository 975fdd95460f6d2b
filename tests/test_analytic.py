"""Analytic baselines (coupler/baselines/analytic.py) against the reference numbers of
docs/analytic-baselines.md.

Tolerances: the DIN 22101 / VDI 2341 / sag reference values there are given
to 3–4 significant digits, so they are checked to a relative 1e-3 (which a rounding of
the 4th digit stays within) — except where the number is exact by construction
(705.6 t/h, VDI factors), which are checked tightly. Equilibrium and symmetry of the
Krause/Hettler type model are properties of the model itself and are checked to rounding.
"""
import math

import numpy as np
import pytest

from coupler.baselines import analytic as an

REL = 1e-3  # reference values given to 3–4 digits


@pytest.mark.parametrize("lam, beta, A1, A", [(30.0, 15.0, 0.04160, 0.06755), (30.0, 16.6, None, 0.0705),
                                              (35.0, 15.0, None, 0.07146)])
def test_din_cross_section(lam, beta, A1, A):
    cs = an.din_cross_section(0.8, 0.315, lam, beta)
    assert cs.b == pytest.approx(0.67, rel=1e-12)
    if A1 is not None:
        assert cs.A1 == pytest.approx(A1, rel=REL)
    assert cs.A == pytest.approx(A, rel=REL)
    assert cs.A == pytest.approx(cs.A1 + cs.A2, rel=1e-14)


def test_usable_width_range():
    with pytest.raises(ValueError):
        an.usable_width(2.2)


def test_circular_surcharge_equivalent_angle():
    assert an.surcharge_equivalent_angle(25.0) == pytest.approx(16.6, abs=0.05)


def test_capacity():
    c = an.capacity(0.07, 2.0, 1400.0)
    assert c["mass_flow_t_per_h"] == pytest.approx(705.6, rel=1e-12)
    assert c["mass_flow"] == pytest.approx(196.0, rel=1e-12)
    assert c["volume_flow"] == pytest.approx(0.14, rel=1e-12)


def test_vdi_shares_and_loads():
    assert an.vdi_load_split(0.8, 0.315, 30.0, 0, 0, 1).f_G == pytest.approx(0.65, rel=1e-12)
    assert an.vdi_load_split(0.8, 0.315, 35.0, 0, 0, 1).f_G == pytest.approx(0.675, rel=1e-12)
    s = an.vdi_load_split(0.8, 0.315, 30.0, 98.0, 26.4, 1.0)
    assert s.f_B == pytest.approx(0.419, rel=REL)
    assert s.F_centre + 2 * s.F_wing == pytest.approx(s.F_total, rel=1e-14)
    assert s.F_total == pytest.approx((98.0 + 26.4) * 9.81, rel=1e-14)


def test_string_sag_numbers():
    h = an.string_sag(1255.7, 1.0, np.array([5e3, 10e3, 15e3, 20e3, 25e3]))
    ref = np.array([31.39, 15.70, 10.46, 7.85, 6.28]) * 1e-3
    np.testing.assert_allclose(h, ref, rtol=REL)
    assert an.string_sag(1255.7, 1.0, 5e3) == pytest.approx(0.031392, rel=1e-4)


def test_catenary_close_to_parabola():
    T = np.linspace(5e3, 50e3, 46)
    hc, hp = an.catenary_sag(1255.7, 1.0, T), an.string_sag(1255.7, 1.0, T)
    assert np.all(hc > hp)
    assert np.all((hc - hp) / hp < 1.5e-3)
    # and the known leading term (q a / T)² / 48
    np.testing.assert_allclose((hc - hp) / hp, (1255.7 / T) ** 2 / 48, rtol=0.02)


def test_din_min_tension_inverts_sag():
    T = an.din_min_tension(98.0, 30.0, 1.0, 0.01)
    assert an.string_sag((98.0 + 30.0) * 9.81, 1.0, T) == pytest.approx(0.01, rel=1e-14)


SCENE = dict(B=0.8, l_M=0.315, lam_deg=30.0, a=1.0, rho=1400.0, m_B=26.4)


@pytest.mark.parametrize("kw", [{}, {"k": 1.0}, {"k": 2.5}, {"surcharge": "line", "beta_deg": 20.0},
                                {"gap": 0.0}, {"gap": 0.01, "lam_deg": 35.0}, {"bearing_inset": 0.02},
                                {"l_W": 0.38, "k": 0.6}])
def test_krause_hettler_equilibrium_and_symmetry(kw):
    r = an.krause_hettler(**{**SCENE, **kw})
    W = (r.m_G + r.params.m_B) * r.params.g * r.params.a
    assert sum(r.vertical.values()) == pytest.approx(W, rel=1e-10)
    # horizontal forces cancel, no load along x
    F = sum(r.roll_force.values())
    assert abs(F[0]) < 1e-12 * W and abs(F[1]) < 1e-10 * W
    b = r.bearing
    for a_, c_ in (("Fr1a", "Fr3a"), ("Fr1b", "Fr3b"), ("Fr2a", "Fr2b")):
        assert b[a_] == pytest.approx(b[c_], rel=1e-12, abs=1e-12 * W)
    assert b["Fa1"] == pytest.approx(-b["Fa3"], rel=1e-12, abs=1e-12 * W)
    assert abs(b["Fa2"]) < 1e-12 * W


def test_krause_hettler_section_matches_din_without_gap():
    r = an.krause_hettler(**SCENE, gap=0.0, surcharge="line", beta_deg=15.0)
    assert r.A_trough == pytest.approx(an.din_cross_section(0.8, 0.315, 30.0, 15.0).A1, rel=1e-12)
    assert r.A == pytest.approx(0.06755, rel=REL)
    arc = an.krause_hettler(**SCENE, gap=0.0, surcharge="arc", theta_deg=25.0)
    assert arc.A == pytest.approx(0.0705, rel=REL)


def test_krause_hettler_belt_share_is_vdi_with_20mm_gap():
    """With no material the centre roll carries VDI 2341's f_B = (l_M + 20 mm)/B."""
    r = an.krause_hettler(**{**SCENE, "rho": 0.0, "gap": 0.020})
    assert r.centre_share == pytest.approx((0.315 + 0.020) / 0.8, rel=1e-12)


def test_krause_hettler_lateral_pressure_trend():
    """Higher k → more normal load on the wings and the axial load turns outward (Fa1 grows
    in this convention); the centre roll sees σ_v only."""
    lo, hi = an.krause_hettler(**SCENE, k=0.5), an.krause_hettler(**SCENE, k=2.0)
    assert hi.bearing["Fr1b"] > lo.bearing["Fr1b"] and hi.bearing["Fa1"] > lo.bearing["Fa1"]
    assert hi.bearing["Fr2a"] == pytest.approx(lo.bearing["Fr2a"], rel=1e-12)


def test_seed_scene_against_table1(capsys):
    """Reported, not fitted: loose physics-based facts only (the model is a reconstruction)."""
    t = an.baseline_table({})
    with capsys.disabled():
        print("\n" + an.format_baseline_table(t))
    kh = t["krause_hettler"]
    b = kh["bearing"]
    assert 0.5 < kh["centre_share"] < 0.8  # centre roll carries most but not all
    assert b["Fr1b"] > b["Fr1a"] and b["Fr3b"] > b["Fr3a"]  # wing load sits at the deep, inner end
    assert b["Fa1"] < 0 < b["Fa3"]  # Table 1's signs
    # the vertical total matches Table 1's implied 1210–1270 N per station to a few %
    ref = an.SEED_TABLE1["krause_hettler"]
    c30 = math.cos(math.radians(30.0))
    # (this module's convention: Fa1 < 0 = down-slope, its vertical part −Fa1 sin λ is downward)
    implied = ref["Fr2a"] + ref["Fr2b"] + 2 * (ref["Fr1a"] + ref["Fr1b"]) * c30 - 2 * ref["Fa1"] * 0.5
    assert kh["W_total"] == pytest.approx(implied, rel=0.05)
    from coupler.scenes.conveyor.report import TABLE1_KEYS

    assert set(TABLE1_KEYS) <= set(b)
    assert tuple(an.SEED_TABLE1["fem_dem"]) == tuple(an.SEED_TABLE1["krause_hettler"]) == TABLE1_KEYS
    # DIN capacity of the scene ≈ the seed's 700 t/h
    assert t["din22101"]["capacity_mass_flow_t_per_h"] == pytest.approx(705.6, rel=0.02)


def test_baseline_table_with_simulated_column():
    t = an.baseline_table({"k": 1.2, "m_B": 30.0})
    assert t["vdi2341"]["m_B"] == 30.0
    s = an.format_baseline_table(t, simulated=an.SEED_TABLE1["fem_dem"])
    assert "simulation" in s and "Fa3" in s and "RECONSTRUCTION" in s
