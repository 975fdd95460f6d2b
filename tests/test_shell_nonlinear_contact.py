"""Unilateral supports, unilateral ties, Coulomb friction supports and the forming prestress of the
geometrically nonlinear shell (adapters/shell_nonlinear.py): the active set around its Newton, against the
linear model's exact condensed active set (adapters/contact_supports.py) where the belt moves little, and
against the exact string on a support with a gap where it sags a tenth of its span; the friction supports'
stick/slip fixed point against the linear model's and its own limits.

Tolerance origins:
* ROUND = 1e-8: what is identical in the discrete systems up to the Newton's and the LU's round-off: an
  untensioned strip free to slide along its axis carries no membrane force, so its nonlinear terms vanish
  to round-off (observed 5e-11 of the deflection, at 1 N as at 0.1 N).
* The string on a gap support: the strip's bending stiffens the kink at the support over the length
  l_b = sqrt(EI / T) on each side, so the support takes the string's force times (1 + l_b / l) at first
  order (the tensioned beam's boundary layer; l the half-span); observed within 6e-5 of that with
  l_b / l = 2.3e-3, and 1.7e-4 with a strip 2.5 times thicker (l_b / l = 9.1e-3): the next order,
  (l_b / l)^2 and the tension's rise along the arc, is below 1e-3. The linear model is 2.5 % off there.
* The pipe's slice: the nonlinear and linear answers differ at first order in the rotations
  (observed 0.3 x the largest rotation in the roll forces), so halving the forming and the weight halves
  the difference (0.50-0.51 observed). The same holds for the friction forces of a troughed belt on
  friction rolls (0.47-0.53 per halving).
* The friction fixed point stops when the forces change by less than 1e-8 of the largest: its limits (mu = 0,
  the radial support; a mu no node reaches, the fixed one) hold to 1e-9, the Coulomb law at the slipping
  nodes to 1e-9 of the largest limit (observed 4e-12).
"""
import math

import numpy as np
import pytest

from conftest import need

need("dolfinx")
from adapters.contact_supports import MechanismError  # noqa: E402
from adapters.dolfinx_shell import ShellMaterial, ShellModel, Support, Tie  # noqa: E402
from adapters.shell_nonlinear import NonlinearShellModel  # noqa: E402
from meshes.plate_geometry import plate_mesh  # noqa: E402
from scipy.optimize import brentq  # noqa: E402
from test_pipe_ring_shell import shell_forces  # noqa: E402
from test_shell_contact import (EI, MAT, SB, L, _pairs, _three_supports, _tip, _two_clamped, line,  # noqa: E402
                                line_force, strip)

ROUND = 1e-8


@pytest.fixture(scope="module")
def two_spans():
    return strip(2 * L, 40)


def _same(nl, lin, strip_mesh, layers=1):
    """The same contact set, deflection and reactions; along the strip the nonlinear one's second-order
    pull-in, zero in the linear model: no more than a bent strip's whole chord shortening,
    int w'^2 / 2 dx of the linear deflection (along an edge's nodes; the larger of the ``layers``)."""
    if lin.contact is not None:
        assert np.array_equal(nl.contact.in_contact, lin.contact.in_contact)
    w = np.abs(lin.u[:, 2]).max()
    assert np.abs(nl.u[:, 1:] - lin.u[:, 1:]).max() < ROUND * w
    edge = np.flatnonzero(np.abs(strip_mesh.nodes[:, 1]) < 1e-12)
    edge = edge[np.argsort(strip_mesh.nodes[edge, 0])]
    dx = np.diff(strip_mesh.nodes[edge, 0])
    shortening = max(0.5 * np.sum(np.diff(lin.u[edge + k * len(strip_mesh.nodes), 2]) ** 2 / dx) for k in range(layers))
    # a cantilever's tip moves by all of it: 1 % for the node-to-node differences (1.3e-4 observed)
    assert np.abs(nl.u[:, 0] - lin.u[:, 0]).max() <= 1.01 * shortening
    assert np.abs(nl.reactions[:, 2] - lin.reactions[:, 2]).max() < ROUND * np.abs(lin.reactions).max()


