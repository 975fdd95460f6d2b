"""The belt section: the shell with A, B, D, S of a section, and the laminate module.

FE references (real DOLFINx, each test a few seconds at most):

* homogeneous section = the old ShellMaterial model: the stiffness matrix against the old
  bilinear form t eps.Q.eps + t^3/12 kappa.Q.kappa + 5/6 t G gamma.gamma written out here,
  and displacements of the three_idlers belt material on a troughed span;
* tensioned strip, D11 chosen independently of A11, against the tensioned TIMOSHENKO beam
  (shear stiffness K_s = S11 b; derived in docs/belt-section.md), k^2 = T / (EI (1 + T/K_s)):
      pinned   w_mid = qL^2/(8T) - q K_s / (T (K_s + T) k^2) (1 - 1/cosh(kL/2))
      clamped  w_mid = qL^2/(8T) - qL / (2 T k (1 + T/K_s)) tanh(kL/4)
  (-> the docs/analytic-baselines.md Euler forms for K_s -> infinity), with B = 0 and with a coupling
  B11 = A11 z_n (the neutral surface z_n off the mid-surface): EI = D11_neutral b;
* simply supported orthotropic Reissner–Mindlin plate (D11 != D22, D12, D66, S13 != S23)
  against its Navier series (3x3 system per mode; Kirchhoff limit = docs/analytic-baselines.md).
"""
import math

import numpy as np
import pytest

from adapters.dolfinx_shell import ShellMaterial, ShellModel, ShellSection, Support
from coupler.case import belt_section as bs
from coupler.errors import CaseError
from meshes.belt_geometry import belt_mesh, radial_direction
from meshes.plate_geometry import plate_mesh

G_ACC = 9.81
# the three_idlers belt as a homogeneous material (the old model)
BELT = dict(E_L=9.5e9, E_T=9.5e6, G_LT=3.0e6, G_13=3.0e6, G_23=3.0e6, nu_LT=0.3)
THK, MASS = 0.021, 33.0


def _values(**kw):
    """[belt_section] values as the schema hands them over: every key, None if not given."""
    v = {k: None for k in bs.SECTION.keys}
    v.update(kw)
    return v


# ------------------------------------------------------------------ (a) homogeneous = old model
def test_homogeneous_section_numbers():
    mat = ShellMaterial(**BELT, thickness=THK, mass_per_area=MASS)
    sec = bs.section_from_case(_values(form="homogeneous", **BELT), {"thickness": THK, "mass_per_area": MASS})
    Q = mat.plane_stress()
    assert np.array_equal(sec.A, THK * Q) and np.array_equal(sec.D, THK ** 3 / 12 * Q)
    assert not sec.B.any() and np.array_equal(sec.S, 5 / 6 * THK * np.diag([3e6, 3e6]))
    assert sec.thickness == THK and sec.mass_per_area == MASS
    assert sec.bending_thickness == pytest.approx(THK, rel=1e-14)  # PSRI weight unchanged


def _old_form(model, mat):
    """The bilinear form of the shell before sections (one Q for membrane and bending)."""
    import ufl
    from dolfinx import fem

    from adapters import dolfinx_compat as compat
    from adapters.dolfinx_shell import Q_DRILL, Q_FULL, Q_REDUCED, _strains

    msh = model.msh
    c = lambda v: fem.Constant(msh, np.asarray(v, dtype=compat.SCALAR))  # noqa: E731
    Q, t, G, kd = c(mat.plane_stress()), c(mat.thickness), c([mat.G_13, mat.G_23]), c(1e-3 * mat.G_LT)
    alpha = model._psri_weight(mat.thickness)  # the geometric thickness, as before
    e1, e2, e3 = model.frame
    (u, th), (v, ph) = ufl.TrialFunctions(model.V), ufl.TestFunctions(model.V)
    eu, ku, gu, du = _strains(u, th, e1, e2, e3)
    ev, kv, gv, dv = _strains(v, ph, e1, e2, e3)
    cell = model.mesh.blocks[0].cell_type
    dxF, dxR, dxD = (ufl.dx(domain=msh, metadata={"quadrature_degree": d})
                     for d in (Q_FULL, Q_REDUCED, Q_DRILL[cell]))
    shear = 5 / 6 * t * (G[0] * gu[0] * gv[0] + G[1] * gu[1] * gv[1])
    a = (t * ufl.dot(ev, ufl.dot(Q, eu)) + t ** 3 / 12 * ufl.dot(kv, ufl.dot(Q, ku))) * dxF \
        + model.c_N0 * ufl.dot(ufl.dot(ufl.grad(v), e1), ufl.dot(ufl.grad(u), e1)) * model.dx_geometric \
        + alpha * shear * dxF + (1 - alpha) * shear * dxR + kd * t * du * dv * dxD
    return compat.form(a)


