"""The one coupling loop (coupler/coupling/fixed_point.py) driven by fake engines.

Unit tests of the coupler's own logic: a linear spring structure (u = F / k per node)
and a fake DEM whose load depends on the wall shape (F = F0 + c u_wall, plus seeded
noise). The fixed point is known in closed form: u* = F0 / (k - c). The real engines
are exercised by the integration tests (test_conveyor.py, test_beam_validation.py).
"""
from types import SimpleNamespace

import numpy as np
import pytest

from adapters.interfaces import FacetForces, StructureSolution
from coupler.coupling.fixed_point import HISTORY_KEYS, FixedPointLoop, LoopSettings
from coupler.errors import StabilityError
from coupler.progress import Progress
from coupler.run.timing import Timers

N = 12  # nodes (= facets: the fake wall is the node set itself)


class SpringStructure:
    """u_z = F_z / k per node, reactions = -F."""
    n_dofs, timings = N, {}

    def __init__(self, k):
        self.k = np.asarray(k, float)
        self.solves = 0

    def solve(self, nodal_forces=None, self_weight=False):
        self.solves += 1
        f = np.asarray(nodal_forces, float)
        u = np.zeros((N, 3))
        u[:, 2] = f[:, 2] / self.k
        return StructureSolution(u, -f, np.zeros((N, 3)), np.zeros((N, 3)))


class ShapeDependentDem:
    """Vertical load F0 + c * u_wall per node, two independent noisy half windows."""

    def __init__(self, F0, c, noise=0.0, seed=1, lost_after=None, transient_windows=0):
        self.F0, self.c, self.noise = np.asarray(F0, float), np.asarray(c, float), noise
        self.transient_windows, self.windows = transient_windows, 0
        self.rng = np.random.default_rng(seed)
        self.u_wall = np.zeros((N, 3))
        self.scene = SimpleNamespace(timestep=1e-4, periodic=(False, False, False))
        self.step, self.walls, self.lost_after = 0, 0, lost_after

    def average_forces(self, seconds, interval, label="average"):
        self.step += int(round(seconds / self.scene.timestep))
        exact = np.zeros((N, 3))
        exact[:, 2] = self.F0 + self.c * self.u_wall[:, 2]
        halves = np.stack([exact + self.noise * np.abs(exact).max() * self.rng.standard_normal((N, 3))
                           for _ in range(2)])
        mean = halves.mean(axis=0)
        # 40 samples of the total load: white noise of 1 %, plus a start-up ramp while transient
        self.windows += 1
        total = mean.sum(axis=0)
        k = np.arange(40)
        level = 1.0 - (0.5 * np.exp(-k / 8.0) if self.windows <= self.transient_windows else 0.0)
        totals = total[None, :] * (level + 0.01 * self.rng.standard_normal(40))[:, None]
        return FacetForces(mean, np.zeros(3), totals, 40, seconds, halves=halves)

    def set_wall(self, facets, surface_velocity=None, relax=0.0, label="swap", drop_temporary_walls=False):
        self.u_wall = facets.u.copy()
        self.walls += 1
        self.step += int(round(relax / self.scene.timestep))

    def advance(self, seconds, label):
        self.step += int(round(seconds / self.scene.timestep))

    def particles(self, label="snapshot"):
        # particles above the wall; from `lost_after` swaps on, 10 of 100 have left the domain
        n = 100 if self.lost_after is None or self.walls < self.lost_after else 90
        return SimpleNamespace(position=np.tile([0.3, 0.3, 1.0], (n, 1)))


class FakeWall:
    """One small horizontal triangle per node at the node's displaced height."""

    def __init__(self, u):
        self.u = np.array(u, float)
        base = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
        self.vertices = np.stack([base + [i, 0.0, self.u[i, 2]] for i in range(N)])

    def centroids(self):
        return self.vertices.mean(axis=1)

    def normals(self):
        return np.tile([0.0, 0.0, 1.0], (N, 1))


