"""The coupler's own small parts, without engines: relaxation, convergence, jump
splitting, phase timers."""
import time

import numpy as np
import pytest

from coupler.coupling import convergence, jumps, relaxation
from coupler.timing import Timers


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


def test_convergence_change():
    ch = convergence.change(np.array([0, -1.0]), np.array([0, -0.99]), np.array([0, 0, -100.0]),
                            np.array([0, 0, -101.0]))
    assert ch.displacement == pytest.approx(0.01) and ch.load == pytest.approx(0.01)
    assert ch.converged(0.02, 0.02) and not ch.converged(0.005, 0.02)


def test_nested_timers_are_exclusive():
    t = Timers()
    with t.phase("transfer"):
        time.sleep(0.02)
        with t.phase("dem"):
            time.sleep(0.05)
    r = t.report()
    assert r["dem"] >= 0.05 and 0.02 <= r["transfer"] < 0.05
    assert r["other"] >= -1e-6
