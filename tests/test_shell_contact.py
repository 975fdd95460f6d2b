"""Unilateral supports, ties between node pairs and forming prestress of the linear shell
(adapters/dolfinx_shell.py, adapters/contact_supports.py; docs/shell-theory.md).

Strips of Q9 cells built here (beam-like: nu = 0, so a strip bends cylindrically like a
beam of EI = E b t^3 / 12). Tolerance origins:
* DISC = 1e-3: discretisation against beam theory; tests/test_shell_strip.py measures ~1e-4
  at 20 elements per span, the same mesh density here (the Timoshenko shear term is part of
  the closed forms, t/L = 0.01).
* ROUND = 1e-8: what is exact in the discrete system (statics of determinate supports,
  constraints imposed by the change of basis, identical operators) up to LU round-off
  (observed 1e-12 .. 1e-14).
Measured against the closed forms (this file's meshes): mid-span deflection -1.0e-4, lift of
the unloaded overhang -1e-10, end reaction of the continuous beam -3.5e-5, gap cases
-2.5e-5, sliding/welded layers -2.5e-5, welded layers one thickness apart (8 EI) -6.4e-6,
forming arc 2.3e-4 (48 cells over 120 deg).
"""
import numpy as np
import pytest

from adapters.contact_supports import MechanismError
from adapters.dolfinx_shell import ShellMaterial, ShellModel, Support, Tie, cylinder_forming_curvature
from adapters.interfaces import KAPPA_SHEAR
from meshes.shell_mesh import CellBlock, ShellMesh

DISC = 1e-3
ROUND = 1e-8
E, T_, B_, L = 2e9, 0.01, 0.1, 1.0  # Pa, thickness, width, span [m]
MAT = ShellMaterial.isotropic(E, 0.0, T_, mass_per_area=1.0)
EI = E * B_ * T_**3 / 12
SB = KAPPA_SHEAR * E / 2 * T_ * B_  # shear stiffness of the strip [N]


def q9_grid(f, n1, n2, periodic=False):
    """Q9 mesh of the map f(s1, s2) -> (.., 3) over [0, 1]^2 with n1 x n2 cells (gmsh node
    order); ``periodic``: the last node column along s1 is the first (a closed ring)."""
    m1 = 2 * n1 if periodic else 2 * n1 + 1
    s1, s2 = np.meshgrid(np.arange(m1) / (2 * n1), np.arange(2 * n2 + 1) / (2 * n2), indexing="ij")
    nodes = f(s1.ravel(), s2.ravel())
    idx = lambda i, j: (i % m1) * (2 * n2 + 1) + j  # noqa: E731
    cells = []
    for i in range(0, 2 * n1, 2):
        for j in range(0, 2 * n2, 2):
            cells.append([idx(i, j), idx(i + 2, j), idx(i + 2, j + 2), idx(i, j + 2), idx(i + 1, j),
                          idx(i + 2, j + 1), idx(i + 1, j + 2), idx(i, j + 1), idx(i + 1, j + 1)])
    return ShellMesh(nodes, [CellBlock("quad9", np.array(cells))])


def strip(length, n, z=0.0):
    return q9_grid(lambda a, b: np.stack([a * length, b * B_, np.full_like(a, z)], 1), n, 2)


def line(mesh, x, offset=0):
    return offset + np.flatnonzero(np.abs(mesh.nodes[:, 0] - x) < 1e-9)


def line_force(mesh, x, F, offset=0):
    """Nodal forces (N, 3) of a total force F (3,) spread evenly across the width at x."""
    out = np.zeros((len(mesh.nodes), 3))
    nodes = line(mesh, x)
    y = mesh.nodes[nodes, 1] / B_ * 4  # 0 .. 4: the nodes of two cells across
    # consistent weights of a uniform line load on the quadratic edges: 1/6, 4/6, 1/6 per edge
    w = np.select([np.isclose(y, 0) | np.isclose(y, 4), np.isclose(y, 2)], [1.0, 2.0], 4.0)
    out[nodes] = np.outer(w / w.sum(), F)
    return out


# ----------------------------------------------------------------------------- unilateral
def _in_plane(mesh, x):
    """x and y of one node, y of another on the line at x: no in-plane rigid mode, vertical free."""
    n = line(mesh, x)
    n0, n1 = n[np.argmin(mesh.nodes[n, 1])], n[np.argmax(mesh.nodes[n, 1])]
    return [Support([n0], (0, 1)), Support([n1], (0,))]


@pytest.fixture(scope="module")
def two_spans():
    return strip(2 * L, 40)


def _three_supports(m, unilateral, P=100.0, gap=(0.0, 0.0, 0.0), friction=None):
    sup = [Support(line(m, x), direction=(0, 0, 1), unilateral=unilateral,
                   gap=g if unilateral else None, friction=friction, slide=(1, 0, 0) if friction else None)
           for x, g in zip((0.0, L, 2 * L), gap)]
    return sup + _in_plane(m, 1.5 * L)