class NodeWallProblem:
    """The wall follows the displacement field; forces map one to one onto nodes."""
    nodes = np.zeros((N, 3))

    def wall(self, u, label):
        return FakeWall(u)

    def nodal_forces(self, forces, facets):
        return forces.mean

    def linear_nodal_forces(self, facet_forces, facets):
        return facet_forces

    def observe(self, solution):
        return {"u_mid_m": float(solution.u[N // 2, 2])}


def run_loop(dem, k, **kw):
    s = dict(max_iterations=400, tolerance_displacement=1e-6, tolerance_load=1e-6, relaxation="constant",
             relaxation_factor=0.5, average_time=0.01, sample_interval=0.001, relax_time=0.001,
             swap_relax_time=0.0005, max_jump=1e9, radius=1.0)
    ref = kw.pop("lost_reference", None)
    s.update(kw)
    settings = LoopSettings(**s)
    loop = FixedPointLoop(NodeWallProblem(), dem, SpringStructure(k), settings, Timers(),
                          Progress(settings.work(), quiet=True), lost_reference=ref)
    return loop.run(FakeWall(np.zeros((N, 3)))), loop


# a stiff, non-scalar problem: the fixed-point map's gain g = c/k spans [-0.9, 0.9] across nodes
K = np.full(N, 1.0e4)
C = np.linspace(-0.9, 0.9, N) * K
F0 = -np.linspace(50.0, 150.0, N)
U_STAR = F0 / (K - C)


@pytest.mark.parametrize("relaxation,factor", [("constant", 0.5), ("aitken", 0.5)])
def test_converges_to_the_known_fixed_point(relaxation, factor):
    res, _ = run_loop(ShapeDependentDem(F0, C), K, relaxation=relaxation, relaxation_factor=factor)
    assert res.converged and res.ended_by == "converged"
    # the criterion bounds |u_fe - u_wall| by 1e-6 max|u|; the fixed-point error is that residual
    # amplified by at most 1 / (1 - max|g|) = 10 on this map
    err = np.abs(res.solution.u[:, 2] - U_STAR).max() / np.abs(U_STAR).max()
    assert err < 10 * 1e-6
    assert all(set(HISTORY_KEYS) - {"particles", "behind_wall", "left_domain", "lost_fraction",
                                  "spilled_at_start", "outside_width", "spill_fraction",
                                  "running_spill_fraction"} <= set(h)
               for h in res.history)


def test_aitken_needs_fewer_iterations_than_constant_relaxation():
    n = {r: len(run_loop(ShapeDependentDem(F0, C), K, relaxation=r, relaxation_factor=0.5)[0].history)
         for r in ("constant", "aitken")}
    assert n["aitken"] < n["constant"] < 400


def test_small_relaxation_factor_is_not_false_convergence():
    # omega = 0.05: the relaxed step omega * residual drops below a 3 % tolerance long before the
    # shape is right; the true residual |u_fe - u_wall| must keep the loop from stopping.
    res, _ = run_loop(ShapeDependentDem(F0, C), K, relaxation="constant", relaxation_factor=0.05,
                      tolerance_displacement=0.03, tolerance_load=1.0, max_iterations=8)
    relaxed_steps = [0.05 * h["residual_displacement"] for h in res.history[1:]]
    assert max(relaxed_steps) < 0.03  # what the old criterion judged: "converged" from iteration 2
    assert res.converged is False and res.ended_by == "max_iterations"
    assert res.history[-1]["residual_displacement"] > 0.03


def test_max_iterations_reached_reports_not_converged_with_residual():
    res, _ = run_loop(ShapeDependentDem(F0, C), K, max_iterations=3)
    assert res.converged is False and res.ended_by == "max_iterations" and len(res.history) == 3
    assert res.history[-1]["residual_displacement"] > 1e-6 and res.history[-1]["relaxation_factor"] is None
    assert res.history[0]["residual_displacement"] == pytest.approx(1.0)  # rigid wall: the whole answer
    assert res.history[0]["residual_load"] is None
    assert len(res.warnings) == 1 and "not converged after 3 iterations" in res.warnings[0]


def test_one_way_mode_is_one_iteration_without_convergence_verdict():
    res, loop = run_loop(ShapeDependentDem(F0, C), K, mode="one-way")
    assert len(res.history) == 1 and res.converged is None and res.ended_by == "one-way"
    assert loop.n_swaps == 0


def test_noise_bounds_the_criteria_and_is_estimated_from_half_windows():
    # 2 % noise per half window (of the largest force): the load field changes by about that
    # between windows; a 1e-6 tolerance cannot be met, the bound becomes 2 x the noise.
    c = np.linspace(-0.5, 0.5, N) * K  # a milder map: the residual bounds the error by 1/(1 - 0.5)
    res, _ = run_loop(ShapeDependentDem(F0, c, noise=0.02, seed=7), K, relaxation="constant",
                      max_iterations=60)
    h = res.history[-1]
    assert h["noise_load"] is not None and h["bounds"]["load_by"] == "noise"
    # expected size of the change from noise alone: per-component std 0.02 max|F| / sqrt(2) per
    # full window, difference of two windows sqrt(2) x that -> 0.02 max|F| sqrt(3N)/||F||
    F = np.abs(F0)
    expect = 0.02 * F.max() * np.sqrt(3 * N) / np.linalg.norm(F)
    assert 0.5 * expect < h["noise_load"] < 2.0 * expect
    assert res.converged and res.ended_by == "converged_within_noise"  # and said so
    # |u_wall - u*| <= |u_fe - u_wall| / (1 - max|g|) = 2 x the residual bound; u_fe adds its own
    # noise (about the noise estimate) on top
    u_star = F0 / (K - c)
    err = np.abs(res.solution.u[:, 2] - u_star).max() / np.abs(u_star).max()
    assert err < 2 * h["bounds"]["displacement"] + 2 * h["noise_displacement"]


def test_aitken_does_not_stall_on_noisy_residuals():
    # Without the noise hold, noisy residual differences drive Aitken's factor to W_MIN = 0.05
    # and the deterministic error then decays by 0.5 % per iteration on this map (stall).
    res, _ = run_loop(ShapeDependentDem(F0, C, noise=0.02, seed=7), K, relaxation="aitken", max_iterations=30)
    assert res.converged and res.ended_by == "converged_within_noise"
    assert res.accelerator["held_within_noise"] > 0
    assert min(h["relaxation_factor"] for h in res.history if h["relaxation_factor"]) > 0.05


def test_wall_is_held_when_only_the_load_criterion_fails():
    # displacement within 50 % after the first update, load field to 1e-9: the loop keeps the
    # wall for another window instead of swapping (which would perturb the load again); the
    # fake load depends on the wall alone, so the next window repeats it and the loop ends.
    res, loop = run_loop(ShapeDependentDem(F0, C), K, tolerance_displacement=0.5, tolerance_load=1e-9,
                         max_iterations=10)
    h = res.history
    assert h[1]["criteria_passed"] == {"displacement": True, "load": False}
    assert h[1]["wall_held"] and h[1]["relaxation_factor"] == 0.0
    assert res.converged and len(h) == 3 and h[2]["residual_load"] < 1e-12
    assert loop.n_swaps == 1 and h[2]["swaps"] == 1


def test_a_transient_window_is_discarded_and_waited_for():
    dem = ShapeDependentDem(F0, C, transient_windows=1)
    res, _ = run_loop(dem, K, max_iterations=2)
    st = res.history[0]["steady"]
    assert st["steady"] and st["waited_s"] == pytest.approx(0.01) and dem.windows == 3  # 1 discarded
    # a transient that outlasts the wait is averaged, and the run says so
    res, _ = run_loop(ShapeDependentDem(F0, C, transient_windows=10), K, max_iterations=1,
                      steady_wait_windows=2)
    assert not res.history[0]["steady"]["steady"] and any("averaged a transient" in w for w in res.warnings)


def test_jumps_are_staged_into_several_swaps():
    dem = ShapeDependentDem(F0, C)
    res, loop = run_loop(dem, K, max_iterations=2, max_jump=0.1, radius=1e-3)
    # the first update moves the wall by max|u_fe| = 150 / (1e4 * 0.1) ... ~ up to 15 mm: > 100 swaps of 0.1 mm
    first = np.abs(res.history[0]["w_max_m"])
    assert loop.n_swaps == int(np.ceil(first / 1e-4 - 1e-9)) and dem.walls == loop.n_swaps


def test_lost_particles_stop_the_loop_with_advice():
    dem = ShapeDependentDem(F0, C, lost_after=1)
    with pytest.raises(StabilityError, match="dem.max_jump"):
        run_loop(dem, K, max_iterations=5, lost_reference=100, lost_fraction_limit=0.001)


def test_history_keys_are_documented_once_and_in_step_with_the_docs():
    from conftest import ROOT

    doc = (ROOT / "docs" / "architecture.md").read_text()
    rows = {line.split("|")[1].strip() for line in doc.splitlines() if line.startswith("| ")}
    assert set(HISTORY_KEYS) <= rows, set(HISTORY_KEYS) - rows


class SampledDem(ShapeDependentDem):
    """White-noise force samples (relative sigma per sample) around F0: windows have samples."""

    def __init__(self, F0, sigma, **kw):
        super().__init__(F0, np.zeros(N), **kw)
        self.sigma = sigma

    def average_forces(self, seconds, interval, label="average"):
        self.step += int(round(seconds / self.scene.timestep))
        n = int(round(seconds / interval))
        exact = np.zeros((N, 3))
        exact[:, 2] = self.F0
        s = exact[None] * (1.0 + self.sigma * self.rng.standard_normal((n, 1, 1)))
        totals = s.sum(axis=1)
        first = (n + 1) // 2
        return FacetForces(s.mean(axis=0), totals.std(axis=0), totals, n, seconds,
                           halves=np.stack([s[:first].mean(axis=0), s[first:].mean(axis=0)]),
                           half_samples=(first, n - first), samples=s)


class SeriesProblem(NodeWallProblem):
    def output_series(self, forces, facets, structure, self_weight):
        return {"total_N": forces.samples[:, :, 2].sum(axis=1), "zero_by_construction": np.zeros(len(forces.samples))}


@pytest.mark.parametrize("target, longest, ended", [(0.005, 1.0, "target_error"), (0.001, 0.05, "max_average_time")])
def test_a_window_lengthens_to_its_target_error(target, longest, ended):
    """10 % white noise per sample: the standard error of the mean is 0.1/sqrt(n), so 1 %
    ... 0.5 % needs n ~ 400 samples; the window grows by average_time chunks until then, or
    stops at max_average_time. The zero output is ignored (no relative error)."""
    dem = SampledDem(F0, 0.10)
    s = dict(max_iterations=1, tolerance_displacement=1e-6, tolerance_load=1e-6, average_time=0.01,
             sample_interval=0.001, relax_time=0.001, radius=1.0, mode="one-way", target_error=target,
             max_average_time=longest)
    settings = LoopSettings(**s)
    loop = FixedPointLoop(SeriesProblem(), dem, SpringStructure(K), settings, Timers(),
                          Progress(settings.work(), quiet=True))
    res = loop.run(FakeWall(np.zeros((N, 3))))
    w = res.history[0]["window"]
    assert w["ended_by"] == ended and w["worst_output"] == "total_N"
    n = res.history[0]["samples"]
    if ended == "target_error":
        assert w["max_relative_error"] <= target
        assert 0.5 * (0.1 / target) ** 2 < n < 2 * (0.1 / target) ** 2 + 10  # white noise: n ~ (sigma/target)^2
    else:
        assert w["length_s"] == pytest.approx(longest) and w["max_relative_error"] > target


def test_a_diverging_iteration_stops_with_advice():
    """A fixed-point map with gain c/k = -1.5 on every node and the full FE answer taken each
    time (constant factor 1): |u_k - u*| grows by 1.5 per iteration. The loop stops after two
    growing residuals with a message naming the relaxation factor, not at max_iterations."""
    k = np.full(N, 1.0e4)
    dem = ShapeDependentDem(F0, -1.5 * k)
    with pytest.raises(StabilityError, match="diverges.*relaxation_factor"):
        run_loop(dem, k, relaxation="constant", relaxation_factor=1.0, max_iterations=50)
    assert dem.walls <= 5  # iterations 1-4 and out: far from the 50 allowed


def test_a_converging_iteration_is_not_called_diverging():
    k = np.full(N, 1.0e4)
    res, _ = run_loop(ShapeDependentDem(F0, -0.9 * k, noise=0.01), k, relaxation="aitken", relaxation_factor=0.5,
                      max_iterations=40, tolerance_displacement=1e-3)
    assert res.ended_by in ("converged", "converged_within_noise")


def test_damped_relaxation_settles_a_map_that_a_constant_factor_overshoots():
    """Gain c/k = -1.9 on every node (a standing belt under a deep heavy bed measured -1.3 to
    -2.1): constant 0.7 contracts by 1 - 0.7 x 2.9 = -1.03 and grows until the divergence guard
    stops it; 'damped' sees the residual come back reversed, lowers its factor towards
    1 / (1 - J) = 0.345 (c -> 0) and converges to the known fixed point."""
    k = np.full(N, 1.0e4)
    c = -1.9 * k
    with pytest.raises(StabilityError, match="diverges"):
        run_loop(ShapeDependentDem(F0, c), k, relaxation="constant", relaxation_factor=0.7, max_iterations=40)
    res, _ = run_loop(ShapeDependentDem(F0, c), k, relaxation="damped", relaxation_factor=0.7, max_iterations=40,
                      tolerance_displacement=1e-6)
    assert res.converged
    u_star = F0 / (k - c)
    assert np.abs(res.solution.u[:, 2] - u_star).max() < 1e-5 * np.abs(u_star).max()
    assert res.accelerator["clipped"] >= 1 and 0.2 <= res.accelerator["final_factor"] < 0.7


def test_damped_relaxation_leaves_its_factor_alone_on_noise():
    """Residuals at their noise floor point every which way: the factor is lowered only on a
    clear overshoot (r_k . r_k-1 < -0.3 |r_k-1|^2 with the change above its noise). Over 20
    seeds of a mild map (gain -0.5..0.5) with 2 % noise it stays at 0.7 in at least 18."""
    c = np.linspace(-0.5, 0.5, N) * K
    kept = 0
    for seed in range(20):
        res, _ = run_loop(ShapeDependentDem(F0, c, noise=0.02, seed=seed), K, relaxation="damped",
                          relaxation_factor=0.7, max_iterations=30)
        kept += res.accelerator["final_factor"] == 0.7
    assert kept >= 18


class RestingBedDem(ShapeDependentDem):
    """A resting bed: its half windows agree (0.1 % noise), but every window is another
    arrangement of the contact network (a per-window offset of 2 % of the largest force)."""

    def __init__(self, F0, c, window_noise, seed=3):
        super().__init__(F0, c, noise=0.001, seed=seed)
        self.window_noise = window_noise

    def average_forces(self, seconds, interval, label="average"):
        ff = super().average_forces(seconds, interval, label)
        offset = np.zeros((N, 3))
        offset[:, 2] = self.window_noise * np.abs(self.F0).max() * self.rng.standard_normal(N)
        return FacetForces(ff.mean + offset, ff.std_total, ff.totals, ff.n_samples, ff.window,
                           halves=ff.halves + offset)


def test_noise_between_windows_is_measured_on_a_held_wall():
    """Half windows predict 20 x less noise than there is between windows: judged on them, the
    load criterion can never pass (a 0.3 % bound against a 3 % change; the stability map's
    resting bed: 3-4 % between windows, 0.3-0.5 % between halves). Two windows on one held wall
    measure the noise between windows; judged against it the loop ends within noise."""
    c = np.linspace(-0.5, 0.5, N) * K
    res, _ = run_loop(RestingBedDem(F0, c, window_noise=0.02), K, relaxation="damped", relaxation_factor=0.7,
                      max_iterations=12, tolerance_displacement=1e-3, tolerance_load=1e-3)
    assert res.converged and res.ended_by == "converged_within_noise"
    held = [h for h in res.history if h["wall_held"]]
    assert held, "the wall was never held"
    h = res.history[-1]
    # the window-to-window change of the nodal forces from the offsets alone: per node (z) std
    # sqrt(2) 0.02 max|F|, over 12 nodes; one realisation of 12 squares scatters by about +-40 %
    expect = np.sqrt(2) * 0.02 * np.abs(F0).max() * np.sqrt(N)
    assert 0.4 * expect < h["noise_between"]["load_N"] < 2.0 * expect
    assert h["noise_load"] * np.linalg.norm(F0) > 0.4 * expect  # the bound was raised to it
    assert any("measured on a held wall" in n for n in res.notes)
    # before the measurement the bound was the halves': 20 x below the change it had to judge
    h0 = res.history[1]
    assert h0["noise_between"] is None and h0["residual_load"] > 10 * h0["noise_load"]


def test_the_start_up_wall_carries_its_chunks_noise_into_iteration_1():
    """The coupled start-up updates the wall after chunks of a quarter window: each chunk's answer
    has four times a window's variance, and the wall relaxed from them (factors 1, 0.7, 0.7, 0.7)
    keeps 0.539 of it: var = v4 with v1 = 1, v_k = 0.09 v_k-1 + 0.49, in units of one chunk's.
    Over 600 independent start-ups (10 % white noise per sample, 10 samples per chunk) the tracked
    wall noise (from each chunk's half-chunk estimate) and the wall's actual deviation from the exact
    answer both match that (RMS ratios within 0.75-1.33: about 3 standard errors of 600 draws); the
    old assumption, one window's variance, is 0.25 / 0.539 of it."""
    s = LoopSettings(max_iterations=2, tolerance_displacement=1e-6, tolerance_load=1e-6, relaxation="constant",
                     relaxation_factor=0.7, average_time=0.04, sample_interval=0.001, relax_time=0.001,
                     swap_relax_time=0.0005, max_jump=1e9, radius=1.0)
    sigma, exact = 0.10, F0 / K
    tracked, actual = [], []
    for seed in range(600):
        loop = FixedPointLoop(NodeWallProblem(), SampledDem(F0, sigma, seed=seed), SpringStructure(K), s, Timers(),
                              Progress(s.work(), quiet=True))
        _, state, log = loop.startup(FakeWall(np.zeros((N, 3))), 0.04)
        assert [round(c["relaxation_factor"], 9) for c in log] == [1.0, 0.7, 0.7, 0.7]
        tracked.append(state.wall_noise[0])
        actual.append(np.abs(state.u_wall[:, 2] - exact).max())
    v = 1.0
    for _ in range(3):
        v = 0.09 * v + 0.49
    expected = np.sqrt(v * sigma ** 2 / 10) * np.abs(exact).max()
    rms = lambda a: float(np.sqrt(np.mean(np.square(a))))  # noqa: E731
    assert 0.75 < rms(tracked) / expected < 1.33
    assert 0.75 < rms(actual) / expected < 1.33
    assert state.old_load_noise > 0.0
