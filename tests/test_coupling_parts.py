"""The coupler's own small parts, without engines: relaxation, convergence, jump
splitting, phase timers."""
import math

import numpy as np
import pytest

from coupler.coupling import convergence, jumps, relaxation
from coupler.run.timing import Timers


def test_aitken_solves_a_linear_fixed_point_faster_than_constant():
    # u = A u + b with spectral radius 0.9: constant relaxation 0.5 converges slowly,
    # Aitken adapts its factor; both must reach the fixed point.
    rng = np.random.default_rng(1)
    Q, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    A = Q @ np.diag(np.linspace(-0.9, 0.9, 6)) @ Q.T
    b = rng.normal(size=6)
    exact = np.linalg.solve(np.eye(6) - A, b)

    def iterations(acc):
        u = np.zeros(6)
        for k in range(1, 500):
            u, _ = acc.update(u, A @ u + b)
            if np.linalg.norm(u - exact) < 1e-8 * np.linalg.norm(exact):
                return k
        return 500

    n_const = iterations(relaxation.ConstantRelaxation(0.5))
    n_aitken = iterations(relaxation.AitkenRelaxation(0.5))
    assert n_aitken < n_const < 500


def test_aitken_factor_is_clipped():
    acc = relaxation.AitkenRelaxation(0.5)
    u = np.zeros(3)
    acc.update(u, np.array([1.0, 0, 0]))
    _, w = acc.update(u, np.array([1.0 + 1e-9, 0, 0]))  # nearly equal residuals: w would explode
    assert relaxation.W_MIN <= w <= relaxation.W_MAX and acc.clipped == 1


def test_jumps_are_split_below_the_limit():
    u0 = np.zeros((4, 3))
    u1 = np.array([[0, 0, -0.011], [0, 0, -0.002], [0, 0, 0], [0, 0, 0]])
    st = jumps.stages(u0, u1, radius=0.01, max_jump=0.2)
    assert len(st) == 6  # 11 mm in steps of at most 2 mm
    prev = u0
    for s in st:
        assert np.linalg.norm(s - prev, axis=1).max() <= 0.2 * 0.01 + 1e-15
        prev = s
    assert np.allclose(st[-1], u1)


def test_residuals_are_the_unrelaxed_answer_against_the_wall_and_the_load_field():
    u_fe = np.array([[0, 0, -1.0], [0, 0, -0.5]])
    u_wall = np.array([[0, 0, -0.97], [0, 0, -0.5]])
    # the load field moves from one node to the other while its sum stays the same
    f_old = np.array([[0, 0, -60.0], [0, 0, -40.0]])
    f_new = np.array([[0, 0, -50.0], [0, 0, -50.0]])
    r = convergence.residuals(u_fe, u_wall, f_new, f_old)
    assert r.displacement == pytest.approx(0.03)
    assert r.load == pytest.approx(np.sqrt(200.0) / np.sqrt(5000.0))  # 20 %, though the sum is unchanged
    assert r.passed(0.05, 0.25) == {"displacement": True, "load": True}
    assert r.passed(0.02, 0.25)["displacement"] is False and r.passed(0.05, 0.1)["load"] is False
    assert convergence.residuals(u_fe, u_wall, f_new, None).passed(1.0, 1.0)["load"] is False


def test_noise_raises_a_bound_only_above_the_tolerance():
    r = convergence.Residuals(0.03, 0.1, noise_displacement=0.02, noise_load=0.01)
    b = r.bounds(0.01, 0.05)
    assert b["displacement"] == pytest.approx(2 * 0.02) and b["displacement_by"] == "noise"
    assert b["load"] == 0.05 and b["load_by"] == "tolerance"


def test_half_window_noise_of_independent_halves():
    # two half-window means with iid noise of std s: full-window std s/sqrt(2); the change
    # between two full windows has expected size sqrt(2) * s/sqrt(2) * sqrt(n) = s sqrt(n)
    rng = np.random.default_rng(3)
    n, s = 20000, 0.5
    F = np.full((n, 3), 10.0)
    h = F + s * rng.standard_normal((2, n, 3))
    u = np.zeros((n, 3)); u[:, 2] = -1.0
    nf = convergence.half_window_noise(h, [u, u], F, u).load
    assert nf == pytest.approx(s * np.sqrt(3 * n) / np.linalg.norm(F), rel=0.02)  # 3n samples: ~0.5 % scatter


def test_nested_timers_are_exclusive(monkeypatch):
    """The accounting, on a clock the test moves (wall times on a shared machine are no test):
    a phase opened inside another pauses it, time in no phase is 'other', and the overhead is
    what is neither DEM nor FE."""
    from types import SimpleNamespace

    from coupler.run import timing

    now = [100.0]  # s, the fake clock's reading
    monkeypatch.setattr(timing, "time", SimpleNamespace(perf_counter=lambda: now[0]))
    t = Timers()
    now[0] += 1.0  # before any phase: other
    with t.phase("transfer"):
        now[0] += 2.0
        with t.phase("dem"):
            now[0] += 5.0
            with t.phase("io"):
                now[0] += 0.25
            now[0] += 3.0
        now[0] += 0.5  # transfer again, after the inner phase closed
    with t.phase("fe"):
        now[0] += 4.0
    with t.phase("dem"):  # a phase opened twice adds up
        now[0] += 1.0
    now[0] += 0.75
    r = t.report()
    assert r["transfer"] == 2.5 and r["dem"] == 9.0 and r["io"] == 0.25 and r["fe"] == 4.0
    assert r["total"] == 17.5 and r["other"] == 1.75
    assert r["overhead_fraction"] == round((17.5 - 9.0 - 4.0) / 17.5, 4)
    with pytest.raises(RuntimeError):  # a phase left by an exception is still closed and counted
        with t.phase("fe"):
            now[0] += 2.0
            raise RuntimeError
    assert t.report()["fe"] == 6.0 and t._stack == []