def test_bilateral_end_support_pulls(two_spans):
    """Precondition: the continuous beam holds its unloaded end down with 3P/32."""
    m, P = two_spans, 100.0
    sol = ShellModel(m, MAT, _three_supports(m, False)).solve(line_force(m, 1.5 * L, (0, 0, -P)))
    assert sol.reactions[line(m, 0.0), 2].sum() == pytest.approx(-3 * P / 32, rel=DISC)


def test_unilateral_end_support_lifts(two_spans):
    m, P = two_spans, 100.0
    model = ShellModel(m, MAT, _three_supports(m, True))
    sol = model.solve(line_force(m, 1.5 * L, (0, 0, -P)))
    c = sol.contact
    assert c.converged
    end = np.isin(c.nodes, line(m, 0.0))
    assert not c.in_contact[end].any() and c.in_contact[~end].all()
    assert np.all(c.force[end] == 0.0) and np.all(c.force >= 0.0)
    assert np.all(sol.reactions[line(m, 0.0)] == 0.0)
    for x in (L, 2 * L):  # simply supported span: P/2 each (statics, exact)
        assert sol.reactions[line(m, x), 2].sum() == pytest.approx(P / 2, rel=ROUND)
    w_mid = -sol.u[line(m, 1.5 * L), 2].mean()
    assert w_mid == pytest.approx(P * L**3 / (48 * EI) + P * L / (4 * SB), rel=DISC)
    lift = sol.u[line(m, 0.0), 2]  # unloaded overhang: rotation P L^2 / (16 EI) at the support
    assert np.allclose(lift, P * L**3 / (16 * EI), rtol=DISC)
    assert np.allclose(c.gap[end], sol.u[c.nodes[end], 2], rtol=ROUND)  # gap 0 + u . d


@pytest.mark.parametrize("ratio", [1.5, 0.5])
def test_gap_middle_support(two_spans, ratio):
    """Span 2L on its end supports, P at the middle over a support with gap g0: untouched
    while g0 > the free deflection w0; else the contact carries P (1 - g0 / w0)."""
    m, P = two_spans, 100.0
    w0 = P * (2 * L) ** 3 / (48 * EI) + P * 2 * L / (4 * SB)
    g0 = ratio * w0
    model = ShellModel(m, MAT, _three_supports(m, True, gap=(0.0, g0, 0.0)))
    sol = model.solve(line_force(m, L, (0, 0, -P)))
    mid = np.isin(sol.contact.nodes, line(m, L))
    R_mid = sol.reactions[line(m, L), 2].sum()
    w = -sol.u[line(m, L), 2]
    if ratio > 1:
        assert not sol.contact.in_contact[mid].any() and R_mid == 0.0
        assert np.allclose(w, w0, rtol=DISC)
    else:
        assert sol.contact.in_contact.all()
        assert np.allclose(w, g0, rtol=ROUND)  # closed to the gap
        assert R_mid == pytest.approx(P * (1 - ratio), rel=DISC)
    assert sol.reactions[:, 2].sum() == pytest.approx(P, rel=ROUND)


def test_unilateral_with_friction_balances(two_spans):
    m, P, H, mu = two_spans, 100.0, 40.0, 0.3
    model = ShellModel(m, MAT, _three_supports(m, True, friction=mu))
    F = line_force(m, 1.5 * L, (0, 0, -P)) + line_force(m, 2 * L, (H, 0, 0))
    sol = model.solve(F)
    c, fr = sol.contact, sol.friction
    assert c.converged and fr.converged
    assert np.allclose(sol.reactions.sum(0) + F.sum(0), 0.0, atol=ROUND * P)
    lam = dict(zip(c.nodes, c.force))
    N = np.array([lam[n] for n in fr.nodes])
    assert np.allclose(fr.normal, N, atol=ROUND * P)  # friction sees the contact force
    assert np.all(np.abs(fr.force) <= mu * np.maximum(N, 0) * (1 + 1e-9) + 1e-12 * P)
    lifted = np.isin(fr.nodes, line(m, 0.0))
    assert np.all(fr.force[lifted] == 0.0) and np.all(N[lifted] == 0.0)
    assert np.any(fr.state != 0)  # the load makes some nodes slip: the law is exercised
    for x in (L, 2 * L):  # friction at the mid-surface adds no moment: still P/2 each
        assert sol.reactions[line(m, x), 2].sum() == pytest.approx(P / 2, rel=ROUND)


