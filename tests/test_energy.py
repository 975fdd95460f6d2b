"""Energy baselines (coupler/baselines/indentation.py, belt_flexure.py): limits, closed forms, trends.

Pure numpy/scipy unit tests (no engine). Tolerances: closed forms evaluated the same way
to round-off (1e-12); the exact viscoelastic rolling solution against its small-loss or
slow-rolling limit to the size of the first neglected term (stated per test); the exact
solver's grid (8001 points, trapezoid) to ~1e-7.
"""
import math

import numpy as np
import pytest

from coupler.baselines import belt_flexure as bf
from coupler.baselines import indentation as ind

# a centre roll of the seed scene, roughly: 700 N over 0.315 m, 6 mm bottom cover, 7 MPa
Q, D, H, E, V = 2200.0, 0.108, 0.006, 7e6, 2.0


def _box_spectrum(tan_delta, E_inf=E):
    """Generalised Maxwell arms log-uniform over 1e-10..1e4 s: a loss plateau E'' = tan_delta E_inf
    (pi/2 x the arms' modulus per unit ln tau) across every frequency the pulse contains."""
    taus = np.logspace(-10, 4, 141)
    dln = math.log(taus[1] / taus[0])
    return [(tan_delta * E_inf / (math.pi / 2) * dln, t) for t in taus]


def _moduli_at(arms, omega, E_inf=E):
    Ep = E_inf + sum(Ei * (omega * t) ** 2 / (1 + (omega * t) ** 2) for Ei, t in arms)
    Epp = sum(Ei * omega * t / (1 + (omega * t) ** 2) for Ei, t in arms)
    return Ep, Epp


# ------------------------------------------------------------------ limits
def test_zero_loss_gives_zero():
    assert ind.strip_resistance(Q, D, H, E, 0.0) == 0.0
    s = np.linspace(0, 0.315, 9)
    assert ind.roll_resistance(s, np.full(9, Q), D, H, E, 0.0, V).force_N == 0.0
    assert ind.maxwell_strip(Q, D, H, E, [(0.0, 1e-3)], V)["force_N_per_m"] == pytest.approx(0.0, abs=1e-12)
    K = bf.section_stiffness(np.eye(3) * 2e8, np.zeros((3, 3)), np.eye(3) * 130.0, np.eye(2) * 5e4)
    x = np.linspace(0, 1, 64, endpoint=False)
    Es = np.random.default_rng(1).normal(size=(64, 3, 8)) * 1e-3
    r = bf.resistance(Es, x, np.full(64, 1 / 64), np.full(3, 0.8 / 3), K, 0.0, 1.0)
    assert r.per_metre_N_per_m == 0.0 and r.cyclic_energy_J > 0


def test_elastic_symmetric_pressure_gives_no_resistance():
    """The exact elastic Winkler pressure p = (E/h)(delta - x^2/D) on |x| <= a is symmetric:
    no horizontal force (to round-off against the scale q a / D), and the exact solver with no
    Maxwell arms reproduces the closed-form contact (grid error ~1e-7)."""
    a = float(ind.contact_half_length(Q, D, H, E))
    x = np.linspace(-a, a, 2001)
    p = E / H * (a * a / D - x * x / D)
    assert (getattr(np, "trapezoid", None) or np.trapz)(p, x) == pytest.approx(Q, rel=1e-6)
    assert abs(ind.resistance_from_pressure(x, p, D)) < 1e-12 * Q * a / D
    r = ind.maxwell_strip(Q, D, H, E, [], V)
    assert abs(r["force_N_per_m"]) < 1e-12 * Q * a / D
    assert r["delta_m"] == pytest.approx(a * a / D, rel=1e-6)
    assert -r["x_entry_m"] == pytest.approx(a, rel=1e-6) and r["x_exit_m"] == pytest.approx(a, rel=1e-6)