@pytest.mark.parametrize("cell_type", ["quad9", "triangle6"])
def test_homogeneous_section_reproduces_old_model(cell_type):
    """Troughed span (B = 0.8 m, 30 deg, radial roll supports, T = 10 kN), self-weight.

    Same operator up to round-off (A = t Q is one product instead of two): the matrices
    agree to ~1e-16 relative; the displacements to 1e-10, the LU round-off amplification of
    this K (observed 3e-13 quad9, 8e-13 triangle6; on two spans against the code before
    sections: 7e-13 and 2e-12)."""
    bm = belt_mesh(0.8, 1.0, 1, 30.0, 0.315, gap=0.01, h=0.1, layer=0.1, h_layer=0.05, cell_type=cell_type)
    sup = [Support(r.nodes, direction=radial_direction(r)) for r in bm.rolls]
    sup.append(Support(bm.roll(0, 2).nodes[:1], (0,)))
    mat = ShellMaterial(**BELT, thickness=THK, mass_per_area=MASS)
    sec = bs.section_from_case(_values(form="homogeneous", **BELT), {"thickness": THK, "mass_per_area": MASS})
    m_mat = ShellModel(bm.mesh, mat, sup, tension=10e3, width=0.8)
    m_sec = ShellModel(bm.mesh, sec, sup, tension=10e3, width=0.8)
    assert m_mat.material is mat and m_sec.material is sec and m_mat.section.source == "homogeneous"
    u_mat = m_mat.solve(self_weight=True).u
    u_sec = m_sec.solve(self_weight=True).u
    scale = np.abs(u_mat).max()
    assert np.abs(u_sec - u_mat).max() <= 1e-12 * scale  # identical sections
    K_new = m_mat.K_full.copy()
    m_mat.a = _old_form(m_mat, mat)
    m_mat._assemble_and_factorise()
    K_new.axpy(-1.0, m_mat.K_full)
    assert K_new.norm() <= 1e-14 * m_mat.K_full.norm()
    u_old = m_mat.solve(self_weight=True).u
    assert np.abs(u_old - u_mat).max() <= 1e-10 * scale


# ------------------------------------------------------------------ (b) tensioned strip
L, b, q = 1.0, 0.1, 1000.0
# quad9 and triangle6 at 0.05 m (20 elements per span): observed |error| <= 6.4e-5 over the
# cases below (1.2e-5 at 0.025 m, ~h^2); TOL leaves a factor ~5. (A near-rigid shear
# S = 5e7 N/m reaches 5e-4 at 0.05 m: the PSRI full-rule share, weighted by t_b, stiffens.)
TOL_STRIP = 3e-4


def tim_pinned(q, L, T, EI, Ks):
    k = math.sqrt(T / (EI * (1 + T / Ks)))
    return q * L ** 2 / (8 * T) - q * Ks / (T * (Ks + T) * k ** 2) * (1 - 1 / math.cosh(k * L / 2))


def tim_clamped(q, L, T, EI, Ks):
    k = math.sqrt(T / (EI * (1 + T / Ks)))
    return q * L ** 2 / (8 * T) - q * L / (2 * T * k * (1 + T / Ks)) * math.tanh(k * L / 4)


def test_timoshenko_closed_forms_tend_to_euler():
    # docs/analytic-baselines.md: (EI = 100, T = 10 kN) 11.5135 / 7.5669 mm; (1000, 5 kN) 8.6284 / 2.3152 mm
    assert tim_pinned(1000, 1, 1e4, 100, 1e30) == pytest.approx(11.5135e-3, rel=1e-5)
    assert tim_clamped(1000, 1, 1e4, 100, 1e30) == pytest.approx(7.5669e-3, rel=1e-5)
    assert tim_pinned(1000, 1, 5e3, 1000, 1e30) == pytest.approx(8.6284e-3, rel=1e-5)
    assert tim_clamped(1000, 1, 5e3, 1000, 1e30) == pytest.approx(2.3152e-3, rel=1e-4)