def test_unilateral_with_friction_sets_do_not_depend_on_round_off(two_spans):
    """The load case above with the load perturbed by 1e-12 of itself (round-off of another
    platform): the lifted end's friction entries have force and slide 0 and the sets must
    not follow the round-off's sign. Same sets every time, the same forces to ROUND."""
    m, P, H, mu = two_spans, 100.0, 40.0, 0.3
    model = ShellModel(m, MAT, _three_supports(m, True, friction=mu))
    F = line_force(m, 1.5 * L, (0, 0, -P)) + line_force(m, 2 * L, (H, 0, 0))
    ref = model.solve(F)
    rng = np.random.default_rng(7)
    for _ in range(10):
        sol = model.solve(F * (1 + 1e-12 * rng.standard_normal(F.shape)))
        assert sol.contact.converged and sol.friction.converged
        assert np.array_equal(sol.contact.in_contact, ref.contact.in_contact)
        assert np.array_equal(sol.friction.state, ref.friction.state)
        assert np.abs(sol.friction.force - ref.friction.force).max() < ROUND * P
    lifted = np.isin(ref.friction.nodes, line(m, 0.0))
    assert np.all(ref.friction.state[lifted] == 0)  # no contact, no slide: nothing slips


def test_lift_off_to_a_mechanism_is_an_error(two_spans):
    m = two_spans
    model = ShellModel(m, MAT, _three_supports(m, True))
    with pytest.raises(MechanismError, match="mechanism"):
        model.solve(line_force(m, 1.5 * L, (0, 0, 100.0)))


def test_unilateral_input_errors(two_spans):
    with pytest.raises(ValueError, match="direction"):
        Support([0], (2,), unilateral=True)
    with pytest.raises(ValueError, match="unilateral"):
        Support([0], direction=(0, 0, 1), gap=0.01)
    m = two_spans
    with pytest.raises(ValueError, match="another translation"):
        ShellModel(m, MAT, _three_supports(m, True) + [Support(line(m, 0.0)[:1], (0,))])


def _ring_on_rolls(width=0.1, n=24):
    """A closed tube (axis y) on four roll lines at 45, 135, 225, 315 deg that push inward,
    Coulomb friction along the rolls' axes (tangential): only friction holds the twist."""
    m = cylinder(2 * np.pi, n, periodic=True)
    phi = np.arctan2(m.nodes[:, 0], m.nodes[:, 2])
    sup = []
    for a in np.radians([45, 135, -135, -45]):
        nodes = np.flatnonzero(np.abs(np.angle(np.exp(1j * (phi - a)))) < 1e-9)
        d = -m.nodes[nodes] * [1, 0, 1] / R
        sup.append(Support(nodes, direction=d, unilateral=True, friction=0.3, slide=np.cross((0, 1, 0), d)))
    top = np.flatnonzero(np.abs(phi) < 1e-9)
    return m, sup + [Support(top[:1], (1,))], top


@pytest.mark.parametrize("push", [0.1, 3.0])
def test_twist_held_by_friction_only(push):
    """Weight W plus a tangential push p W at the top: the rolls' friction holds the twist
    while p W R stays below what mu times the contact forces can hold (p = 0.1), and the
    ring turns in the rolls - a mechanism, said so - when it cannot (p = 3)."""
    m, sup, top = _ring_on_rolls()
    model = ShellModel(m, FORM, sup, axis=(0, 1, 0), gravity=(0, 0, -9.81))
    W = float(-model.weight[2])
    F = np.zeros((len(m.nodes), 3))
    F[top, 0] = push * W / len(top)
    if push > 1:
        with pytest.raises(MechanismError, match="mechanism"):
            model.solve(F, self_weight=True)
        return
    sol = model.solve(F, self_weight=True)
    fr, c = sol.friction, sol.contact
    assert c.converged and fr.converged
    load = F.sum(0) + model.weight
    assert np.allclose(sol.reactions.sum(0), -load, atol=ROUND * W)
    x = m.nodes
    twist = np.cross(x, sol.reactions + F + model.area_load(model.weight / model.area))[:, 1].sum()
    assert abs(twist) < ROUND * W * R  # moments about the axis balance (friction carries them)
    assert np.all(np.abs(fr.force) <= 0.3 * np.maximum(fr.normal, 0) * (1 + 1e-9) + ROUND * W)
    assert np.abs(fr.force).sum() > 0.05 * W  # friction does carry the twist


def test_a_solve_started_from_the_last_one_gives_the_cold_answer():
    """Each contact/friction solve starts from the model's last solution (the coupled loop's
    loads change a little between solves). Started from the p = 0.1 solution, p = 0.2 gives
    what a fresh model's cold start gives, to ROUND; and a load friction cannot hold is still
    a mechanism, said so, whatever the start."""
    m, sup, top = _ring_on_rolls()

    def load(model, push):
        F = np.zeros((len(m.nodes), 3))
        F[top, 0] = push * float(-model.weight[2]) / len(top)
        return F

    warm = ShellModel(m, FORM, sup, axis=(0, 1, 0), gravity=(0, 0, -9.81))
    warm.solve(load(warm, 0.1), self_weight=True)
    got = warm.solve(load(warm, 0.2), self_weight=True)
    cold = ShellModel(m, FORM, sup, axis=(0, 1, 0), gravity=(0, 0, -9.81))
    ref = cold.solve(load(cold, 0.2), self_weight=True)
    W = float(-cold.weight[2])
    assert got.friction.converged and got.friction.iterations < ref.friction.iterations
    assert np.array_equal(got.contact.in_contact, ref.contact.in_contact)
    assert np.array_equal(got.friction.state, ref.friction.state)
    assert np.abs(got.reactions - ref.reactions).max() < ROUND * W
    assert np.abs(got.u - ref.u).max() < ROUND * np.abs(ref.u).max()
    with pytest.raises(MechanismError, match="mechanism"):
        warm.solve(load(warm, 3.0), self_weight=True)