# ------------------------------------------------------------------ closed forms
def test_roll_equals_closed_form_for_uniform_load():
    """A uniform line load given as the FE's P2 consistent nodal forces (1/6, 4/6, 1/6 per edge):
    recovered exactly, and the roll's resistance is C_W tan d F^(4/3) h^(1/3) / (E^(1/3) D^(2/3) B^(1/3))."""
    B, n_el, tan_d = 0.315, 6, 0.15
    s = np.linspace(0.0, B, 2 * n_el + 1)
    F_nodes = np.zeros_like(s)
    Le = B / n_el
    for i in range(0, len(s) - 2, 2):
        F_nodes[i:i + 3] += Q * Le * np.array([1, 4, 1]) / 6.0
    q = ind.line_load_from_nodal_forces(s[::-1], F_nodes[::-1])[::-1]  # any node order
    assert np.allclose(q, Q, rtol=1e-12)
    r = ind.roll_resistance(s, q, D, H, E, tan_d, V)
    F = Q * B
    closed = ind.C_WINKLER * tan_d * F ** (4 / 3) * H ** (1 / 3) / (E ** (1 / 3) * D ** (2 / 3) * B ** (1 / 3))
    assert r.force_N == pytest.approx(closed, rel=1e-12) and r.load_N == pytest.approx(F, rel=1e-12)
    assert ind.C_WINKLER == pytest.approx(0.8676, abs=1e-4)
    a = float(ind.contact_half_length(Q, D, H, E))
    assert r.coefficient == pytest.approx(3 / math.pi * tan_d * a / D, rel=1e-12)
    assert r.contact_length_m == pytest.approx(2 * a, rel=1e-12) and r.frequency_Hz == pytest.approx(V / (2 * a))


@pytest.mark.parametrize("tan_d", [0.005, 0.02])
def test_small_loss_form_is_the_limit_of_the_exact_generalised_maxwell(tan_d):
    """Exact rolling of a generalised Maxwell foundation with a flat loss spectrum (R&R's model)
    against the small-loss form with E', tan d at the pulse frequency V/a: they differ by
    second-order terms (the loss's effect on the contact, E' rising by ~tan d per ln-decade
    across the pulse's band): measured 0.3 tan d relative; asserted < 0.5 tan d."""
    arms = _box_spectrum(tan_d)
    a = float(ind.contact_half_length(Q, D, H, E))
    Ep, Epp = _moduli_at(arms, V / a)
    exact = ind.maxwell_strip(Q, D, H, E, arms, V)["force_N_per_m"]
    small = float(ind.strip_resistance(Q, D, H, Ep, Epp / Ep))
    assert exact == pytest.approx(small, rel=0.5 * Epp / Ep)


def test_three_parameter_slow_rolling_limit():
    """One Maxwell arm (E1, tau) on E_inf, Deborah number V tau / a << 1: the arm acts as a
    dashpot E1 tau, dissipation E1 tau V / h int u'^2 dx = (E1/h) tau V 8 a^3 / (3 D^2), so
    f / q = 2 (E1/E_inf) tau V / D. Relative error ~1.5 V tau / a (measured), asserted < 2 V tau / a."""
    a = float(ind.contact_half_length(Q, D, H, E))
    for ratio, deborah in ((0.1, 0.01), (0.01, 0.002)):
        tau = deborah * a / V
        f = ind.maxwell_strip(Q, D, H, E, [(ratio * E, tau)], V)["force_N_per_m"]
        assert f / Q == pytest.approx(2 * ratio * tau * V / D, rel=2 * deborah)


# ------------------------------------------------------------------ trends
def test_indentation_grows_with_load_and_falls_with_diameter():
    s = np.linspace(0, 0.315, 7)
    base = ind.roll_resistance(s, np.full(7, Q), D, H, E, 0.15, V).force_N
    twice = ind.roll_resistance(s, np.full(7, 2 * Q), D, H, E, 0.15, V).force_N
    bigger = ind.roll_resistance(s, np.full(7, Q), 2 * D, H, E, 0.15, V).force_N
    assert twice / base == pytest.approx(2 ** (4 / 3), rel=1e-12)
    assert bigger / base == pytest.approx(2 ** (-2 / 3), rel=1e-12)
    # the exact (flat-spectrum) model obeys the same exponents up to its second-order terms
    arms = _box_spectrum(0.01)
    f1, f2, f3 = (ind.maxwell_strip(q, d, H, E, arms, V)["force_N_per_m"] for q, d in ((Q, D), (2 * Q, D), (Q, 2 * D)))
    assert f2 / f1 == pytest.approx(2 ** (4 / 3), rel=0.01) and f3 / f1 == pytest.approx(2 ** (-2 / 3), rel=0.01)