def strip_section(D_n, S, z_n=0.0, A11=2e8):
    """nu = 0 strip section: A11 of a steel cord belt, D11 about the neutral surface D_n [N m],
    neutral surface at z_n [m] (B11 = A11 z_n, D11 = D_n + A11 z_n^2), shear S [N/m]."""
    A = np.diag([A11, 2e5, 7e4])
    B = np.diag([A11 * z_n, 0.0, 0.0])
    D = np.diag([D_n + A11 * z_n ** 2, 0.5 * D_n, 0.3 * D_n])
    return ShellSection(A, B, D, np.diag([S, S]), 0.021, q / b / G_ACC, source="test strip")


def strip_mid_deflection(section, T, clamp, cell_type):
    m = plate_mesh(L, b, 0.05, cell_type)
    X = m.nodes
    left, right = np.where(abs(X[:, 0]) < 1e-9)[0], np.where(abs(X[:, 0] - L) < 1e-9)[0]
    rot = (1,) if clamp else ()
    sup = [Support(left, (0, 1, 2), rot), Support(right, (1, 2), rot)]  # right end: dead T (take-up)
    model = ShellModel(m, section, sup, tension=T, gravity=(0, 0, -G_ACC))
    sol = model.solve(self_weight=True)
    mid = np.where(abs(X[:, 0] - L / 2) < 1e-9)[0]
    assert sol.reactions[:, 2].sum() == pytest.approx(q * L, rel=1e-9)
    # end shortening and end rotations (director change d1 = theta_y on this flat strip)
    return -sol.u[mid, 2].mean(), sol.u[right, 0].mean(), sol.rotations[right, 1].mean() - sol.rotations[left, 1].mean()


@pytest.mark.parametrize("cell_type", ["quad9", "triangle6"])
@pytest.mark.parametrize("EI,T", [(100.0, 1e4), (1000.0, 5e3)])
@pytest.mark.parametrize("S", [5e4, 5e6])  # rubber-like (shear dominates) / shear a 1-9 % term
@pytest.mark.parametrize("z_n", [0.0, -1e-3])  # B = 0 / cords 1 mm below the mid-surface
def test_tensioned_strip_with_independent_bending(cell_type, EI, T, S, z_n):
    sec = strip_section(EI / b, S, z_n)
    assert sec.D11_neutral * b == pytest.approx(EI, rel=1e-12)
    Ks = S * b
    w, u_end, d_rot = strip_mid_deflection(sec, T, False, cell_type)
    assert w == pytest.approx(tim_pinned(q, L, T, EI, Ks), rel=TOL_STRIP)
    # the sign of B in the form: at N11 = 0 the mid-surface strain is -z_n kappa11, so the
    # sliding end moves by -z_n (d1(L) - d1(0)); sagging compresses fibres above the neutral
    # surface, so with the neutral surface below (z_n < 0) the end moves in (u < 0).
    # Observed to 5e-4 relative (N11 = 0 holds only in the discrete sense).
    assert u_end == pytest.approx(-z_n * d_rot, rel=2e-3, abs=1e-15)
    assert z_n == 0.0 or u_end < 0.0
    w, _, _ = strip_mid_deflection(sec, T, True, cell_type)
    assert w == pytest.approx(tim_clamped(q, L, T, EI, Ks), rel=TOL_STRIP)


# ------------------------------------------------------------------ (c) orthotropic Navier plate
D_PLATE = np.array([[1000.0, 60.0, 0.0], [60.0, 300.0, 0.0], [0.0, 0.0, 150.0]])  # N m
A_PLATE = np.array([[1.2e8, 1e6, 0.0], [1e6, 4e7, 0.0], [0.0, 0.0, 2e7]])  # N/m (t_b = 10 mm)
S_PLATE = (2e5, 1e5)  # N/m: shear adds 6.1 % to the Kirchhoff centre deflection


