"""The bulk's edges of the stability envelope, at the edge, without running the engines:
the soft-particle overlap estimate and its pre-run check (coupler/preflight/overlap.py, measured by
benchmarks/stability/stiffness.py), and the spill over the belt's edges (coupler/coupling/
lost.py and the loop's guard, measured by benchmarks/stability/overload.py)."""
import math
import shutil
from types import SimpleNamespace

import numpy as np
import pytest

from adapters.interfaces import Particles
from conftest import ROOT
from coupler.preflight import overlap
from coupler.run import runner
from coupler.case.case import load_case
from coupler.coupling import lost
from coupler.errors import CaseError, StabilityError
from test_fixed_point_loop import F0, K, ShapeDependentDem, run_loop

QUICK = ROOT / "cases" / "three_idlers_quick"


# --- the overlap estimate -------------------------------------------------------------

def test_estimate_is_the_hertz_overlap_under_the_assumed_contact_force():
    r, E, nu, p, c = 0.016, 1.0e7, 0.25, 2870.0, 5.4
    d = overlap.ratio(p, E, nu, c) * r
    # LIGGGHTS' Hertz wall contact of a sphere on a wall of its own material: R* = r, 1/Y* = 2 (1 - nu^2) / E
    F = 4.0 / 3.0 * (E / (2 * (1 - nu**2))) * math.sqrt(r) * d**1.5
    assert F == pytest.approx(c * p * r**2, rel=1e-12)
    # calibration and the modulus for a target are its inverses
    assert overlap.constant_from(d / r, p, E, nu) == pytest.approx(c, rel=1e-12)
    assert overlap.modulus_for(d / r, p, nu, c) == pytest.approx(E, rel=1e-12)
    # p / E is all that matters: 8 x the pressure and 8 x the modulus give the same overlap
    assert overlap.ratio(8 * p, 8 * E, nu, c) == pytest.approx(d / r, rel=1e-12)


def test_the_shipped_quick_case_is_inside_the_measured_limit():
    case = load_case(QUICK)
    e = overlap.estimate(case)
    # bed depth 2 A / b = 2 x 0.07 / 0.67 m: p = 1400 x 9.81 x 0.209 Pa
    assert e["pressure_Pa"] == pytest.approx(1400 * 9.81 * 2 * 0.07 / 0.67, rel=1e-9)
    assert e["ratio"] <= overlap.LIMIT_RATIO and e["key"] == "bulk.youngs_modulus"
    assert not overlap.check(case).startswith("WARNING")


def _past_limit(case, factor):
    """The case with its modulus lowered until the estimate is `factor` x the limit."""
    e = overlap.estimate(case)
    return case.replace(bulk={"youngs_modulus": e["min_modulus"] / factor**1.5})  # ratio ~ E^(-2/3)


def test_just_past_the_limit_the_preflight_warns_and_the_summary_says_so(tmp_path, monkeypatch):
    folder = tmp_path / "soft"
    shutil.copytree(QUICK, folder, ignore=shutil.ignore_patterns("results"))
    case = _past_limit(load_case(folder), 1.05)
    assert overlap.estimate(case)["ratio"] == pytest.approx(1.05 * overlap.LIMIT_RATIO, rel=1e-9)
    lines = runner.preflight(case)
    warned = [x for x in lines if x.startswith(runner.WARNING) and "youngs_modulus" in x]
    assert len(warned) == 1 and f"bulk.youngs_modulus = {case['bulk']['youngs_modulus']:.3g} Pa" in warned[0] and "at least" in warned[0]
    # the run records it among its warnings before the scene starts (no engine runs here)
    seen = {}
    monkeypatch.setattr(runner, "_run_scene", lambda case, out, summary, quiet, resume=None: seen.update(summary))
    monkeypatch.setattr(runner.run_report, "finish", lambda *a, **k: None)
    (tmp_path / "out").mkdir()
    runner._run(case, lines, tmp_path / "out", quiet=True)
    assert warned[0][len(runner.WARNING):] in seen["warnings"]


def test_past_the_refusal_factor_the_case_is_refused_naming_the_key():
    case = _past_limit(load_case(QUICK), 1.01 * overlap.REFUSE_FACTOR)
    with pytest.raises(CaseError, match=r"bulk\.youngs_modulus.*at least"):
        runner.preflight(case)
    # and just inside it only a warning
    case = _past_limit(load_case(QUICK), 0.99 * overlap.REFUSE_FACTOR)
    assert overlap.check(case).startswith("WARNING")


# --- particles beyond the belt's edges ----------------------------------------------------

class Strip:
    """A flat wall strip 0 <= x <= 2, -0.4 <= y <= 0.4 at z = 0, two triangles."""
    vertices = np.array([[[0, -0.4, 0], [2, -0.4, 0], [2, 0.4, 0]], [[0, -0.4, 0], [2, 0.4, 0], [0, 0.4, 0]]], float)

    def centroids(self):
        return self.vertices.mean(axis=1)

    def normals(self):
        return np.tile([0.0, 0.0, 1.0], (2, 1))