def test_distribution_not_mean():
    """f ~ q^(4/3) is convex: a load peaked along the roll costs more than its mean spread evenly
    (why the FE distribution is the input), and a linear q is recovered exactly from P2 forces."""
    B = 0.315
    s = np.linspace(0, B, 13)
    q_lin = Q * (0.2 + 1.6 * s / B)  # same mean Q
    M = ind._p2_mass(s, 2)
    assert np.allclose(ind.line_load_from_nodal_forces(s, M @ q_lin), q_lin, rtol=1e-12)
    peaked = ind.roll_resistance(s, q_lin, D, H, E, 0.15, V)
    even = ind.roll_resistance(s, np.full(13, Q), D, H, E, 0.15, V)
    assert peaked.load_N == pytest.approx(even.load_N, rel=1e-12)
    assert peaked.force_N > 1.02 * even.force_N
    st = ind.per_station([(1, even), (1, peaked), (2, even)])
    assert st[1] == pytest.approx(even.force_N + peaked.force_N) and ind.per_metre({2: 3.0, 3: 5.0}, 2.0) == 2.0


def test_wlf_shift():
    assert ind.wlf_shift(20.0, 20.0, 17.44, 51.6) == 1.0
    assert ind.wlf_shift(30.0, 20.0, 17.44, 51.6) < 1.0 < ind.wlf_shift(10.0, 20.0, 17.44, 51.6)


# ------------------------------------------------------------------ belt flexure
def _clamped_beam_curvature(xi, q, T, EI, a):
    """Interior span of equal spans (zero slope at the idlers): w = C0 + C2 cosh k xi - q xi^2/(2T),
    k^2 = T/EI, C2 = q a / (2 T k sinh(k a/2)); curvature w'' (docs/belt-section.md)."""
    k = math.sqrt(T / EI)
    C2 = q * a / (2 * T * k * math.sinh(k * a / 2))
    return C2 * k * k * np.cosh(k * xi) - q / T


def _beam_flexure(q, T, EI, a, eta, n_x=4096):
    x = (np.arange(n_x) + 0.5) * a / n_x - a / 2
    Es = np.zeros((n_x, 1, 8))
    Es[:, 0, 3] = _clamped_beam_curvature(x, q, T, EI, a)
    K = bf.section_stiffness(np.diag([2e8, 2e5, 6e4]), np.zeros((3, 3)), np.diag([EI, 7.5, 1.9]), np.eye(2) * 5e4)
    return bf.resistance(Es, x, np.full(n_x, a / n_x), np.array([1.0]), K, eta, a, n_max=400)


def test_flexure_matches_the_beam_series_and_falls_with_tension():
    """Per unit width, c_n = (-1)^n (q/T) k^2 / (k^2 + (2 pi n / a)^2) exactly, so
    F' = (4 pi eta EI / a) sum n |c_n|^2. The sampled (midpoint, 4096 points) and truncated
    (400 harmonics) evaluation against 10^6 terms of that series: tail ~ (k a / 2 pi n_max)^2 / 2
    relative, < 1e-3 here. F' falls as the tension rises, towards eta q^2 a / (2 pi T) (ka >> 1)."""
    q, EI, a, eta = 1570.0, 130.0, 1.0, 0.02  # N/m^2, N m per m, m (ST2500-like, per metre of width)
    prev = math.inf
    n = np.arange(1, 10 ** 6 + 1)
    for T in (5e3, 10e3, 15e3, 20e3, 25e3):  # N per m of width
        k = math.sqrt(T / EI)
        cn = (q / T) * k * k / (k * k + (2 * math.pi * n / a) ** 2)
        series = 4 * math.pi * eta * EI / a * float(np.sum(n * cn * cn))
        r = _beam_flexure(q, T, EI, a, eta)
        assert r.per_metre_N_per_m == pytest.approx(series, rel=1e-3)
        assert r.by_group_N_per_m["bending"] == pytest.approx(r.per_metre_N_per_m, rel=1e-12)
        assert r.per_metre_N_per_m < prev
        prev = r.per_metre_N_per_m
    # string limit, k a = 14 at 25 kN: within 1/(k a) of eta q^2 a / (2 pi T)
    assert prev == pytest.approx(eta * q * q * a / (2 * math.pi * 25e3), rel=1 / (math.sqrt(25e3 / EI) * a))