def navier_mindlin(D, S, a, b, q, x, y, terms=99):
    """Simply supported (hard) orthotropic Reissner–Mindlin plate, uniform q: per odd (m, n)
    w = W s_x s_y, director d1 = X c_x s_y, d2 = Y s_x c_y; the energy's stationarity gives
    a 3x3 system for (W, X, Y) with load 16 q / (pi^2 m n). S -> inf: the Kirchhoff series
    W = q_mn / (D11 al^4 + 2 (D12 + 2 D66) al^2 be^2 + D22 be^4) of docs/analytic-baselines.md."""
    w = 0.0
    for m in range(1, terms + 1, 2):
        for n in range(1, terms + 1, 2):
            al, be = m * math.pi / a, n * math.pi / b
            K = np.array([[S[0] * al ** 2 + S[1] * be ** 2, S[0] * al, S[1] * be],
                          [S[0] * al, D[0, 0] * al ** 2 + D[2, 2] * be ** 2 + S[0], (D[0, 1] + D[2, 2]) * al * be],
                          [S[1] * be, (D[0, 1] + D[2, 2]) * al * be, D[1, 1] * be ** 2 + D[2, 2] * al ** 2 + S[1]]])
            W = np.linalg.solve(K, [16 * q / (math.pi ** 2 * m * n), 0.0, 0.0])[0]
            w += W * math.sin(al * x) * math.sin(be * y)
    return w


def test_navier_series_kirchhoff_limit():
    D, a, qq, terms = D_PLATE, 1.0, 1000.0, 99
    wk = sum(16 * qq / (math.pi ** 2 * m * n) * math.sin(m * math.pi / 2) * math.sin(n * math.pi / 2)
             / (D[0, 0] * (m * math.pi) ** 4 + 2 * (D[0, 1] + 2 * D[2, 2]) * (m * n * math.pi ** 2) ** 2
                + D[1, 1] * (n * math.pi) ** 4)
             for m in range(1, terms + 1, 2) for n in range(1, terms + 1, 2))
    assert navier_mindlin(D, (1e12, 1e12), a, a, qq, 0.5, 0.5) == pytest.approx(wk, rel=1e-8)
    # isotropic D: the docs/analytic-baselines.md constant 0.00406235 q a^4 / D
    Di = np.array([[1.0, 0.3, 0], [0.3, 1.0, 0], [0, 0, 0.35]])
    assert navier_mindlin(Di, (1e12, 1e12), 1.0, 1.0, 1.0, 0.5, 0.5, 199) == pytest.approx(0.00406235, rel=1e-5)


# quad9 8 x 8: observed <= 1.1e-4 at the three points (16 x 16: 6.5e-6, ~h^4);
# triangle6 32 x 32: <= 1.8e-4 (16 x 16: 2.7e-3). Tolerance 5e-4 for both.
@pytest.mark.parametrize("cell_type,n", [("quad9", 8), ("triangle6", 32)])
def test_orthotropic_navier_plate(cell_type, n):
    a, qq = 1.0, 1000.0
    sec = ShellSection(A_PLATE, np.zeros((3, 3)), D_PLATE, np.diag(S_PLATE), 0.01, qq / G_ACC)
    m = plate_mesh(a, a, a / n, cell_type)
    X = m.nodes
    ex = np.where((abs(X[:, 0]) < 1e-9) | (abs(X[:, 0] - a) < 1e-9))[0]
    ey = np.where((abs(X[:, 1]) < 1e-9) | (abs(X[:, 1] - a) < 1e-9))[0]
    sup = [Support(ex, (0, 1, 2), rotations=(0,)), Support(ey, (0, 1, 2), rotations=(1,))]
    sol = ShellModel(m, sec, sup, gravity=(0, 0, -G_ACC)).solve(self_weight=True)
    for x, y in ((0.5, 0.5), (0.25, 0.5), (0.5, 0.25)):  # D11 != D22: the two quarter points differ
        c = np.argmin(np.linalg.norm(X - [x, y, 0], axis=1))
        ref = navier_mindlin(D_PLATE, S_PLATE, a, a, qq, X[c, 0], X[c, 1])
        assert -sol.u[c, 2] == pytest.approx(ref, rel=5e-4)