# ----------------------------------------------------------------------------- ties
@pytest.fixture(scope="module")
def layers():
    """Two coincident cantilever strips (a: nodes 0..N-1, b: N..2N-1) and the pairs."""
    s = strip(L, 20)
    n = len(s.nodes)
    mesh = ShellMesh(np.vstack([s.nodes, s.nodes]), [CellBlock("quad9", np.vstack([s.blocks[0].cells,
                                                                                      s.blocks[0].cells + n]))])
    return s, mesh, n


def _pairs(s, n, root=True):
    a = np.arange(n) if root else np.flatnonzero(s.nodes[:, 0] > 1e-9)
    return np.stack([a, a + n], 1)


def _tip(s, n, F, layer):
    f = np.zeros((2 * n, 3))
    f[layer * n:(layer + 1) * n] = line_force(s, L, F)
    return f


def test_welded_layers_are_one_strip_of_both_stiffnesses(layers):
    s, mesh, n = layers
    clamp = Support(line(s, 0.0), (0, 1, 2), rotations=(0, 1, 2))
    F = _tip(s, n, (30.0, 0.0, -10.0), 1)
    sol = ShellModel(mesh, MAT, [clamp], ties=[Tie(_pairs(s, n), (0, 0, 1), model="welded")]).solve(F)
    double = ShellMaterial.isotropic(2 * E, 0.0, T_, mass_per_area=1.0)
    ref = ShellModel(s, double, [clamp]).solve(F[n:])
    assert np.abs(sol.u[:n] - ref.u).max() < ROUND * np.abs(ref.u).max()
    assert np.abs(sol.u[n:] - ref.u).max() < ROUND * np.abs(ref.u).max()
    assert np.allclose(sol.reactions.sum(0), -F.sum(0), atol=ROUND * 30)
    # b has no support: the ties take its whole load into a (statics, exact)
    assert np.allclose(sol.ties.force.sum(0), -F.sum(0), atol=ROUND * 30)


def _two_clamped(s, n):
    return [Support(np.concatenate([line(s, 0.0), line(s, 0.0, n)]), (0, 1, 2), rotations=(0, 1, 2))]


@pytest.mark.parametrize("model", ["sliding", "welded"])
def test_sliding_tie_transmits_normal_not_shear(layers, model):
    """Both clamped at the root, tied elsewhere; tip load on b: a vertical load is shared
    (both deflect as one strip of 2 EI), an axial one stays in b when sliding."""
    s, mesh, n = layers
    tie = Tie(_pairs(s, n, root=False), (0, 0, 1), model=model, unilateral=False)
    m = ShellModel(mesh, MAT, _two_clamped(s, n), ties=[tie])
    P, H = 10.0, 30.0
    tipn = line(s, L)
    sol = m.solve(_tip(s, n, (0, 0, -P), 1))
    w_a, w_b = -sol.u[tipn, 2], -sol.u[tipn + n, 2]
    assert np.allclose(w_a, w_b, rtol=ROUND)
    assert np.allclose(w_b, P * L**3 / (3 * 2 * EI) + P * L / (2 * SB), rtol=DISC)
    sol = m.solve(_tip(s, n, (H, 0, 0), 1))
    ea = E * T_ * B_
    if model == "sliding":
        assert np.abs(sol.u[tipn, 0]).max() < ROUND * H * L / ea
        assert np.allclose(sol.u[tipn + n, 0], H * L / ea, rtol=DISC)
        assert np.abs(sol.ties.force[:, :2]).max() == 0.0  # normal-only: no tangential force
    else:
        assert np.allclose(sol.u[tipn, 0], H * L / (2 * ea), rtol=DISC)
        assert np.allclose(sol.u[tipn + n, 0], H * L / (2 * ea), rtol=DISC)