def test_an_end_that_lifts_is_the_linear_answer(two_spans):
    m, P = two_spans, 1.0  # deflection 1.2e-3 of the span
    load = line_force(m, 1.5 * L, (0, 0, -P))
    nl = NonlinearShellModel(m, MAT, _three_supports(m, True)).solve(load)
    lin = ShellModel(m, MAT, _three_supports(m, True)).solve(load)
    _same(nl, lin, m)
    c = nl.contact
    assert not c.in_contact[np.isin(c.nodes, line(m, 0.0))].any()  # the unloaded end lifts
    assert np.all(c.force >= 0.0) and np.all(c.force[~c.in_contact] == 0.0) and np.all(c.gap[c.in_contact] == 0.0)
    assert nl.reactions[:, 2].sum() == pytest.approx(P, rel=ROUND)


@pytest.mark.parametrize("ratio", [1.5, 0.5])
def test_a_support_with_a_gap_is_the_linear_answer(two_spans, ratio):
    m, P = two_spans, 1.0
    w0 = P * (2 * L) ** 3 / (48 * EI) + P * 2 * L / (4 * SB)
    sup = _three_supports(m, True, gap=(0.0, ratio * w0, 0.0))
    load = line_force(m, L, (0, 0, -P))
    _same(NonlinearShellModel(m, MAT, sup).solve(load), ShellModel(m, MAT, sup).solve(load), m)


def test_lift_off_to_a_mechanism_is_an_error(two_spans):
    m = two_spans
    with pytest.raises(MechanismError, match="mechanism"):
        NonlinearShellModel(m, MAT, _three_supports(m, True)).solve(line_force(m, 1.5 * L, (0, 0, 1.0)))


def test_a_unilateral_tie_opens_and_closes_as_the_linear():
    from test_shell_contact import CellBlock, ShellMesh
    s = strip(L, 20)
    n = len(s.nodes)
    mesh = ShellMesh(np.vstack([s.nodes, s.nodes]), [CellBlock("quad9", np.vstack([s.blocks[0].cells,
                                                                                      s.blocks[0].cells + n]))])
    args = (mesh, MAT, _two_clamped(s, n))
    ties = [Tie(_pairs(s, n, root=False), (0, 0, 1))]
    nl, lin = NonlinearShellModel(*args, ties=ties), ShellModel(*args, ties=ties)
    for P in (0.01, -0.01):  # up: b leaves a, the ties open; down: b presses a, shared as one strip
        a, b = nl.solve(_tip(s, n, (0, 0, P), 1)), lin.solve(_tip(s, n, (0, 0, P), 1))
        # the pairs that press are closed in both; the inner ones press with 0 at opening 0 (both strips bend
        # alike), closed or open by round-off (the linear model calls them closed)
        pressing = b.ties.normal_force > 1e-6 * abs(P)
        assert pressing.any() == (P < 0) and a.ties.in_contact[pressing].all()
        assert np.abs(a.ties.opening[~a.ties.in_contact] - b.ties.opening[~a.ties.in_contact]).max() \
            < ROUND * np.abs(b.u).max()
        _same(a, b, s, layers=2)
        assert np.abs(a.ties.normal_force - b.ties.normal_force).max() < ROUND * abs(P)
    assert np.all(a.ties.normal_force >= 0.0) and a.ties.normal_force.sum() == pytest.approx(0.005, rel=1e-3)


# the string: the flexible strip of tests/test_shell_nonlinear.py, thinner (0.2 mm), on a middle support
STRIP_L, STRIP_B, STRIP_T, STRIP_E, TENSION = 1.0, 0.1, 0.2e-3, 2e11, 1e4


def string_drop(q, Rc, l=STRIP_L / 2):
    """The exact extensible string's drop from its pinned end to the middle, under q per reference length
    and a middle support force Rc, horizontal tension T everywhere (the loads and the support's force are
    vertical, the end tension dead): V(s0) = q s0 - Rc / 2 from the middle, dz/ds0 = lambda V / N."""
    EA = STRIP_E * STRIP_T * STRIP_B
    xg, wg = np.polynomial.legendre.leggauss(64)
    s = (xg + 1) * l / 2
    V = q * s - Rc / 2
    N = np.sqrt(TENSION ** 2 + V ** 2)
    lam = np.ones_like(N)
    for _ in range(50):  # the model's stretch: N = lambda (T + EA (lambda^2 - 1) / 2)
        lam -= (lam * (TENSION + EA * (lam ** 2 - 1) / 2) - N) / (TENSION + EA * (3 * lam ** 2 - 1) / 2)
    return float(np.sum(wg * l / 2 * lam * V / N))