# ------------------------------------------------------------------ (d) laminate numbers
def test_single_layer_is_homogeneous():
    Q = bs.plane_stress_Q(1e9, 4e8, 2e8, 0.3)
    t = 0.01
    A, B, D = bs.laminate([(-t / 2, t / 2, Q)])
    assert np.allclose(A, t * Q, rtol=1e-15) and np.allclose(D, t ** 3 / 12 * Q, rtol=1e-14)
    assert np.abs(B).max() == 0.0
    assert np.allclose(bs.shear_stiffness([(t, 3e6, 2e6)]), 5 / 6 * t * np.diag([3e6, 2e6]), rtol=1e-15)
    # the same layer cut in three: same A, B, D
    A3, B3, D3 = bs.laminate([(-t / 2, -t / 6, Q), (-t / 6, t / 5, Q), (t / 5, t / 2, Q)])
    assert np.allclose(A3, A, rtol=1e-14) and np.abs(B3).max() < 1e-15 * t * np.abs(A).max()
    assert np.allclose(D3, D, rtol=1e-13)


def test_symmetric_stacks_have_no_coupling():
    st = dict(bs.PRESETS["ST2500"], top_cover=7e-3, bottom_cover=7e-3)
    st.pop("form")
    fb = dict(bs.PRESETS["EP800/4"], top_cover=3e-3, bottom_cover=3e-3, skim_thickness=0.3e-3)
    fb.pop("form")
    for sec in (bs.steel_cord_section(**st), bs.fabric_section(**fb)):
        assert np.abs(sec.B).max() < 1e-14 * sec.A[0, 0] * sec.thickness


def test_unequal_covers_coupling_sign():
    """Top cover (+e3) thicker: the cords sit below the mid-surface at z_c = (b - t)/2 < 0.
    With Q = Q_r + dQ in the cord layer, B = Q_r int z dz (= 0 over the whole thickness)
    + dQ d z_c, so B11 = (Q11_cord_layer - Q11_rubber) d z_c < 0, and the neutral surface
    z_n = B11 / A11 lies below the mid-surface too."""
    p = dict(bs.PRESETS["ST2500"])
    p.pop("form")
    sec = bs.steel_cord_section(**p)
    c = bs.cord_layer(p["cord_diameter"], p["cord_pitch"], p["cord_modulus"], p["rubber_modulus"],
                      p["rubber_poisson"])
    Qc = bs.plane_stress_Q(c["E1"], c["E2"], c["G12"], c["nu12"])
    Qr = bs.plane_stress_Q(p["rubber_modulus"], p["rubber_modulus"],
                           p["rubber_modulus"] / (2 * (1 + p["rubber_poisson"])), p["rubber_poisson"])
    z_c = (p["bottom_cover"] - p["top_cover"]) / 2
    assert z_c < 0 and sec.B[0, 0] < 0
    assert np.allclose(sec.B, (Qc - Qr) * p["cord_diameter"] * z_c, rtol=1e-10)
    assert -1.2e-3 < sec.B[0, 0] / sec.A[0, 0] < -0.9e-3  # neutral surface ~ at the cords
    # swapping the covers flips the sign
    sw = bs.steel_cord_section(**dict(p, top_cover=p["bottom_cover"], bottom_cover=p["top_cover"]))
    assert np.allclose(sw.B, -sec.B, rtol=1e-10)
    # D11_neutral is the D11 about the neutral surface: independent of the reference surface
    A, B, D = bs.laminate([(-0.004, 0.001, Qr), (0.001, 0.003, Qc), (0.003, 0.006, Qr)])
    zn = B[0, 0] / A[0, 0]
    _, B2, D2 = bs.laminate([(-0.004 - zn, 0.001 - zn, Qr), (0.001 - zn, 0.003 - zn, Qc),
                             (0.003 - zn, 0.006 - zn, Qr)])
    assert abs(B2[0, 0]) < 1e-12 * abs(B[0, 0])
    assert ShellSection(A, B, D, np.eye(2), 0.01).D11_neutral == pytest.approx(D2[0, 0], rel=1e-10)