def test_flexure_constant_strain_and_single_harmonic():
    """A constant strain (pre-tension, trough set) dissipates nothing; a single harmonic gives the
    textbook 4 pi eta U_cyclic / L^2 (= the 'naive' value) and its own energy 1/4 K eps0^2 A."""
    n_x, L, w = 256, 2.0, 0.8
    x = np.arange(n_x) * L / n_x
    K = bf.section_stiffness(np.diag([2e8, 2e5, 6e4]), np.zeros((3, 3)), np.diag([130.0, 7.5, 1.9]), np.eye(2) * 5e4)
    Es = np.zeros((n_x, 1, 8))
    Es[:, 0, 0] = 6e-5  # N0 / A11 at 12.5 kN/m
    r0 = bf.resistance(Es, x, np.full(n_x, L / n_x), np.array([w]), K, 0.1, L)
    assert r0.per_metre_N_per_m == pytest.approx(0.0, abs=1e-15) and r0.cyclic_energy_J == pytest.approx(0, abs=1e-20)
    Es[:, 0, 4] = 0.05 * np.cos(2 * math.pi * 3 * x / L)  # 3rd harmonic of the cell: kappa22
    r = bf.resistance(Es, x, np.full(n_x, L / n_x), np.array([w]), K, bf.loss_factors(0, 0, 0, 0, 0.1, 0, 0), L)
    U = 0.25 * 7.5 * 0.05 ** 2 * L * w
    assert r.cyclic_energy_J == pytest.approx(U, rel=1e-12)
    assert r.per_metre_N_per_m == pytest.approx(3 * r.naive_per_metre_N_per_m, rel=1e-10)
    assert r.naive_per_metre_N_per_m == pytest.approx(4 * math.pi * 0.1 * U / L ** 2, rel=1e-10)
    with pytest.raises(ValueError):
        bf.resistance(Es, x, np.full(n_x, 1.0 / n_x), np.array([w]), K, 0.1, L)  # weights != L


# ------------------------------------------------------------------ rubber data in the belt section
def test_cover_damping_keys():
    from coupler.case import belt_section as bs
    from coupler.errors import CaseError

    vals = {k: None for k in bs.SECTION.keys}
    d = bs.cover_damping("c.toml", dict(vals, preset="ST2500", bottom_cover_loss_factor=0.07), {"thickness": None})
    assert d["bottom_cover_loss_factor"] == 0.07 and d["top_cover_loss_factor"] == 0.15
    assert d["bottom_cover_storage_modulus"] == 7e6 and d["bottom_cover_m"] == 6e-3
    assert d["rubber_reference_temperature"] == 20.0 and d["rubber_reference_frequency"] == 10.0
    homo = dict(vals, form="homogeneous", E_L=9.5e9, E_T=9.5e6, G_LT=3e6, G_13=3e6, G_23=3e6, nu_LT=0.3,
                bottom_cover_loss_factor=0.1)
    d = bs.cover_damping("c.toml", homo, {"thickness": 0.021})  # any form takes the damping keys
    assert d["bottom_cover_loss_factor"] == 0.1 and d["bottom_cover_m"] is None and d["top_cover_loss_factor"] is None
    assert bs.check("c.toml", homo, {"thickness": 0.021, "mass_per_area": 33.0})["bottom_cover_loss_factor"] == 0.1
    with pytest.raises(CaseError) as e:  # still no key of another form
        bs.cover_damping("c.toml", dict(homo, cord_pitch=0.015), {"thickness": 0.021})
    assert e.value.key == "belt_section.cord_pitch"


# ------------------------------------------------------------------ the conveyor's wiring (coupler/scenes/conveyor/energy.py)
def test_station_indentation_of_consistent_nodal_loads_is_the_closed_form():
    """Uniform line loads given as the FE gives them (consistent P2 nodal forces: 1/6, 4/6, 1/6 per
    edge) come back as the uniform load, and each roll as C_W tan d F^(4/3) h^(1/3) / (E^(1/3) D^(2/3)
    B^(1/3)) (round-off)."""
    from coupler.scenes.conveyor import energy as ce

    rolls, want = [], 0.0
    for F, B, n_el in ((757.0, 0.315, 6), (286.0, 0.234, 4), (286.0, 0.234, 4)):
        s = np.linspace(0.0, B, 2 * n_el + 1)
        nodal = np.zeros(len(s))
        h = B / n_el
        for i in range(0, len(s) - 2, 2):
            nodal[i:i + 3] += F / B * h * np.array([1, 4, 1]) / 6
        rolls.append((s[::-1], nodal[::-1]))  # any node order
        want += ind.C_WINKLER * 0.15 * F ** (4 / 3) * H ** (1 / 3) / (E ** (1 / 3) * D ** (2 / 3) * B ** (1 / 3))
    tot, per = ce.station_indentation(rolls, D, H, E, 0.15, V)
    assert tot == pytest.approx(want, rel=1e-12) and per[0].load_N == pytest.approx(757.0, rel=1e-12)
    assert ce.station_indentation(rolls, D, H, E, 0.0, V)[0] == 0.0  # tan delta -> 0