@pytest.mark.parametrize("gap_share", [0.5, 1.2])
def test_a_string_sagging_a_tenth_of_its_span_onto_a_support_with_a_gap(gap_share):
    """Sag ratio 10 %: the free string's middle drops free = string_drop(q, 0); the support sits
    gap_share x free below it: touched (0.5) or not (1.2)."""
    mat = ShellMaterial.isotropic(STRIP_E, 0.0, STRIP_T, mass_per_area=1.0)
    m = plate_mesh(STRIP_L, STRIP_B, 0.05, "quad9")
    x = m.nodes[:, 0]
    left, right, mid = (np.flatnonzero(np.abs(x - a) < 1e-9) for a in (0.0, STRIP_L, STRIP_L / 2))
    q = 8 * TENSION * 0.10 / STRIP_L
    free = string_drop(q, 0.0)
    g0 = gap_share * free
    sup = [Support(left, (0, 1, 2)), Support(right, (1, 2)),
           Support(mid, direction=np.tile([0.0, 0.0, 1.0], (len(mid), 1)), unilateral=True, gap=np.full(len(mid), g0))]
    load = np.zeros((len(x), 3))
    ends = np.isin(np.arange(len(x)), np.concatenate([left, right]))
    model = NonlinearShellModel(m, mat, sup, tension=TENSION)
    F = model.self_weight_vector()[model.node_dofs[:, :3]]
    load = F / -F[:, 2].sum() * q * STRIP_L  # q per reference length, consistent over the cells
    sol = model.solve(load)
    c = sol.contact
    Rc = sol.reactions[mid, 2].sum()
    assert sol.reactions[:, 2].sum() == pytest.approx(q * STRIP_L, rel=1e-9)  # dead loads: global balance
    assert np.all(c.force >= 0.0) and np.all(c.gap >= 0.0) and np.all(c.force * c.gap == 0.0)  # Signorini
    if gap_share > 1:
        assert not c.in_contact.any() and Rc == 0.0
        assert -sol.u[mid, 2].mean() == pytest.approx(free, rel=1e-3)  # bending: 8 EI / (T L^2) = 1e-5
        return
    assert c.in_contact.all() and np.allclose(-sol.u[mid, 2], g0, rtol=ROUND)
    exact = brentq(lambda R: string_drop(q, R) - g0, 0.0, q * STRIP_L)
    l_b = math.sqrt(mat.section().D[0, 0] * STRIP_B / TENSION)
    assert Rc == pytest.approx(exact * (1 + l_b / (STRIP_L / 2)), rel=1e-3)
    lin = ShellModel(m, mat, sup, tension=TENSION).solve(load)
    assert lin.reactions[mid, 2].sum() / exact - 1 > 0.02  # the linear model: 2.5 % over
    assert not ends[mid].any()


def test_samples_and_warm_starts_are_the_cold_answers(two_spans):
    """The error bars' samples (solve_many) and a solve started from the last one's state and set
    are each the answer a fresh model gives that load: contact sets per load, not the mean's."""
    m = two_spans
    loads = [line_force(m, x, (0, 0, -1.0)) + line_force(m, 1.5 * L, (0, 0, -0.2)) for x in (0.3, 1.7)]
    model = NonlinearShellModel(m, MAT, _three_supports(m, True))
    mean = model.solve(np.mean(loads, axis=0))
    got = model.solve_many(loads)
    assert np.abs(model.last_x - mean.dofs).max() < ROUND * np.abs(mean.dofs).max()  # the last state stays the mean's
    for g, f in zip(got, loads):
        ref = NonlinearShellModel(m, MAT, _three_supports(m, True)).solve(f)
        assert np.array_equal(g.contact.in_contact, ref.contact.in_contact)
        assert np.abs(g.u - ref.u).max() < ROUND * np.abs(ref.u).max()  # both nonlinear: all of u
    sets = [g.contact.in_contact for g in got]
    assert not np.array_equal(sets[0], sets[1])  # one lifts the far end, the other the near one