def test_unilateral_tie_opens_and_closes(layers):
    s, mesh, n = layers
    m = ShellModel(mesh, MAT, _two_clamped(s, n), ties=[Tie(_pairs(s, n, root=False), (0, 0, 1))])
    P, tipn = 10.0, line(s, L)
    up = m.solve(_tip(s, n, (0, 0, P), 1))  # pulls b away from a: the tie opens
    assert up.contact is None and not up.ties.in_contact.any()  # no unilateral supports
    assert np.all(up.ties.normal_force == 0.0)
    assert np.abs(up.u[:n]).max() < ROUND * np.abs(up.u).max()
    assert np.allclose(up.u[tipn + n, 2], P * L**3 / (3 * EI) + P * L / SB, rtol=DISC)
    assert np.all(up.ties.opening >= 0.0)
    down = m.solve(_tip(s, n, (0, 0, -P), 1))  # presses b on a: shared like one strip
    t = down.ties
    assert np.all(t.normal_force >= 0.0) and np.all(t.opening[t.in_contact] == pytest.approx(0.0, abs=1e-14))
    # the inner pairs have force 0 and opening 0 (both strips bend alike; round-off 1e-11 of
    # the deflection): in contact by definition (opening <= 1e-8 of the displacement scale)
    assert t.in_contact.all()
    assert np.allclose(-down.u[tipn, 2], P * L**3 / (6 * EI) + P * L / (2 * SB), rtol=DISC)
    assert t.normal_force.sum() == pytest.approx(P / 2, rel=DISC)


def test_dependent_side_does_not_matter(layers):
    """y held on every node of b instead of a (harmless: the strips bend cylindrically under
    vertical loads, u_y = 0) makes a the dependent node of each sliding pair: forces,
    openings and deflections as with b dependent."""
    s, mesh, n = layers
    tie = Tie(_pairs(s, n, root=False), (0, 0, 1))
    for P in (10.0, -10.0):
        f = _tip(s, n, (0, 0, P), 1)
        ref = ShellModel(mesh, MAT, _two_clamped(s, n) + [Support(np.arange(n), (1,))], ties=[tie]).solve(f)
        model = ShellModel(mesh, MAT, _two_clamped(s, n) + [Support(np.arange(n) + n, (1,))], ties=[tie])
        assert not model._ties["dep_is_b"].any()  # the case this test is about
        got = model.solve(f)
        assert np.abs(got.u - ref.u).max() < ROUND * np.abs(ref.u).max()
        assert np.array_equal(got.ties.in_contact, ref.ties.in_contact)
        assert np.abs(got.ties.normal_force - ref.ties.normal_force).max() < ROUND * abs(P)
        assert np.abs(got.ties.opening - ref.ties.opening).max() < ROUND * np.abs(ref.u).max()


def test_welded_layers_on_unilateral_supports(two_spans):
    """Ties whose master nodes carry direction (unilateral) supports: the welded pair on the
    three line supports is the single strip of 2 E, lift-off included."""
    m = two_spans
    n = len(m.nodes)
    mesh = ShellMesh(np.vstack([m.nodes, m.nodes]), [CellBlock("quad9", np.vstack([m.blocks[0].cells,
                                                                                      m.blocks[0].cells + n]))])
    F = line_force(m, 1.5 * L, (0, 0, -100.0))
    tie = Tie(np.stack([np.arange(n), np.arange(n) + n], 1), (0, 0, 1), model="welded")
    got = ShellModel(mesh, MAT, _three_supports(m, True), ties=[tie]).solve(np.vstack([0 * F, F]))
    double = ShellMaterial.isotropic(2 * E, 0.0, T_, mass_per_area=1.0)
    ref = ShellModel(m, double, _three_supports(m, True)).solve(F)
    assert np.abs(got.u[n:] - ref.u).max() < ROUND * np.abs(ref.u).max()
    assert np.array_equal(got.contact.in_contact, ref.contact.in_contact)
    assert np.abs(got.contact.force - ref.contact.force).max() < ROUND * 100.0


@pytest.fixture(scope="module")
def offset_layers():
    """The cantilever strips one thickness apart (b at z = t over a at z = 0): the two layers
    of an overlap, mid-surfaces T_ apart."""
    s = strip(L, 20)
    n = len(s.nodes)
    top = s.nodes + [0.0, 0.0, T_]
    mesh = ShellMesh(np.vstack([s.nodes, top]), [CellBlock("quad9", np.vstack([s.blocks[0].cells,
                                                                                s.blocks[0].cells + n]))])
    return s, mesh, n


def _arc_layers(radius=0.125, angle=np.pi / 2, n=12):
    """Two concentric quarter arcs (a on ``radius``, b one thickness T_ further out, node i of a
    under node i of b): a curved overlap, whose arm x_b - x_a turns along the arc."""
    arc = lambda r: q9_grid(lambda s1, s2: np.stack([r * np.sin(s1 * angle), s2 * B_, r * np.cos(s1 * angle)], 1),  # noqa: E731
                            n, 2)
    a, b = arc(radius), arc(radius + T_)
    k = len(a.nodes)
    mesh = ShellMesh(np.vstack([a.nodes, b.nodes]), [CellBlock("quad9", np.vstack([a.blocks[0].cells,
                                                                                    a.blocks[0].cells + k]))])
    pairs = np.stack([np.arange(k), np.arange(k) + k], 1)
    normal = b.nodes - a.nodes
    return mesh, pairs, normal / np.linalg.norm(normal, axis=1, keepdims=True), k


