"""Mesh convergence of the geometrically nonlinear belt on a troughed belt at large sag, the FE belt
alone: benchmarks/nonlinear_trough_mesh.py's belt (the quick case's 30 deg trough, B 0.8 m, on EP800/4
at 1.8 m pitch, two periodic spans, the seed's bulk spread evenly over the developed belt and the
belt's weight; its trough_case and solve_trough) on element sizes 0.36, 0.18 and 0.09 m (the 0.1 m
idler layers at 0.025 m on all three), and its small-load limit, the linearised shell.

Cut to 25 s on one core: one tension, 3 kN, with the load scaled to 0.45, 0.8 and 1 x the bed
(sag 1.8, 3.6 and 4.6 % of the pitch) on one model per mesh, where the benchmark builds one per
tension (8, 4, 3 kN: 2.2, 3.7, 4.6 %) and adds 0.045 m. The troughed belt under a bed stops short of
8 % sag: below 3 kN the Newton iteration finds no equilibrium on the 0.09 m mesh (2.5 kN: 5.2 % on
0.18 m; the roll gap's junction, compressed along the belt, wrinkles: docs/stability.md map 6); the
flat belt's catenary to 10 % is tests/test_shell_nonlinear.py's. Two spans, not one: one periodic
span fixes the span's length, which two spans with free end stations do not (30.6 against 39.8 mm
at 8 kN), so one span is another belt.
"""
import sys

import pytest

from conftest import ROOT

sys.path.insert(0, str(ROOT / "benchmarks"))
import nonlinear_trough_mesh as trough  # noqa: E402

TENSION = 3e3  # N
SIZES = (0.36, 0.18, 0.09)  # m, each half the last
SCALES = (0.45, 0.8, 1.0)  # x the bed's load: 1.8, 3.6, 4.6 % sag
SMALL = (1e-3, 1e-2)  # x the bed's load: the small-load limit, solved first on the 0.18 m mesh


@pytest.fixture(scope="module")
def study():
    """{element size: {'large': [answer per scale], 'small': [...]}} of solve_trough."""
    out = {}
    for h in SIZES:
        small = SMALL if h == 0.18 else ()
        got = trough.solve_trough(trough.trough_case(TENSION, h), small + SCALES, linear=bool(small))
        out[h] = {"small": got[:len(small)], "large": got[len(small):]}
    return out


def _series(study, key):
    """Per load scale, the answer on the three meshes, coarse to fine."""
    get = (lambda r: r["sag"]) if key == "sag" else (lambda r: r["loads"][key])
    return [[get(study[h]["large"][k]) for h in SIZES] for k in range(len(SCALES))]


def test_the_loads_reach_large_sag(study):
    ratios = [r["sag_ratio"] for r in study[0.09]["large"]]
    assert 0.015 < ratios[0] < 0.022 and 0.033 < ratios[1] < 0.04 and 0.044 < ratios[2] < 0.05, ratios


def test_the_wing_roll_load_converges_at_second_order(study):
    """Outer wing roll Fr1a: quad9 is biquadratic, and a reaction (an integral of the stresses over a
    smooth span) converges at least as h^2, so each halving shrinks the change at least 4-fold (observed
    7-33 fold, p = 2.9-5); at h^2 the finest mesh's error is a third of its last change, held below
    0.1 % of the load (observed 0.01-0.05 %)."""
    for scale, f in zip(SCALES, _series(study, "Fr1a")):
        d1, d2 = f[1] - f[0], f[2] - f[1]
        assert abs(d2) < abs(d1) / 4, (scale, f)
        assert abs(d2) / 3 < 1e-3 * abs(f[2]), (scale, f)


def test_the_centre_roll_load_converges_at_first_order(study):
    """Centre roll Fr2a: its line support ends at both roll gaps, where the reaction density is singular
    (the one-cell peak of docs/stability.md map 6) and the belt folds at the junction: a reaction there
    converges at first order at best, so each halving at least halves the change (observed 4-9 fold,
    after the 0.36 m mesh's one element across the 0.315 m roll). At h^1 the finest mesh's error is its
    last change: 1.6-2.6 %, held below 3 % - the 0.09 m mesh knows the centre roll less well than auto's
    2 % target error, and auto meshes this belt at B / 16 = 0.05 m (the benchmark's 0.045 m moved it
    0.1-1.5 % from 0.09 m, inside this first-order estimate)."""
    for scale, f in zip(SCALES, _series(study, "Fr2a")):
        d1, d2 = f[1] - f[0], f[2] - f[1]
        assert abs(d2) < abs(d1) / 2, (scale, f)
        assert abs(d2) < 0.03 * abs(f[2]), (scale, f)


def test_the_sag_is_converged_to_the_junction_s_resolution(study):
    """Mid-span sag: its changes are not monotone (0.36 -> 0.18 -> 0.09 m: +0.43 / -0.15 % at 1.8 % sag,
    -0.09 / -0.15 % at 3.6 %, -0.20 / -0.14 % at 4.6 %; the benchmark's 0.045 m +0.2-0.6 % from 0.09 m),
    so there is no rate to extrapolate: the meshes differ most at the roll gap's fold (the centre roll's
    load moves 2-13 % between them), which shifts the centre strip's share of the load either way.
    Every change stays below a quarter of auto's 2 % target error, 0.5 %."""
    for scale, s in zip(SCALES, _series(study, "sag")):
        assert max(abs(s[1] - s[0]), abs(s[2] - s[1])) < 0.005 * s[2], (scale, s)


def test_the_nonlinear_belt_is_the_linear_one_at_small_load(study):
    """The Green-Lagrange terms are of second order in the displacement, so at lam x the bed's load the
    nonlinear answer differs from the linearised shell's by C lam relatively, first order: ten times the
    load gives 5-20 x the difference (observed 9.5-10.1), and at lam = 1e-3 it is below 1e-3 (C < 1: the
    correction extrapolated to the whole load stays below 100 %; observed C = 0.06-0.62, the wing roll's
    the largest), for the sag and both roll loads."""
    lo, hi = study[0.18]["small"]

    def rel(r):
        lin = r["linear"]
        return [abs(r["sag"] / lin["sag"] - 1)] + [abs(r["loads"][k] / lin["loads"][k] - 1) for k in ("Fr1a", "Fr2a")]

    for a, b in zip(rel(lo), rel(hi)):
        assert a < 1e-3 and 5 < b / a < 20, (a, b)