def test_half_window_noise_with_unequal_halves_and_a_noisy_wall():
    # halves of 3 and 2 samples: std(full) = |d| sqrt(6)/5, not |d|/2; a wall that took the last
    # answer whole (factor 1) is as noisy as the answer: the residual's noise is sqrt(2) larger
    F = np.ones((1, 3))
    u = np.array([[0.0, 0.0, -1.0]])
    d = np.array([[0.0, 0.0, 0.1]])
    n = convergence.half_window_noise([F, F], [u + d, u], F, u, half_samples=(3, 2), last_factor=0.0)
    assert n.displacement == pytest.approx(0.1 * np.sqrt(6) / 5)
    n1 = convergence.half_window_noise([F, F], [u + d, u], F, u, half_samples=(3, 2), last_factor=1.0)
    assert n1.displacement == pytest.approx(np.sqrt(2) * n.displacement)


def test_aitken_keeps_its_factor_when_the_residual_change_is_noise():
    acc = relaxation.AitkenRelaxation(0.5)
    u = np.zeros(3)
    acc.update(u, np.array([1.0, 0, 0]), noise=0.1)
    _, w = acc.update(u, np.array([1.05, 0, 0]), noise=0.1)  # change 0.05 < 2 sqrt(2) x 0.1
    assert w == 0.5 and acc.held == 1 and acc.clipped == 0


def test_moves_away_from_the_bed_take_larger_swaps():
    """Into the bed at most max_jump radii per swap; away from it (a sagging belt) up to the
    measured drop (coupler/preflight/swap_limits.py MAX_DROP = 0.5 r)."""
    from coupler.preflight import swap_limits

    r, n = 0.01, np.tile([0.0, 0.0, 1.0], (4, 1))  # a flat wall, the bed above it
    u0 = np.zeros((4, 3))
    down = u0 - [0.0, 0.0, 1.0 * r]
    assert len(jumps.stages(u0, down, r, 0.15, n)) == math.ceil(1.0 / swap_limits.MAX_DROP)  # 2
    assert len(jumps.stages(u0, -down, r, 0.15, n)) == math.ceil(1.0 / 0.15)  # 7: lifted into the bed
    assert len(jumps.stages(u0, down, r, 0.15)) == 7  # no normals: every move counts as into the bed
    # a sideways slide along the wall is a move too, capped like a drop
    side = u0 + [0.0, 1.2 * r, 0.0]
    assert len(jumps.stages(u0, side, r, 0.15, n)) == 3
    # the stages end on the target and are evenly spaced
    st = jumps.stages(u0, down, r, 0.15, n)
    assert np.allclose(st[-1], down) and np.allclose(st[0], down / 2)


def test_only_the_loops_solutions_are_guarded():
    """A scene's run-time edges judge each iteration's solution (observe), never the per-sample
    solves of a window's error bars (measure): one noisy sample must not stop a finished run."""
    from coupler.errors import StabilityError
    from coupler.scenes.common import ShellWallProblem

    judged = []

    def guard(sol):
        judged.append(sol)
        raise StabilityError("past the edge")

    mesh = type("Mesh", (), {"nodes": np.zeros((1, 3))})()
    p = ShellWallProblem({}, mesh, None, None, 0.0, observe=lambda sol: {"sag_mid_m": 0.01}, guard=guard)
    assert p.measure("sample") == {"sag_mid_m": 0.01} and judged == []
    with pytest.raises(StabilityError):
        p.observe("iteration")
    assert judged == ["iteration"]


def test_a_tracked_wall_noise_and_an_old_load_noise_add_in_quadrature():
    # answer noise 0.1 x sqrt(6)/5 (halves of 3 and 2 samples); a wall of 0.05 m adds in quadrature,
    # and a load compared with a noisier one (a start-up chunk) carries that one's noise, not a twin's
    F = np.ones((1, 3))
    u = np.array([[0.0, 0.0, -1.0]])
    d = np.array([[0.0, 0.0, 0.1]])
    a = 0.1 * np.sqrt(6) / 5
    n = convergence.half_window_noise([F, F + 0.3], [u + d, u], F, u, half_samples=(3, 2), wall=(0.05, 0.05),
                                      old_load_noise=0.4)
    assert n.answer_m == pytest.approx(a) and n.displacement == pytest.approx(np.hypot(a, 0.05))
    dF = np.sqrt(3 * 0.09) * np.sqrt(6) / 5
    assert n.load_N == pytest.approx(dF) and n.load == pytest.approx(np.hypot(dF, 0.4) / np.sqrt(3))
    # the rigid wall (0, 0) is the old last_factor = 0; an update of factor w keeps (1 - w) of the wall
    assert convergence.half_window_noise([F, F], [u + d, u], F, u, (3, 2), wall=(0.0, 0.0)).displacement == \
        pytest.approx(convergence.half_window_noise([F, F], [u + d, u], F, u, (3, 2), last_factor=0.0).displacement)
    assert convergence.relaxed_wall_noise((0.3, 0.4), 1.0, 0.1, 0.2) == pytest.approx((0.1, 0.2))
    assert convergence.relaxed_wall_noise((0.3, 0.4), 0.5, 0.1, 0.2) == pytest.approx(
        (np.hypot(0.15, 0.05), np.hypot(0.2, 0.1)))
