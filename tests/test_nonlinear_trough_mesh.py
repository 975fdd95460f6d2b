"""Mesh convergence of the geometrically nonlinear belt on a troughed belt at 2, 4 and 8 % sag, the FE
belt alone: benchmarks/nonlinear_trough_mesh.py's belt (the quick case's trough, B 0.8 m, on EP800/4 at
1.8 m pitch, two periodic spans, the seed's bulk spread evenly over the developed belt and the belt's
weight; its trough_case and solve_trough) on element sizes 0.36, 0.18 and 0.09 m (the 0.1 m idler
layers at 0.025 m on all three), and its small-load limit, the linearised shell.

Two changes from the benchmark. The trough is 20 deg, not 30: at 30 deg the belt under the bed finds
no equilibrium past about 5 % sag (2.5 kN: 5.2 % on 0.18 m, the Newton iteration fails on 0.09 m; the
roll gap's junction, compressed along the belt, wrinkles, and that compression falls with the
troughing angle: docs/stability.md map 6), while at 20 deg 8 % has one on every mesh. And to stay near
half a minute on one core, one tension, 1.5 kN, with the load scaled to 0.24, 0.45 and 0.85 x the bed
(sag 1.94, 3.98, 8.02 % of the pitch) on one model per mesh, where the benchmark builds one per tension
and adds 0.045 m. Two spans, not one: one periodic span fixes the span's length, which two spans with
free end stations do not (30.6 against 39.8 mm at 8 kN, 30 deg), so one span is another belt. The flat
belt's catenary to 10 % is tests/test_shell_nonlinear.py's.
"""
import sys

import pytest

from conftest import ROOT

sys.path.insert(0, str(ROOT / "benchmarks"))
import nonlinear_trough_mesh as trough  # noqa: E402

TENSION = 1.5e3  # N
ANGLE = 20.0  # deg
SIZES = (0.36, 0.18, 0.09)  # m, each half the last
SCALES = (0.24, 0.45, 0.85)  # x the bed's load: 2, 4, 8 % sag
SMALL = (1e-3, 1e-2)  # x the bed's load: the small-load limit, solved first on the 0.36 m mesh


@pytest.fixture(scope="module")
def study():
    """{element size: {'large': [answer per scale], 'small': [...]}} of solve_trough."""
    out = {}
    for h in SIZES:
        small = SMALL if h == SIZES[0] else ()
        got = trough.solve_trough(trough.trough_case(TENSION, h, troughing_angle_deg=ANGLE), small + SCALES,
                                  linear=bool(small))
        out[h] = {"small": got[:len(small)], "large": got[len(small):]}
    return out


def _series(study, key):
    """Per load scale, the answer on the three meshes, coarse to fine."""
    get = (lambda r: r["sag"]) if key == "sag" else (lambda r: r["loads"][key])
    return [[get(study[h]["large"][k]) for h in SIZES] for k in range(len(SCALES))]


def test_the_loads_reach_large_sag(study):
    ratios = [r["sag_ratio"] for r in study[0.09]["large"]]
    assert 0.018 < ratios[0] < 0.022 and 0.037 < ratios[1] < 0.043 and 0.075 < ratios[2] < 0.085, ratios


def test_the_wing_roll_load_converges_at_second_order(study):
    """Outer wing roll Fr1a: quad9 is biquadratic, and a reaction (an integral of the stresses over a
    smooth span) converges at least as h^2, so each halving shrinks the change at least 4-fold (observed
    20-135 fold); at h^2 the finest mesh's error is a third of its last change, held below 0.1 % of the
    load (observed 0.004-0.02 %)."""
    for scale, f in zip(SCALES, _series(study, "Fr1a")):
        d1, d2 = f[1] - f[0], f[2] - f[1]
        assert abs(d2) < abs(d1) / 4, (scale, f)
        assert abs(d2) / 3 < 1e-3 * abs(f[2]), (scale, f)


def test_the_centre_roll_load_converges_at_first_order(study):
    """Centre roll Fr2a: its line support ends at both roll gaps, where the reaction density is singular
    (the one-cell peak of docs/stability.md map 6) and the belt folds at the junction: a reaction there
    converges at first order at best, so each halving at least halves the change (observed 4.1-8 fold,
    after the 0.36 m mesh's one element across the 0.315 m roll). At h^1 the finest mesh's error is its
    last change: 2.1-2.6 %, guarded below 3 % (a measured level, not a target: the 0.09 m mesh knows the
    centre roll less well than auto's 2 % target error, and auto meshes this belt at B / 16 = 0.05 m;
    at 30 deg the benchmark's 0.045 m moved it 0.1-1.5 % from 0.09 m, inside this estimate)."""
    for scale, f in zip(SCALES, _series(study, "Fr2a")):
        d1, d2 = f[1] - f[0], f[2] - f[1]
        assert abs(d2) < abs(d1) / 2, (scale, f)
        assert abs(d2) < 0.03 * abs(f[2]), (scale, f)


def test_the_sag_converges(study):
    """Mid-span sag: the 0.36 m mesh, one element across the centre roll, is outside the asymptotic range
    (0.36 -> 0.18 m: +0.88, +0.21, -0.75 % at 2, 4, 8 % sag); from 0.18 to 0.09 m the changes shrink
    (+0.25, +0.15, +0.04 %) though not at one rate (at 30 deg, 0.18 -> 0.09 -> 0.045 m they turned sign:
    -0.5 / +0.2 % at 2.2 % sag), so no rate is extrapolated: the last change must be below a quarter of
    auto's 2 % target error, 0.5 %, and below the first."""
    for scale, s in zip(SCALES, _series(study, "sag")):
        assert abs(s[2] - s[1]) < 0.005 * s[2] and abs(s[2] - s[1]) < abs(s[1] - s[0]), (scale, s)


def test_the_nonlinear_belt_is_the_linear_one_at_small_load(study):
    """The Green-Lagrange terms are of second order in the displacement, so at lam x the bed's load the
    nonlinear answer differs from the linearised shell's by C lam relatively: ten times the load gives
    5-20 x the difference (first order; observed 8.5-16), and at lam = 1e-3 (0.007 % sag) it is inside
    the 1 % error that fixes the linear shell's range (docs/stability.md map 5; observed 2e-5 to
    1.4e-3, the wing roll's the largest: the belt's stretch moves load to the wings), for the sag and
    both roll loads."""
    lo, hi = study[SIZES[0]]["small"]

    def rel(r):
        lin = r["linear"]
        return [abs(r["sag"] / lin["sag"] - 1)] + [abs(r["loads"][k] / lin["loads"][k] - 1) for k in ("Fr1a", "Fr2a")]

    for a, b in zip(rel(lo), rel(hi)):
        assert a < 1e-2 and 5 < b / a < 20, (a, b)
