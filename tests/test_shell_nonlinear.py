"""Geometrically nonlinear shell (adapters.shell_nonlinear) against the linear model and
the exact catenary of a strip under a dead end tension; validity range of the
linearisation.

Flexible strip: L = 1 m, b = 0.1 m, steel-like E = 2e11 Pa, t = 0.5 mm, nu = 0, quad9 of
0.05 m; T = 10 kN. EA = E t b = 1e7 N (EA/T = 1000), EI = E t^3 b / 12 = 0.21 N m^2:
the bending correction of the pinned tensioned beam is 8 EI / (T L^2) = 1.7e-4 relative
(the observed nonlinear-vs-exact offset). Left end fixed in x, y, z; right end fixed in
y, z and pulled along +x by the dead traction T (take-up). Load q [N/m] per unit
(reference) length: the consistent self-weight vector scaled, as nodal forces (quad9:
all dofs are nodal). Sag ratio s = q L / (8 T) (the linear sag over the span).

Exact solution (dead end tension, horizontal tension H = T everywhere since the loads
are vertical and the roller reaction is vertical; V(s0) = q s0 from mid-span, s0 the
reference arc length; tension N = sqrt(T^2 + V^2); stretch lambda from the model's
Saint-Venant-Kirchhoff membrane about the prestress, N = lambda (T + EA (lambda^2 - 1)/2)):

    w_mid = int_0^{L/2} lambda(N) q s0 / N ds0
          -> (T / q) (sqrt(1 + (q L / (2 T))^2) - 1)     for EA -> infinity,

which is the catenary of length L with horizontal tension T (shell_validity "dead_end").
Linear / exact - 1 = (sqrt(1 + 16 s^2) - 1) / 2 ~ 4 s^2: 1 % at s = 5.02 %.
"""
import math

import numpy as np
import pytest

from adapters.dolfinx_shell import ShellMaterial, Support
from adapters.shell_nonlinear import NonlinearShellModel
from coupler.baselines.analytic import catenary_sag
from coupler.baselines.shell_validity import sag_ratio_limit
from meshes.belt_geometry import belt_mesh, radial_direction
from meshes.plate_geometry import plate_mesh

L, b, T, G_ACC = 1.0, 0.1, 1e4, 9.81
E, THK, Q0 = 2e11, 0.5e-3, 1000.0
EA = E * THK * b


def exact_sag(q):
    """Mid-span sag of the extensible strip under dead end tension T (formula above)."""
    xg, wg = np.polynomial.legendre.leggauss(64)
    s = (xg + 1) * L / 4
    N = np.sqrt(T ** 2 + (q * s) ** 2)
    lam = np.ones_like(N)
    for _ in range(50):  # Newton on N = lam (T + EA (lam^2 - 1) / 2)
        lam -= (lam * (T + EA * (lam ** 2 - 1) / 2) - N) / (T + EA * (3 * lam ** 2 - 1) / 2)
    return float(np.sum(wg * L / 4 * lam * q * s / N))


def _strip(EI_mat=None, cell_type="quad9", q0=Q0):
    mat = EI_mat or ShellMaterial(E, E, E / 2, E / 2, E / 2, 0.0, THK, mass_per_area=q0 / b / G_ACC)
    m = plate_mesh(L, b, 0.05, cell_type)
    X = m.nodes
    left, right = np.where(abs(X[:, 0]) < 1e-9)[0], np.where(abs(X[:, 0] - L) < 1e-9)[0]
    model = NonlinearShellModel(m, mat, [Support(left, (0, 1, 2)), Support(right, (1, 2))],
                                tension=T, gravity=(0, 0, -G_ACC))
    return model, np.where(abs(X[:, 0] - L / 2) < 1e-9)[0]