def test_particles_a_radius_beyond_the_edges_are_counted_as_spilled():
    r = 0.016
    pos = np.array([[1.0, 0.0, 0.05],           # on the belt
                    [1.0, 0.4 + 0.9 * r, 0.05],  # leaning over the edge, within a radius: still on it
                    [1.0, 0.4 + 1.1 * r, -0.1],  # beyond the edge: spilled
                    [1.0, -0.5, -0.3],           # falling past the other edge
                    [1.0, 0.1, -0.02]])          # behind the wall, inside its extent
    n = len(pos)
    res = lost.count(Particles(np.arange(n), pos, np.zeros((n, 3)), np.full(n, r)), Strip(), 8, r)
    assert res["outside_width"] == 2 and res["spill_fraction"] == 2 / 8 and res["running_spill_fraction"] == 2 / 8
    # the spilled ones are not behind the wall; 3 of the 8 have left the domain
    assert res["behind_wall"] == 1 and res["left_domain"] == 3 and res["lost_fraction"] == 4 / 8
    # 10 poured, 8 on the wall when the loop began: 2 went over the edges before it
    res = lost.count(Particles(np.arange(n), pos, np.zeros((n, 3)), np.full(n, r)), Strip(), 8, r, inserted=10)
    assert res["spilled_at_start"] == 2 and res["spill_fraction"] == (2 + 2) / 10
    assert res["running_spill_fraction"] == 2 / 8  # the running belt's: of the 8 it carried at the start


class SpillingDem(ShapeDependentDem):
    """100 particles above the fake wall (0 <= y <= 1), `spilled` of them at y = 3: beyond the
    edge by 2, more than the radius 1 of run_loop's settings; `inserted` poured in all."""

    def __init__(self, spilled, inserted=100):
        super().__init__(F0, np.zeros_like(F0))
        self.spilled, self.inserted = spilled, inserted

    def particles(self, label="snapshot"):
        p = np.tile([0.3, 0.3, 1.0], (100, 1))
        p[:self.spilled, 1] = 3.0
        return SimpleNamespace(position=p)


def test_a_spilling_load_stops_the_loop_naming_the_load_keys():
    # the advice is the scene's (Scene.spill_advice, carried by scenes/common.loop_settings): the conveyor's keys
    from coupler.scenes import registry

    conveyor = registry()["conveyor"]
    with pytest.raises(StabilityError, match=r"dem\.spill_fraction_limit.*bulk\.cross_section.*bulk\.fill_width"
                                             r".*belt\.width"):
        run_loop(SpillingDem(2), K, max_iterations=3, lost_reference=100, spill_fraction_limit=0.01,
                 lost_fraction_limit=0.5, spill_advice=conveyor.spill_advice, load_key=conveyor.load_key)
    with pytest.raises(StabilityError, match=r"the case asks\. Make the load smaller") as err:  # no scene's words
        run_loop(SpillingDem(2), K, max_iterations=3, lost_reference=100, spill_fraction_limit=0.01,
                 lost_fraction_limit=0.5)
    assert "cross_section" not in str(err.value)


def test_spill_at_the_limit_runs_on_and_is_in_the_history():
    res, _ = run_loop(SpillingDem(1), K, max_iterations=2, lost_reference=100, spill_fraction_limit=0.01,
                      lost_fraction_limit=0.5)
    assert [h["outside_width"] for h in res.history] == [1, 1]
    assert res.history[-1]["spill_fraction"] == res.history[-1]["running_spill_fraction"] == 0.01


def test_the_spill_guard_speaks_before_the_lost_guard():
    # spilled particles often leave the domain too: the advice must be the load's, not the wall's
    with pytest.raises(StabilityError, match="spill_fraction_limit"):
        run_loop(SpillingDem(5), K, max_iterations=2, lost_reference=110, spill_fraction_limit=0.01,
                 lost_fraction_limit=0.001)


def test_a_load_that_spilled_while_the_bed_slumped_runs_on():
    # the pour and the bed's slump are the set-up's (coupler/scenes/conveyor/load.py): 2.6 % gone over the edges
    # before the loop, none falling in the window, is not judged; the scene reports the load carried
    res, _ = run_loop(SpillingDem(0, inserted=102), K, max_iterations=2, lost_reference=100,
                      spill_fraction_limit=0.01, lost_fraction_limit=0.5)
    assert res.history[0]["spilled_at_start"] == 2 and res.history[0]["running_spill_fraction"] == 0.0
    # spill on the running belt is judged, and the message names what went before the loop apart
    with pytest.raises(StabilityError, match=r"2 particles are falling off the running belt's edges at iteration 1: "
                                             r"2\.00 % of the 100 .*\(3 more went over the edges while the bed was"):
        run_loop(SpillingDem(2, inserted=103), K, max_iterations=3, lost_reference=100,
                 spill_fraction_limit=0.01, lost_fraction_limit=0.5)


def test_particles_in_a_steep_troughs_valley_are_not_behind_the_wall():
    """Regression: on the undeformed 45 deg belt of benchmarks/fidelity_geometries.py ('steep'),
    particles resting in the valley at the roll gap (these positions, from a run that stopped on
    them) counted as behind the wall while the nearest facet was looked up in plan."""
    from meshes.belt_geometry import belt_mesh
    from meshes.facets import facets_from_mesh

    t, r = 0.021, 0.0126  # the ST2500 belt's thickness, the run's particle radius
    bm = belt_mesh(0.8, 1.5, 2, 45.0, 0.315, gap=0.01, h=0.05, layer=0.1)
    fac = facets_from_mesh(bm.mesh, "coarse", offset=t / 2)
    valley = np.array([[0.309919, -0.16834, 0.0383039], [0.581769, -0.169277, 0.0390265], [1.28148, -0.168753, 0.038814],
                       [2.5974, -0.16935, 0.0394644], [0.783878, 0.168925, 0.0388056], [2.83269, 0.169144, 0.0391788]])
    n = len(valley)
    on = lost.count(Particles(np.arange(n), valley, np.zeros((n, 3)), np.full(n, r)), fac, n, r)
    assert on["behind_wall"] == 0
    # the same particles well under the belt (a radius below its underside) are behind it
    under = valley - [0.0, 0.0, 4 * r + t]
    below = lost.count(Particles(np.arange(n), under, np.zeros((n, 3)), np.full(n, r)), fac, n, r)
    assert below["behind_wall"] == n