def test_loss_factors_mix_rubber_and_carcass_and_vanish_without_loss():
    from coupler.case import belt_section as bs
    from coupler.scenes.conveyor import energy as ce

    sec = bs.section_from_case({"preset": "ST2500"}, {"thickness": None, "mass_per_area": 33.0})
    sh = ce.rubber_shares(sec, 7e6, 0.49)
    # docs/energy.md: rubber shares of ST2500 A11 0.1 %, D11_neutral 5.6 %, A22 74 %; shear all rubber
    assert sh[0] == pytest.approx(0.001, abs=5e-4) and sh[3] == pytest.approx(0.056, abs=2e-3)
    assert sh[1] == pytest.approx(0.74, abs=0.01) and sh[6] == sh[7] == 1.0 and np.all(sh <= 1.0)
    assert np.all(ce.loss_factors(sh, 0.0, 0.0, 0.0) == 0.0)
    eta = ce.loss_factors(sh, 0.15, 0.0, 0.1)
    assert eta[3] == pytest.approx(sh[3] * 0.15 + (1 - sh[3]) * 0.1) and eta[6] == 0.15


def test_flexure_strips_of_a_gauss_grid_give_the_grid_result():
    """Points of a structured mesh (cells of 3 x 3 Gauss points, the beam curvature along x, uniform
    across) regrouped into lines across: the same F' as belt_flexure.resistance on the (n_x, n_s, 8)
    grid (round-off), with the shear group apart and not in per_metre."""
    from coupler.scenes.conveyor import energy as ce

    a, width, nx, ns = 1.0, 0.5, 40, 5
    g, gw = np.polynomial.legendre.leggauss(3)
    xe, se = np.linspace(-a / 2, a / 2, nx + 1), np.linspace(0, width, ns + 1)
    pts, wts = [], []
    for i in range(nx):
        for j in range(ns):
            hx, hs = xe[i + 1] - xe[i], se[j + 1] - se[j]
            X, S = np.meshgrid(xe[i] + (g + 1) * hx / 2, se[j] + (g + 1) * hs / 2, indexing="ij")
            pts.append(np.stack([X.ravel(), S.ravel(), 0 * X.ravel()], -1))
            wts.append(np.outer(gw * hx / 2, gw * hs / 2).ravel())
    pts, wts = np.array(pts), np.array(wts)
    E = np.zeros(pts.shape[:2] + (8,))
    E[..., 3] = _clamped_beam_curvature(pts[..., 0], 1570.0, 1e4, 130.0, a)
    E[..., 6] = 1e-3 * np.sign(pts[..., 0])  # a shear jump: reported apart
    K = bf.section_stiffness(np.diag([2e8, 2e5, 6e4]), np.zeros((3, 3)), np.diag([130.0, 7.5, 1.9]), np.eye(2) * 5e4)
    strips = ce.flexure_strips(pts, E, wts, pts[..., 1])
    assert len(strips) == 3 * ns
    got = ce.belt_flexure_per_metre(strips, K, 0.02, a, 30)
    # the grid: x from one column of cells, s weights of the Gauss lines
    xg = pts[::ns, ::3, 0].ravel()
    wx = (np.repeat(np.diff(xe) / 2, 3) * np.tile(gw, nx))
    sg = np.concatenate([se[j] + (g + 1) * (se[j + 1] - se[j]) / 2 for j in range(ns)])
    ws = np.concatenate([gw * (se[j + 1] - se[j]) / 2 for j in range(ns)])
    Eg = np.zeros((len(xg), len(sg), 8))
    Eg[..., 3] = _clamped_beam_curvature(xg, 1570.0, 1e4, 130.0, a)[:, None]
    ref = bf.resistance(Eg, xg, wx, ws, K, 0.02, a, n_max=30)
    assert got["per_metre_N_per_m"] == pytest.approx(ref.per_metre_N_per_m, rel=1e-10)
    assert got["by_group_N_per_m"]["shear"] > 0 and got["shear_not_summed_N_per_m"] == got["by_group_N_per_m"]["shear"]
    assert got["half_harmonics_per_metre_N_per_m"] < got["per_metre_N_per_m"]


