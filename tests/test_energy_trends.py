"""The main resistance's designer trends on the real FE belt (DOLFINx; coupler/scenes/conveyor/energy.py,
MainResistance.fe_parts, as benchmarks/main_resistance_study.py uses it): the seed's quick case
under the belt's own weight (no DEM), re-solved per tension.

* Indentation against roll diameter: the FE's rolls are lines, so the line loads do not change with
  D and every strip's resistance goes as D^(-2/3) (docs/energy.md): the station's sum must too, to
  round-off (1e-9).
* Belt flexure against tension: the tensioned beam's series falls between T^(-0.8) and T^(-1)
  (docs/energy.md, 5-25 kN; -> T^(-1) in the string limit k a >> 1). The FE belt must fall with
  every step and its log-log slope lie in (-1.1, -0.5): the bound is the beam's range widened by
  the trough's membrane part, which the beam lacks.
* Speed: with the case's E', tan delta at every frequency both parts are speed-independent and the
  frequencies scale with V (exactly).
"""
from pathlib import Path

import numpy as np
import pytest

from coupler.case.case import load_case
from coupler.scenes.conveyor import model as conveyor_model
from coupler.scenes.conveyor import energy as conveyor_energy

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def belt():
    case = load_case(ROOT / "cases" / "three_idlers_quick")
    bm, model = conveyor_model.build_model(case)
    return case, model, conveyor_energy.MainResistance(case, bm, model)


def test_indentation_falls_with_roll_diameter_as_the_model_states(belt):
    case, model, mr = belt
    sol = model.solve(np.zeros_like(mr.bm.mesh.nodes), self_weight=True)
    D = np.array([0.089, 0.108, 0.133, 0.159])
    f = np.array([mr.fe_parts(sol, roll_diameter=d)["indentation_N_per_m"] for d in D])
    assert f[0] > 0
    np.testing.assert_allclose(f / f[0], (D / D[0]) ** (-2.0 / 3.0), rtol=1e-9)
    # speed: same resistance, frequencies proportional to V
    p1, p4 = mr.fe_parts(sol, speed=1.0), mr.fe_parts(sol, speed=4.0)
    assert p4["indentation_N_per_m"] == pytest.approx(p1["indentation_N_per_m"], rel=1e-12)
    assert p4["belt_flexure_N_per_m"] == pytest.approx(p1["belt_flexure_N_per_m"], rel=1e-12)
    np.testing.assert_allclose(p4["indentation_frequency_Hz"], 4 * np.array(p1["indentation_frequency_Hz"]), rtol=1e-12)
    np.testing.assert_allclose(p4["belt_flexure_frequency_Hz"], 4 * np.array(p1["belt_flexure_frequency_Hz"]), rtol=1e-12)


def test_belt_flexure_falls_as_tension_rises(belt):
    case, model, mr = belt
    T = np.array([5e3, 10e3, 20e3])
    F0 = np.zeros_like(mr.bm.mesh.nodes)
    f = []
    try:
        for t in T:
            model.update_tension(t)
            f.append(mr.fe_parts(model.solve(F0, self_weight=True))["belt_flexure_N_per_m"])
    finally:
        model.update_tension(case["belt"]["tension"])
    f = np.array(f)
    assert np.all(np.diff(f) < 0), f
    slope = np.polyfit(np.log(T), np.log(f), 1)[0]
    assert -1.1 < slope < -0.5, (slope, f)