@pytest.fixture(scope="module")
def strip():
    model, mid = _strip()
    sw = model.self_weight_vector()
    F0 = sw[model.node_dofs[:, :3]]  # consistent self-weight (q = Q0) as nodal forces
    assert F0[:, 2].sum() == pytest.approx(-Q0 * L, rel=1e-12)

    def sags(s):
        q = 8 * T * s / L
        nl = model.solve(F0 * q / Q0)
        lin = model.solve_linear(F0 * q / Q0)
        return q, -nl.u[mid, 2].mean(), -lin.u[mid, 2].mean(), nl
    return model, sags


def _rel(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


def test_small_load_matches_linear_strip():
    # tensioned beam of test_shell_strip (EI = 100, T = 1e4, triangles: bubbles), q = 100 N/m
    t = 0.01
    Eb = 12 * 100.0 / (b * t ** 3)
    mat = ShellMaterial(Eb, Eb, Eb / 2, Eb / 2, Eb / 2, 0.0, t, mass_per_area=100.0 / b / G_ACC)
    model, mid = _strip(mat, "triangle6")
    nl, lin = model.solve(self_weight=True), model.solve_linear(self_weight=True)
    # first-order fields agree; the axial pull-in of the sliding end is second order (zero
    # in the linear model): the chord shortening of the parabola, 8 w_mid^2 / (3 L)
    assert _rel(nl.u[:, 1:], lin.u[:, 1:]) < 1e-3
    assert _rel(nl.rotations[:, :2], lin.rotations[:, :2]) < 1e-3  # theta_z (drilling) is second order
    assert np.abs(nl.rotations[:, 2]).max() < 1e-2 * np.abs(lin.rotations).max()
    w_mid = -nl.u[mid, 2].mean()
    right = np.abs(model.mesh.nodes[:, 0] - L) < 1e-9
    assert -nl.u[right, 0].mean() == pytest.approx(8 * w_mid ** 2 / (3 * L), rel=0.05)
    assert _rel(nl.reactions[:, 2], lin.reactions[:, 2]) < 1e-3  # 7e-6 observed
    # in-plane reactions are second order (zero in the linear model) and self-equilibrated: the
    # dead end traction carries the tension (0.05 N at a node of 18 N vertical, sums 1e-11 N)
    assert np.abs(nl.reactions[:, :2]).max() < 1e-2 * np.abs(lin.reactions[:, 2]).max()
    assert np.abs(nl.reactions[:, :2].sum(axis=0)).max() < 1e-9 * 100.0 * L
    assert nl.reactions[:, 2].sum() == pytest.approx(100.0 * L, rel=1e-9)
    assert 1 <= nl.timings["newton_iterations"] <= 10


@pytest.mark.parametrize("cell_type", ["triangle6", "quad9"])
def test_strip_stiffness_has_no_zero_energy_mode(cell_type):
    # theta_z enters K only through the drilling penalty: a quadrature rule that does not
    # integrate the theta_z mass exactly leaves zero-energy drilling modes, and the LU solve
    # (and Newton) then returns an arbitrary, solver-dependent amount of them. The 6-point
    # degree-4 rule did so on P2+B3 triangles (one global mode, eigenvalue ~1e-8 next to
    # its slowly modulated copies 8.2e-3 k^2); exact (degree-6) drilling: lowest 1.55
    t = 0.01
    Eb = 12 * 100.0 / (b * t ** 3)
    mat = ShellMaterial(Eb, Eb, Eb / 2, Eb / 2, Eb / 2, 0.0, t, mass_per_area=100.0 / b / G_ACC)
    model, _ = _strip(mat, cell_type)
    K = model.K_full.convert("dense").getDenseArray()
    free = np.setdiff1d(np.arange(model.n_dofs), model.bc_dofs)
    w = np.linalg.eigvalsh(K[np.ix_(free, free)])
    assert w[0] > 0.5  # observed 1.55 (triangle6), 1.57 (quad9); max ~1e9


def test_small_load_matches_linear_troughed_belt():
    # one troughed span on radial (direction) roll supports, self-weight: s = q a / 8T = 0.3 %
    mat = ShellMaterial(E_L=1.2e10, E_T=1e8, G_LT=3e7, G_13=1e7, G_23=1e7, nu_LT=0.3,
                        thickness=0.015, mass_per_area=33.0)
    bm = belt_mesh(0.8, 1.0, 1, 30.0, 0.315, gap=0.01, h=0.1, layer=0.1, h_layer=0.05, cell_type="quad9")
    sup = [Support(r.nodes, direction=radial_direction(r)) for r in bm.rolls]
    c = bm.roll(0, 2).nodes
    sup.append(Support([c[np.argmin(np.abs(bm.mesh.nodes[c, 1]))]], (0,)))
    for st in (0, bm.n_spans):
        sup.append(Support(bm.station_nodes(st), (), rotations=(1, 2)))
    model = NonlinearShellModel(bm.mesh, mat, sup, tension=10e3)
    sw = model.self_weight_vector()
    F = 0.1 * sw[model.node_dofs[:, :3]]  # a tenth of the self-weight (quad9: all dofs nodal)
    nl, lin = model.solve(F), model.solve_linear(F)
    # transverse (y, z) displacements are first order; u_x is dominated by the second-order
    # pull-in (~ 8 w^2 / 3a). The largest difference is at the wing edges and grows
    # linearly with the load (observed 4.8e-4 here, 4.8e-3 at the full self-weight): the
    # non-uniform sag across the trough stretches the axially stiff belt (E_L t / N0 ~ 1.4e4)
    # differently and redistributes the tension over the width.
    assert _rel(nl.u[:, 1:], lin.u[:, 1:]) < 1e-3
    assert np.abs(nl.u[:, 0] - lin.u[:, 0]).max() < 1e-2 * np.abs(lin.u).max()
    assert _rel(nl.rotations, lin.rotations) < 1e-2  # rotations: differences mostly drilling/x
    assert _rel(nl.reactions, lin.reactions) < 1e-3
    W = -0.1 * model.weight[2]
    assert nl.reactions[:, 2].sum() == pytest.approx(W, rel=1e-8)  # global equilibrium (dead loads)
    assert nl.timings["newton_iterations"] <= 8


def test_exact_reference_limits():
    # EA -> infinity limit of exact_sag is the closed-form catenary of shell_validity
    q = 8 * T * 0.05 / L
    inext = T / q * (math.sqrt(1 + (q * L / (2 * T)) ** 2) - 1)
    assert inext == pytest.approx(catenary_sag(q, L, T, "dead_end"), rel=1e-14)
    assert exact_sag(q) == pytest.approx(inext, rel=2e-5)  # stretch effect ~ 8 s^2 T/EA


def test_strip_follows_catenary(strip):
    model, sags = strip
    for s in (0.01, 0.03, 0.05, 0.07, 0.10):
        q, w_nl, w_lin, sol = sags(s)
        w_ex = exact_sag(q)
        print(f"s = {s:.2f}: nonlinear {w_nl:.6e}, exact {w_ex:.6e} ({w_nl / w_ex - 1:+.2e}), "
              f"linear {w_lin / w_ex - 1:+.2e}, Newton {sol.timings['newton_iterations']}")
        assert w_nl == pytest.approx(w_ex, rel=0.01)
        assert abs(w_nl / w_ex - 1) < 1e-3  # observed 1.7-2.2e-4 = the EI correction 8 EI/(T L^2)
        assert sol.reactions[:, 2].sum() == pytest.approx(q * L, rel=1e-9)
        assert sol.reactions[:, 0].sum() == pytest.approx(0.0, abs=1e-8 * q * L)  # take-up is dead


def test_linearisation_validity_scan(strip):
    model, sags = strip
    grid = [0.005, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.10]
    err = []
    for s in grid:
        _, w_nl, w_lin, _ = sags(s)
        err.append(w_lin / w_nl - 1)
    err = np.array(err)
    assert np.all(np.diff(err) > 0)  # the linear model over-predicts the sag more and more
    k = int(np.argmax(err > 0.01))
    assert k > 0
    s2 = np.array(grid) ** 2  # err ~ 4 s^2: interpolate linearly in s^2
    s_lim = math.sqrt(s2[k - 1] + (0.01 - err[k - 1]) * (s2[k] - s2[k - 1]) / (err[k] - err[k - 1]))
    closed = {t: sag_ratio_limit(0.01, t) for t in ("idler", "mid", "dead_end")}
    print(f"linear within 1 % of nonlinear up to sag ratio s = qL/(8T) = {100 * s_lim:.2f} % "
          f"(closed form, same set-up: {100 * closed['dead_end']:.2f} %; fixed span with T at "
          f"the idlers: {100 * closed['idler']:.2f} %, T at mid-span: {100 * closed['mid']:.2f} %)")
    print("errors:", ", ".join(f"{100 * s:.1f}%: {e:+.2e}" for s, e in zip(grid, err)))
    # physically sensible: the set-up's closed form (series 4 s^2 = 1 % -> 5.0 %) up to the
    # EI and EA corrections (~2e-4 of the sag) and the s^2 interpolation; and between the
    # fixed-span figures (T at the idlers 3.3 %, T at mid-span 8.7 %)
    assert 0.045 < s_lim < 0.055
    assert s_lim == pytest.approx(closed["dead_end"], abs=1e-3)
    assert closed["idler"] < s_lim < closed["mid"]


# -- the take-up: stations held along the belt, the length the sagging arc needs fed at the mean tension

def _take_up_strip():
    mat = ShellMaterial(E, E, E / 2, E / 2, E / 2, 0.0, THK, mass_per_area=Q0 / b / G_ACC)
    m = plate_mesh(L, b, 0.05, "quad9")
    X = m.nodes
    left, right = np.where(abs(X[:, 0]) < 1e-9)[0], np.where(abs(X[:, 0] - L) < 1e-9)[0]
    model = NonlinearShellModel(m, mat, [Support(left, (0, 1, 2)), Support(right, (0, 1, 2))], tension=T,
                                gravity=(0, 0, -G_ACC), take_up=True)
    F0 = model.self_weight_vector()[model.node_dofs[:, :3]]
    return model, np.where(abs(X[:, 0] - L / 2) < 1e-9)[0], F0


def take_up_sag(q):
    """Mid-span sag of the inextensible string with both ends held (span L), load q per reference length
    and the take-up's condition (mean 2nd Piola-Kirchhoff force along it = T): with H the horizontal force
    and lambda the uniform stretch the take-up feeds, 1 + u_x' = lambda / sqrt(1 + (q X / H)^2) and
        lambda (2 H / q) asinh(q L / (2 H)) = L,   (H / lambda) mean_X sqrt(1 + (q X / H)^2) = T,
        w_mid = (lambda H / q) (sqrt(1 + (q L / (2 H))^2) - 1)."""
    from scipy.optimize import fsolve

    xg, wg = np.polynomial.legendre.leggauss(64)
    x, w = xg * L / 2, wg * L / 2

    def eqs(p):
        H, lam = p
        return [lam * (2 * H / q) * math.asinh(q * L / (2 * H)) / L - 1,
                (H / lam) * np.sum(w * np.sqrt(1 + (q * x / H) ** 2)) / L / T - 1]
    H, lam = fsolve(eqs, [T, 1.0], xtol=1e-14)
    return (lam * H / q) * (math.sqrt(1 + (q * L / (2 * H)) ** 2) - 1)


def test_take_up_strip_is_the_held_string_at_the_mean_tension():
    """Up to a sag ratio of 10 %: the sag within 1e-3 of the closed form above (observed 1.7-2.4e-4: the
    bending correction 8 EI/(T L^2) = 1.7e-4, as for the dead end), the mean membrane force along the belt
    is N0 to round-off (the take-up's own equation; membrane_forces carries A eta and takes eps_t off),
    the rolls carry the load and nothing along the belt (the take-up is what holds it)."""
    model, mid, F0 = _take_up_strip()
    for s in (0.01, 0.05, 0.10):
        q = 8 * T * s / L
        sol = model.solve(F0 * q / Q0)
        w = -sol.u[mid, 2].mean()
        assert abs(w / take_up_sag(q) - 1) < 1e-3, (s, w, take_up_sag(q))
        mf = model.membrane_forces(sol)
        assert np.average(mf.N[:, 0], weights=mf.area) == pytest.approx(T / b, rel=1e-9)
        assert sol.reactions[:, 2].sum() == pytest.approx(q * L, rel=1e-9)
        assert abs(sol.reactions[:, 0].sum()) < 1e-8 * q * L
        assert sol.take_up_strain > 0  # the arc is longer than the span: the take-up fed it


def test_the_error_bars_tangent_is_second_order_in_the_sample_s_deviation():
    """solve_many linearises about the mean's nonlinear state: its error against a full solve of each
    sample is of second order in the sample's deviation from the mean (a window's samples differ by a few
    %): halving the deviation quarters the error (ratio 3-5 allowed for round-off), and at 4 % it is
    below 1e-3 of the displacement."""
    model, mid, F0 = _take_up_strip()
    q = 8 * T * 0.05 / L
    rng = np.random.default_rng(7)
    shape = rng.standard_normal((3,) + F0.shape)
    errs = []
    for dev in (0.04, 0.02):
        loads = [F0 * q / Q0 * (1 + dev * z) for z in shape]
        fast = model.solve_many(loads)
        full = [model.solve(f) for f in loads]
        errs.append(max(np.abs(a.u - c.u).max() / np.abs(c.u).max() for a, c in zip(fast, full)))
        for a, c in zip(fast, full):
            assert a.reactions[:, 2].sum() == pytest.approx(c.reactions[:, 2].sum(), rel=1e-9)  # equilibrium exact
    assert errs[0] < 1e-3 and 3.0 < errs[0] / errs[1] < 5.0, errs


def test_friction_on_unilateral_supports_is_refused_not_ignored():
    mat = ShellMaterial(E, E, E / 2, E / 2, E / 2, 0.0, THK, mass_per_area=1.0)
    m = plate_mesh(L, b, 0.1, "quad9")
    left = np.where(abs(m.nodes[:, 0]) < 1e-9)[0]
    right = np.where(abs(m.nodes[:, 0] - L) < 1e-9)[0]
    up, across = np.tile([0.0, 0.0, 1.0], (len(right), 1)), np.tile([0.0, 1.0, 0.0], (len(right), 1))
    with pytest.raises(NotImplementedError, match="friction"):  # a roll that pushes only and holds by friction
        NonlinearShellModel(m, mat, [Support(left, (0, 1, 2)), Support(right, direction=up, friction=0.3, slide=across,
                                                                       unilateral=True, gap=np.zeros(len(right)))],
                            tension=T)


def test_the_noise_solves_through_the_kept_tangent_agree_with_the_mean_s_tangent():
    """for_noise: the last solve's state and kept LU stand in for the mean's; after a solve of the mean
    (what the loop has just done) the two linearisations of a sample's deviation from the mean agree to
    1e-3 of that deviation (the kept LU is the tangent of a Newton iterate a few steps before the
    converged state; observed 2e-5): far inside the 10 % or more to which two halves estimate a noise."""
    model, mid, F0 = _take_up_strip()
    q = 8 * T * 0.05 / L
    rng = np.random.default_rng(3)
    loads = [F0 * q / Q0 * (1 + 0.05 * rng.standard_normal(F0.shape)) for _ in range(2)]
    mean = model.solve(np.mean(loads, axis=0))
    kept = model.solve_many(loads, for_noise=True)
    fresh = model.solve_many(loads)
    for a, c in zip(kept, fresh):
        assert np.abs(a.u - c.u).max() < 1e-3 * np.abs(c.u - mean.u).max()