def test_lines_with_their_own_points_sum_to_the_lines_one_at_a_time():
    """One call over lines that each keep their own x and weights (how the flexure of every window
    sample is batched, coupler/scenes/conveyor/energy.py) equals the sum of one call per line, in
    every reported part (round-off: 1e-12)."""
    rng = np.random.default_rng(3)
    a, nx, ns = 2.0, 48, 6
    x = np.sort(rng.uniform(0, a, (nx, ns)), axis=0)
    w = rng.uniform(0.5, 1.5, (nx, ns))
    w *= a / w.sum(axis=0)
    ds = rng.uniform(0.01, 0.05, ns)
    E = rng.normal(size=(nx, ns, 8)) * 1e-3
    K = bf.section_stiffness(np.diag([2e8, 2e5, 6e4]), np.diag([1e3, 0, 0]), np.diag([130.0, 7.5, 1.9]),
                             np.eye(2) * 5e4)
    eta = np.linspace(0.01, 0.1, 8)
    got = bf.resistance(E, x, w, ds, K, eta, a, n_max=20)
    one = [bf.resistance(E[:, j:j + 1], x[:, j], w[:, j], ds[j:j + 1], K, eta, a, n_max=20) for j in range(ns)]
    assert got.per_metre_N_per_m == pytest.approx(sum(r.per_metre_N_per_m for r in one), rel=1e-12)
    assert got.cyclic_energy_J == pytest.approx(sum(r.cyclic_energy_J for r in one), rel=1e-12)
    assert got.naive_per_metre_N_per_m == pytest.approx(sum(r.naive_per_metre_N_per_m for r in one), rel=1e-12)
    for g in bf.GROUPS:
        assert got.by_group_N_per_m[g] == pytest.approx(sum(r.by_group_N_per_m[g] for r in one), rel=1e-12)
    np.testing.assert_allclose(got.spectrum_N_per_m, sum(r.spectrum_N_per_m for r in one), rtol=1e-12)
    with pytest.raises(ValueError, match="covered length"):
        bf.resistance(E, x, w * 1.01, ds, K, eta, a)


def test_main_resistance_text_and_rows():
    from coupler.scenes.conveyor import resistance as mr

    block = {"indentation": {"per_metre_N_per_m": 10.0, "per_metre_se_N_per_m": 0.1, "rubber_range_N_per_m": [3.0, 18.0]},
             "belt_flexure": {"per_metre_N_per_m": 3.0, "per_metre_se_N_per_m": 0.02, "rubber_range_N_per_m": [1.0, 5.0]},
             "bulk_flexure": {"per_metre_N_per_m": 2.0, "per_metre_se_N_per_m": 0.3},
             "sum_N_per_m": 15.0, "sum_se_N_per_m": 0.3, "sum_rubber_range_N_per_m": [6.0, 25.0],
             "f_equivalent": 0.0101, "f_equivalent_se": 0.0002, "f_equivalent_rubber_range": [0.004, 0.017],
             "f_din": 0.02, "din_main_resistance_N_per_m": 29.6, "din_carrying_side_N_per_m": 24.4}
    txt = mr.bearing_text(block)
    assert "indentation" in txt and "10.00 ± 0.10 N/m  [3.00 … 18.00]" in txt and "29.6 N/m" in txt
    assert mr.bearing_text(None) == "" and mr.report_rows(None) == []
    assert [r["what"].split()[0] for r in mr.report_rows(block)] == ["indentation", "belt", "bulk", "sum,", "equivalent"]
    from coupler.baselines import cema

    block["cema"] = cema.classic(26.4, 98.0, 1.0, 10e3, 0.108).as_dict()
    assert mr.report_rows(block)[-1]["what"].startswith("CEMA") and "CEMA classic" in mr.bearing_text(block)