@pytest.mark.parametrize("dep", ["b", "a"])
def test_welded_offset_pair_moves_rigidly_without_tie_force(dep):
    """A curved welded pair (the arm turns along the arc), the root of one layer clamped at a
    prescribed small rigid rotation and translation, no load: both layers follow that rigid
    motion and the ties carry nothing. A weld without the arm (u_b = u_a) moves b by
    theta x (x_b - r(x)): with an arm r that turns along the arc that strains b (measured: the
    motion 0.24 off, tie forces 5.6e-3 E t b |theta|; with the arm 1e-12 and 1e-13)."""
    mesh, pairs, normal, k = _arc_layers()
    x = mesh.nodes
    root = np.flatnonzero(np.abs(x[:, 0]) < 1e-12)
    clamped = root[root < k] if dep == "b" else root[root >= k]  # the other layer is dependent
    m = ShellModel(mesh, MAT, [Support(clamped, (0, 1, 2), rotations=(0, 1, 2))], axis=(0, 1, 0),
                   ties=[Tie(pairs, normal, model="welded")])
    assert m._ties["dep_is_b"].all() == (dep == "b")
    th0, u0 = np.array([2e-3, -3e-3, 1e-3]), np.array([1e-4, -2e-4, 3e-4])
    rigid = u0 + np.cross(th0, x)
    vals = np.hstack([rigid[clamped], np.tile(th0, (len(clamped), 1))])
    sol, r = m._solve_local(np.zeros(m.n_dofs), (m.node_dofs[clamped].ravel(), vals.ravel()))
    ties = m._tie_forces(sol, r)
    assert np.abs(sol.u - rigid).max() < ROUND * np.abs(rigid).max()
    assert np.abs(sol.rotations - th0).max() < ROUND * np.abs(th0).max()
    f_scale = E * T_ * B_ * np.abs(th0).max()  # the force of a strain theta in the layer
    assert np.abs(ties.force).max() < ROUND * f_scale
    assert np.abs(ties.moment).max() < ROUND * f_scale * T_


@pytest.mark.parametrize("layer", [0, 1])
def test_welded_offset_layers_bend_as_one_section_of_both(offset_layers, layer):
    """Two layers of thickness t, mid-surfaces t apart, welded: one 2t-thick section,
    EI = E b (2t)^3 / 12 = 8 x one layer's (parallel axes: 2 EI + 2 EA (t/2)^2), shear 2 SB.
    A tip load on either layer; the arm holds u_b = u_a + theta_a x r at every pair."""
    s, mesh, n = offset_layers
    clamp = Support(line(s, 0.0), (0, 1, 2), rotations=(0, 1, 2))
    P, tipn = 10.0, line(s, L)
    sol = ShellModel(mesh, MAT, [clamp], ties=[Tie(_pairs(s, n), (0, 0, 1), model="welded")]).solve(
        _tip(s, n, (0, 0, -P), layer))
    w_ref = P * L**3 / (3 * 8 * EI) + P * L / (2 * SB)
    assert np.allclose(-sol.u[tipn, 2], w_ref, rtol=DISC)
    assert np.allclose(-sol.u[tipn + n, 2], w_ref, rtol=DISC)
    arm = np.cross(sol.rotations[:n], mesh.nodes[n:] - mesh.nodes[:n])
    assert np.abs(sol.u[n:] - sol.u[:n] - arm).max() < ROUND * np.abs(sol.u).max()
    # each layer's mid-surface is t/2 off the section's: u_x(L) = -+ (t/2) int kappa = P L^2 / (2 8 EI)
    u_x = T_ / 2 * P * L**2 / (2 * 8 * EI)
    assert np.allclose(sol.u[tipn, 0], -u_x, rtol=DISC) and np.allclose(sol.u[tipn + n, 0], u_x, rtol=DISC)


def test_a_sliding_pairs_nodes_may_hold_their_rotations(layers):
    """A sliding tie rewrites its dependent node's opening only, so both nodes of a pair may hold rotations
    (the pipe's mirror stations hold both layers of a sliding overlap); a welded pair's may not. The strip
    bends about y alone (nu = 0), so holding the rotations about x and z changes nothing (to round-off)."""
    s, mesh, n = layers
    pairs = _pairs(s, n, root=False)
    turn = Support(pairs.ravel(), (), rotations=(0, 2))
    f = _tip(s, n, (0, 0, -10.0), 1)
    u = [ShellModel(mesh, MAT, _two_clamped(s, n) + extra, ties=[Tie(pairs, (0, 0, 1), unilateral=False)]).solve(f).u
         for extra in ([], [turn])]
    assert np.abs(u[1] - u[0]).max() < ROUND * np.abs(u[0]).max()
    with pytest.raises(ValueError, match="both nodes carry supports"):
        ShellModel(mesh, MAT, _two_clamped(s, n) + [turn], ties=[Tie(pairs, (0, 0, 1), model="welded")])