def test_steel_cord_preset():
    """ST2500: A11 ~ 200 MN/m (the three_idlers case's E_L t), D11 one to two orders below
    the homogeneous E_L t^3/12 = 7.3 kN m; membrane EA of the cords exact."""
    sec = bs.section_from_case(_values(preset="ST2500"), {"thickness": None, "mass_per_area": MASS})
    p = bs.PRESETS["ST2500"]
    d, pitch, Ec = p["cord_diameter"], p["cord_pitch"], p["cord_modulus"]
    assert sec.thickness == pytest.approx(0.021, rel=1e-12)
    assert sec.A[0, 0] == pytest.approx(200e6, rel=0.01)
    D_hom = BELT["E_L"] * THK ** 3 / 12
    for D11 in (sec.D[0, 0], sec.D11_neutral):
        assert D_hom / 100 < D11 < D_hom / 10
    # cords' EA per width is exact in the rule of mixtures; the rest is rubber (< 0.5 %)
    EA = Ec * math.pi * d ** 2 / 4 / pitch
    assert 0 < sec.A[0, 0] - EA < 5e-3 * EA
    # D11_neutral = cords' own bending + rubber (+ a few N m of rubber offset terms)
    own = p["cord_bending_factor"] * Ec * math.pi * d ** 4 / 64 / pitch
    assert own < sec.D11_neutral < own + 15.0
    # transverse: rubber dominated, ~ E_T t of the case (9.5 MPa x 21 mm = 0.2 MN/m)
    assert 0.1e6 < sec.A[1, 1] < 0.5e6 and sec.A[1, 1] < 2e-3 * sec.A[0, 0]
    # a softer cord (wires slipping) lowers D11 by exactly the cords' EI difference
    soft = bs.section_from_case(_values(preset="ST2500", cord_bending_factor=0.02),
                                {"thickness": None, "mass_per_area": MASS})
    assert sec.D[0, 0] - soft.D[0, 0] == pytest.approx(0.18 * Ec * math.pi * d ** 4 / 64 / pitch, rel=1e-10)


def test_fabric_preset():
    sec = bs.section_from_case(_values(preset="EP800/4"), {"thickness": None, "mass_per_area": 15.0})
    assert sec.thickness == pytest.approx(4 * 1.05e-3 + 7e-3, rel=1e-12)
    assert sec.A[0, 0] == pytest.approx(8 * 800e3, rel=0.05)  # ~8 x rated strength [N/mm] per mm
    assert 2 < sec.A[0, 0] / sec.A[1, 1] < 10  # warp / weft
    assert 0 < sec.D11_neutral < sec.D[0, 0] < sec.A[0, 0] * sec.thickness ** 2 / 12


def test_measured_section():
    kw = dict(membrane_L=2e8, membrane_T=2e5, membrane_shear=6e4, nu_LT=0.3, bending_L=150.0,
              bending_T=8.0, bending_twist=2.0, shear_13=5e4, shear_23=4e4)
    sec = bs.section_from_case(_values(form="measured", **kw), {"thickness": 0.021, "mass_per_area": MASS})
    d = 1 - 0.3 ** 2 * 2e5 / 2e8
    assert sec.A[0, 0] == pytest.approx(2e8 / d) and sec.A[0, 1] == pytest.approx(0.3 * 2e5 / d)
    assert np.linalg.inv(sec.D)[0, 0] == pytest.approx(1 / 150.0, rel=1e-12)  # strip stiffness
    assert sec.D[2, 2] == 2.0 and np.array_equal(sec.S, np.diag([5e4, 4e4])) and not sec.B.any()
    # the measured form reproduces the homogeneous one with E t, E t^3/12, G t, 5/6 G t
    mat = ShellMaterial(**BELT, thickness=THK, mass_per_area=MASS).section()
    t = THK
    kw = dict(membrane_L=BELT["E_L"] * t, membrane_T=BELT["E_T"] * t, membrane_shear=BELT["G_LT"] * t,
              nu_LT=0.3, bending_L=BELT["E_L"] * t ** 3 / 12, bending_T=BELT["E_T"] * t ** 3 / 12,
              bending_twist=BELT["G_LT"] * t ** 3 / 12, shear_13=5 / 6 * 3e6 * t, shear_23=5 / 6 * 3e6 * t)
    ms = bs.section_from_case(_values(form="measured", **kw), {"thickness": t, "mass_per_area": MASS})
    for M in ("A", "D", "S"):
        assert np.allclose(getattr(ms, M), getattr(mat, M), rtol=1e-14)