@pytest.mark.parametrize("layered,overlap,load", [(True, "welded", "both"), (False, "welded", "both"),
                                                  (True, "none", "weight")])
def test_the_pipe_slice_reduces_to_the_linear_one_at_small_load(layered, overlap, load):
    """The formed pipe's slice on its six unilateral rolls (tests/test_pipe_ring_shell.py), with the forming
    prestress and the welded overlap's ties: the same rolls touch, and the roll forces differ from the
    linear model's by a first-order share of the rotations, which halves with the load."""
    diffs = []
    for scale in (1.0, 0.5):
        args = (48, overlap, load != "weight", True)
        lin = shell_forces(*args, layered=layered, scale=scale)
        nl = shell_forces(*args, layered=layered, scale=scale, model_class=NonlinearShellModel)
        assert np.array_equal(nl[0] > 1e-6 * lin[0].max(), lin[0] > 1e-6 * lin[0].max())
        diffs.append(np.abs(nl[0] - lin[0]).max() / lin[0].max())
        rot = np.abs(lin[2].rotations).max()
        assert diffs[-1] < 0.5 * rot  # observed 0.04 .. 0.31 x the largest rotation (0.003 .. 0.043 rad)
    assert 0.4 < diffs[1] / diffs[0] < 0.6, diffs


# ----------------------------------------------------------------------------- friction rolls
@pytest.fixture(scope="module")
def friction_belt():
    """The troughed belt of tests/test_shell_roll_friction.py on its rolls: radial, fixed or friction."""
    from meshes.belt_geometry import belt_mesh
    from test_shell_roll_friction import MAT as BELT, _supports

    bm = belt_mesh(0.8, 1.0, 2, 30.0, 0.315, gap=0.01, h=0.1, layer=0.1, h_layer=0.05, cell_type="quad9")

    def solve(cls, mode, mu=0.0, scale=1.0):
        model = cls(bm.mesh, BELT, _supports(bm, mode, mu), tension=10e3)
        y = bm.mesh.nodes[:, 1]
        F = scale * model.area_load((0.0, 0.0, -3000.0)) * (1 + 2 * np.cos(np.pi * y / bm.width))[:, None]
        return model, model.solve(F)
    return solve


def test_friction_rolls_keep_coulomb_and_reduce_to_the_linear_ones(friction_belt):
    diffs = []
    for scale in (1.0, 0.5):
        model, nl = friction_belt(NonlinearShellModel, "friction", 0.35, scale)
        lin = friction_belt(ShellModel, "friction", 0.35, scale)[1]
        f = nl.friction
        assert np.array_equal(f.state, lin.friction.state) and (f.state != 0).any()
        diffs.append(np.abs(f.force - lin.friction.force).max() / np.abs(lin.friction.force).max())
        slip, stick = f.state != 0, f.state == 0
        assert np.abs(np.abs(f.force[slip]) - 0.35 * np.maximum(f.normal[slip], 0)).max() < 1e-9 * f.limit.max()
        assert np.all(f.force[slip] * f.slip[slip] <= 0.0)  # against the slip
        assert np.all(np.abs(f.force[stick]) <= f.limit[stick] * (1 + 1e-9))
        u_axis = np.einsum("ij,ij->i", nl.u[f.nodes], model._friction[1])
        assert np.abs(u_axis[stick]).max() < 1e-9 * np.abs(nl.u).max()  # a sticking node does not move along
        assert 1 <= nl.timings["friction_passes"] <= 10
    assert diffs[0] < 0.05 and 0.4 < diffs[1] / diffs[0] < 0.6, diffs  # first order in the load (3.1 % at 1)


@pytest.mark.parametrize("mu,limit", [(0.0, "radial"), (1e6, "fixed")])
def test_friction_rolls_at_their_limits_are_the_radial_and_fixed_ones(friction_belt, mu, limit):
    got, ref = friction_belt(NonlinearShellModel, "friction", mu)[1], friction_belt(NonlinearShellModel, limit)[1]
    assert np.abs(got.u - ref.u).max() < 1e-9 * np.abs(ref.u).max()
    assert np.abs(got.reactions - ref.reactions).max() < 1e-9 * np.abs(ref.reactions).max()