def test_tie_input_errors(layers):
    s, mesh, n = layers
    with pytest.raises(ValueError, match="model"):
        Tie([[0, 1]], (0, 0, 1), model="glued")
    with pytest.raises(ValueError, match="both nodes carry supports"):
        ShellModel(mesh, MAT, _two_clamped(s, n), ties=[Tie(_pairs(s, n), (0, 0, 1))])


# ----------------------------------------------------------------------------- forming
R, ARC = 0.125, 2 * np.pi / 3
FORM = ShellMaterial.isotropic(1e7, 0.0, 0.004, mass_per_area=1.0)


def cylinder(angle, n, periodic=False, flip=False):
    """Cylinder (axis y, radius R) over ``angle`` from the top (0, ., R), width B_;
    ``flip``: cells ordered for the inward normal."""
    def f(a, b):
        phi = a * angle
        return np.stack([R * np.sin(phi), b * B_, R * np.cos(phi)], 1)
    m = q9_grid(f, n, 2, periodic)
    if flip:  # mirror cells (all, or every other one): corners v0 v3 v2 v1, mids m30 m23 m12 m01
        c = m.blocks[0].cells.copy()
        which = slice(None) if flip is True else slice(None, None, 2)
        c[which] = c[which][:, [0, 3, 2, 1, 7, 6, 5, 4, 8]]
        m = ShellMesh(m.nodes, [CellBlock("quad9", c)])
    return m


def unrolled_end(S):
    """Free-end displacement of a circular arc x = R (sin p, ., cos p), clamped at p = 0, of
    length S whose curvature 1/R changes by -1/R (linear, inextensible): the tangent turns
    by beta(s) = -s / R about a = +y, u(S) = int beta a x t ds = -(1/R) a x (S x(S) - int x ds)."""
    p = S / R
    return -R * np.array([p * np.cos(p) - np.sin(p), 0.0, 1.0 - np.cos(p) - p * np.sin(p)])


@pytest.mark.parametrize("flip", [False, True, "mixed"])
def test_forming_curvature_unrolls_an_open_arc(flip):
    """48 cells over 120 deg: measured 2.3e-4 of the end displacement (3.7e-3 with 24 cells,
    5.6e-2 with 12: h^4). Curved P2 cells lock in membrane: with t = 0.5 mm instead of
    4 mm the same meshes are 64x further off (1.5e-2 with 48 cells)."""
    m = cylinder(ARC, 48, flip=flip)
    k0 = cylinder_forming_curvature(m, (0, 0, 0), (0, 1, 0), R)
    assert np.allclose(np.abs(k0[:, 1]), 1 / R) and np.allclose(k0[:, [0, 2]], 0.0)
    inward = np.zeros(len(k0), bool) if not flip else (np.arange(len(k0)) % 2 == 0) if flip == "mixed" else True
    assert np.all(np.sign(k0[:, 1]) == np.where(inward, -1, 1))  # + where the normal points outward
    root = np.flatnonzero(np.abs(m.nodes[:, 0]) < 1e-12)
    model = ShellModel(m, FORM, [Support(root, (0, 1, 2), rotations=(0, 1, 2))], axis=(0, 1, 0),
                       initial_curvature=k0)
    sol = model.solve()
    end = np.flatnonzero(np.isclose(np.arctan2(m.nodes[:, 0], m.nodes[:, 2]), ARC))
    ref = unrolled_end(R * ARC)
    err = np.abs(sol.u[end] - ref).max() / np.linalg.norm(ref)
    assert err < DISC
    st = model.strains(sol)  # kappa = -k0 everywhere (the moment D (kappa + k0) vanishes)
    if flip != "mixed":  # (strains are in DOLFINx's cell frames)
        assert np.abs(st.strains[..., 4] + np.sign(k0[0, 1]) / R).max() < DISC / R