# ------------------------------------------------------------------ CEMA's classic Kx, Ky (coupler/baselines/cema.py)
def test_cema_classic_hand_computed_case():
    """The Belt Book's chapter 6 by hand, in its own units: W_b = 20, W_m = 80 lbf/ft, 4,000 lbf average
    tension, 4.0 ft spacing (a Table 6-4 node: A = 1.3295, B = 1.659), 5 in rolls (A_i = 1.8 lbf):
    K_y = 100 x 1.3295e-4 + 1.659e-2 = 0.029885; K_x = 0.00068 x 100 + 1.8 / 4 = 0.518 lbf/ft;
    T_x/L = 0.518, T_yc/L = 20 K_y = 0.5977, T_ym/L = 80 K_y = 2.3908, T_yr/L = 0.015 x 20 = 0.3;
    total 3.8065 lbf/ft = 55.55 N/m. Tolerance 1e-9: the same arithmetic after the unit conversions."""
    from coupler.baselines import cema

    g = 9.80665
    q = lambda w: w * cema.LBF_PER_FT / g  # noqa: E731 - lbf/ft -> kg/m at this g
    r = cema.classic(q(20.0), q(80.0), 4.0 * cema.FT, 4000.0 * cema.LBF, 5.0 * cema.INCH, g=g)
    assert r.in_table and r.note == ""
    assert r.K_y == pytest.approx(0.029885, rel=1e-9) and r.K_x_lbf_per_ft == pytest.approx(0.518, rel=1e-9)
    per_ft = {"idler_friction_N_per_m": 0.518, "belt_flexure_carrying_N_per_m": 20 * 0.029885,
              "load_flexure_N_per_m": 80 * 0.029885, "belt_flexure_return_N_per_m": 0.3}
    for k, v in per_ft.items():
        assert getattr(r, k) == pytest.approx(v * cema.LBF_PER_FT, rel=1e-9), k
    assert r.total_N_per_m == pytest.approx(3.8065 * cema.LBF_PER_FT, rel=1e-9)
    assert r.carrying_strand_N_per_m == pytest.approx(100 * 0.029885 * cema.LBF_PER_FT, rel=1e-9)
    assert r.f_equivalent == pytest.approx(3.8065 / 120.0, rel=1e-9)  # total / (2 W_b + W_m)
    # K_t multiplies the idlers' and the belt's parts, not the load's
    r2 = cema.classic(q(20.0), q(80.0), 4.0 * cema.FT, 4000.0 * cema.LBF, 5.0 * cema.INCH, K_t=2.0, g=g)
    assert r2.load_flexure_N_per_m == pytest.approx(r.load_flexure_N_per_m, rel=1e-12)
    assert r2.idler_friction_N_per_m == pytest.approx(2 * r.idler_friction_N_per_m, rel=1e-12)


def test_cema_ky_interpolates_falls_with_tension_and_leaves_the_table_plainly():
    from coupler.baselines import cema

    # halfway between two tabulated tensions and spacings: the mean of the four corners
    ky, why = cema.k_y(100.0, 4500.0, 3.75)
    A = (1.3520 + 1.3295 + 1.1926 + 1.1808) / 4  # 4,000 / 5,000 lbf x 3.5 / 4.0 ft
    B = (1.465 + 1.659 + 1.381 + 1.559) / 4
    assert ky == pytest.approx(100 * A * 1e-4 + B * 1e-2, rel=1e-12) and why == []
    kys = [cema.k_y(100.0, t, 3.5)[0] for t in (1000, 2000, 4000, 8000, 16000)]
    assert all(np.diff(kys) < 0)  # the load flexes less under a higher tension (the book's Figure 6.2)
    assert cema.k_y(100.0, 20000.0, 3.5) == (0.016, [cema.k_y(100.0, 20000.0, 3.5)[1][0]])
    assert cema.k_y(100.0, 500.0, 2.0)[1] and len(cema.k_y(100.0, 500.0, 2.0)[1]) == 2
    assert cema.a_i(0.089)[0] == 2.3 and cema.a_i(0.089)[1]  # 3.5 in: held at the 4 in value, said
    assert cema.a_i(4.5 * cema.INCH)[0] == pytest.approx(2.05, rel=1e-12)