@pytest.mark.parametrize("values,belt,key", [
    (dict(), {"thickness": THK}, "belt_section.form"),
    (dict(form="steel_cord", cord_diameter=7e-3), {"thickness": None}, "belt_section.cord_pitch"),
    (dict(preset="ST2500", E_L=1e9), {"thickness": None}, "belt_section.E_L"),
    (dict(preset="ST2500", form="fabric"), {"thickness": None}, "belt_section.form"),
    (dict(preset="ST2500", cord_diameter=15e-3), {"thickness": None}, "belt_section.cord_diameter"),
    (dict(preset="ST2500"), {"thickness": 0.018}, "belt.thickness"),
    (dict(form="homogeneous", **BELT), {"thickness": None}, "belt.thickness"),
    (dict(form="homogeneous", **dict(BELT, nu_LT=0.5, E_L=1e6, E_T=9e6)), {"thickness": THK}, "belt_section.nu_LT"),
    (dict(preset="EP800/4", cord_pitch=0.015), {"thickness": None}, "belt_section.cord_pitch"),
])
def test_check_errors(values, belt, key):
    with pytest.raises(CaseError) as e:
        bs.check("case.toml", _values(**values), dict(belt, mass_per_area=MASS))
    assert e.value.key == key and "case.toml" in str(e.value)


def test_check_ok_and_schema():
    out = bs.check("case.toml", _values(preset="ST2500", top_cover=10e-3), {"thickness": 0.023, "mass_per_area": MASS})
    assert out["form"] == "steel_cord" and out["top_cover"] == 10e-3
    for name, key in bs.SECTION.keys.items():
        assert key.doc and key.default is None, name
        if key.type is float and name not in ("nu_LT", "cord_bending_factor", "rubber_poisson",
                                                       "bottom_cover_loss_factor", "top_cover_loss_factor"):
            assert key.unit, name


# ------------------------------------------------------------------ (e) bending length
def test_bending_length_from_actual_D():
    T, B = 10e3, 0.8
    sec = bs.section_from_case(_values(preset="ST2500"), {"thickness": None, "mass_per_area": MASS})
    lb = sec.bending_length(T, B)
    assert lb == pytest.approx(math.sqrt(sec.D11_neutral * B / T), rel=1e-14)
    info = bs.describe(sec, T, B)
    assert info["bending_length_m"] == lb and info["D11_neutral_N_m"] == sec.D11_neutral
    assert info["bending_length_mid_m"] == pytest.approx(math.sqrt(sec.D[0, 0] * B / T), rel=1e-14)
    assert 0.05 < lb < 0.2 and info["bending_length_homogeneous_m"] > 5 * lb  # old model: 0.77 m
    # homogeneous: the old E_L t^3 / 12 / (1 - nu_LT nu_TL) formula
    mat = ShellMaterial(**BELT, thickness=THK, mass_per_area=MASS)
    nu_TL = BELT["nu_LT"] * BELT["E_T"] / BELT["E_L"]
    old = math.sqrt(BELT["E_L"] * THK**3 / (12 * (1 - BELT["nu_LT"] * nu_TL)) * B / T)
    assert mat.bending_length(T, B) == pytest.approx(old, rel=1e-14)


def test_nonlinear_tangent_symmetric_with_coupling():
    """The Green–Lagrange model with B != 0: its residual must be the gradient of the energy
    1/2 E.A.E + E.B.kappa + 1/2 kappa.D.kappa (all coupling terms present, right signs), so
    the tangent at a deformed state is symmetric (to round-off)."""
    from adapters.shell_nonlinear import NonlinearShellModel

    sec = strip_section(1000.0, 5e6, -1e-3)
    m = plate_mesh(L, b, 0.1, "quad9")
    X = m.nodes
    left, right = np.where(abs(X[:, 0]) < 1e-9)[0], np.where(abs(X[:, 0] - L) < 1e-9)[0]
    model = NonlinearShellModel(m, sec, [Support(left, (0, 1, 2)), Support(right, (1, 2))], tension=1e4,
                                gravity=(0, 0, -G_ACC))
    sol = model.solve(self_weight=True)
    J = model._tangent(model.last_x)
    Jt = J.copy()
    Jt.transpose()
    Jt.axpy(-1.0, J)
    assert Jt.norm() <= 1e-12 * J.norm()
    lin = model.solve_linear(self_weight=True)
    # sag ratio ~ 1.4e-3 here: nonlinear and linear agree to ~4 s^2 (+ the EI share)
    assert np.abs(sol.u[:, 2]).max() == pytest.approx(np.abs(lin.u[:, 2]).max(), rel=1e-3)