@pytest.mark.parametrize("flip", [False, True])
def test_forming_strain_is_the_membrane_part_of_an_unsymmetric_forming(flip):
    """An unsymmetric two-layer section (E 1e8 | 1e7 Pa, nu 0.3, 2 + 2 mm) on the open arc: free, it sheds
    its whole prestress (N = M = 0), so its strain is -(e0, k0): the curvature alone (e0 = 0, the belt bent
    about its mid-surface) unrolls it as the symmetric arc; with e0 = -A^-1 B k0 (formed without membrane
    force, the pipe's) its mid-surface also stretches back by -e0_22 to the flat length, u(S) + (-e0_22)
    (x(S) - x(0)), 5.8e-3 of the end displacement. Measured 4.7e-4 .. 4.8e-4 off (48 cells; the symmetric
    arc's 2.3e-4); the membrane force it keeps is the discretisation's, < 1e-3 of B k0."""
    from adapters.interfaces import ShellSection
    from coupler.case.belt_section import laminate, plane_stress_Q

    A, B, D = laminate([(-0.002, 0.0, plane_stress_Q(1e8, 1e8, 1e8 / 2.6, 0.3)),
                        (0.0, 0.002, plane_stress_Q(1e7, 1e7, 1e7 / 2.6, 0.3))])
    sec = ShellSection(A, B, D, KAPPA_SHEAR * 1e7 / 2.6 * 0.004 * np.eye(2), 0.004, 1.0)
    m = cylinder(ARC, 48, flip=flip)
    k0 = cylinder_forming_curvature(m, (0, 0, 0), (0, 1, 0), R)
    e0 = -np.linalg.solve(A, B @ k0.T).T
    root = np.flatnonzero(np.abs(m.nodes[:, 0]) < 1e-12)
    end = np.flatnonzero(np.isclose(np.arctan2(m.nodes[:, 0], m.nodes[:, 2]), ARC))
    chord = np.array([R * np.sin(ARC), 0.0, R * np.cos(ARC) - R])
    for strain in (None, e0):
        model = ShellModel(m, sec, [Support(root, (0, 1, 2), rotations=(0, 1, 2))], axis=(0, 1, 0),
                           initial_curvature=k0, initial_strain=strain)
        sol = model.solve()
        ref = unrolled_end(R * ARC) + (0.0 if strain is None else -e0[0, 1] * chord)
        err = np.abs(sol.u[end][:, [0, 2]] - ref[[0, 2]]).max() / np.linalg.norm(ref)
        print("initial strain" if strain is not None else "curvature alone", err)
        assert err < DISC
        if strain is not None:  # the stretch back is 5.8e-3 of the end displacement: seen, not within the error
            off = np.abs(sol.u[end][:, [0, 2]] - unrolled_end(R * ARC)[[0, 2]]).max() / np.linalg.norm(ref)
            assert off > 4 * DISC
        assert np.abs(model.membrane_forces(sol).N).max() < 1e-3 * np.abs(B @ k0[0]).max()
    with pytest.raises(ValueError, match="initial_curvature"):
        ShellModel(m, sec, [Support(root, (0, 1, 2), rotations=(0, 1, 2))], initial_strain=e0)


def test_forming_curvature_on_a_closed_ring_is_self_equilibrated():
    m = cylinder(2 * np.pi, 48, periodic=True)
    k0 = cylinder_forming_curvature(m, (0, 0, 0), (0, 1, 0), R)
    root = np.flatnonzero(np.abs(m.nodes[:, 0]) < 1e-12)
    root = root[m.nodes[root, 2] > 0]
    sol = ShellModel(m, FORM, [Support(root, (0, 1, 2), rotations=(0, 1, 2))], axis=(0, 1, 0),
                     initial_curvature=k0).solve()
    open_arc = np.linalg.norm(unrolled_end(R * ARC))
    assert np.abs(sol.u).max() < ROUND * open_arc
    assert np.abs(sol.reactions).max() < ROUND * 1e7 * 0.004**3 / 12 / R / R


def test_initial_curvature_shape_is_checked(two_spans):
    with pytest.raises(ValueError, match="initial_curvature"):
        ShellModel(two_spans, MAT, _three_supports(two_spans, False), initial_curvature=np.zeros((3, 3)))


# ----------------------------------------------------------------------------- periodic ties
def test_periodic_tie_is_the_endless_chain_of_spans():
    """A strip of one span L on one support line at x = 0, its end x = L tied to x = 0 ("periodic":
    equal translations and rotations, no arm), a point load P at x = a: every span of an endless
    chain carries the same load, so the support moment is M = P a b / (2 L) (slope continuity
    across the support) and the deflection under the load is w(a) = P a^2 b^2 / (12 EI L) + the
    shear term P a b / (L SB) — not the clamped span's P a^3 b^3 / (3 EI L^3) that mirror planes
    (zero slope at the support) give, 0.75 x this one here. Tolerance DISC (discretisation, 20 cells
    per span; measured -5.3e-4)."""
    m = strip(L, 20)
    a, P = L / 4, 100.0
    b = L - a
    ends = [line(m, 0.0), line(m, L)]
    key = [np.round(m.nodes[e, 1] * 1e6).astype(int) for e in ends]
    at0 = dict(zip(key[0], ends[0]))
    tie = Tie(np.array([(at0[k], n) for k, n in zip(key[1], ends[1])]), (1.0, 0.0, 0.0), model="periodic")
    sup = [Support(ends[0], (2,))] + _in_plane(m, 0.0)
    model = ShellModel(m, MAT, sup, ties=[tie])
    sol = model.solve(line_force(m, a, (0, 0, -P)))
    w = -sol.u[line(m, a), 2].mean()
    assert w == pytest.approx(P * a**2 * b**2 / (12 * EI * L) + P * a * b / (L * SB), rel=DISC)
    # one point: both ends move and turn alike, and the support line takes the whole load
    assert np.abs(sol.u[tie.pairs[:, 1]] - sol.u[tie.pairs[:, 0]]).max() < ROUND * w
    assert sol.reactions[ends[0], 2].sum() == pytest.approx(P, rel=ROUND)
