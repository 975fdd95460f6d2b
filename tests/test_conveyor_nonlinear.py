"""The geometrically nonlinear belt in the conveyor scene (belt.shell_model): it reduces to the
linear shell at small sag, fidelity 'auto' chooses it where the run may pass the linear range,
it takes friction roll supports, and the quick case runs coupled with it, DOLFINx and
LIGGGHTS both real, to an answer that differs from the linear run's by what the FE alone says."""
import json

import numpy as np
import pytest

from conftest import ROOT, run_case_to
from coupler.case.case import load_case
from coupler.scenes.conveyor import model as conveyor_model
from coupler.scenes.conveyor import fidelity as cf
from coupler.scenes.conveyor.report import TABLE1_KEYS, idler_loads, mid_sag

QUICK = ROOT / "cases" / "three_idlers_quick"


def _case(tmp_path, belt_lines: str = "", text=None, name="c"):
    folder = tmp_path / name
    folder.mkdir()
    text = text or (QUICK / "case.toml").read_text() + "\n[output]\nvtk = false\nplots = false\n"
    (folder / "case.toml").write_text(text.replace("[belt]\n", "[belt]\n" + belt_lines, 1))
    return folder


def _fe_sags(case, model_name, lam):
    bm, model = conveyor_model.build_model(case.replace(belt={"shell_model": model_name}))
    f = cf.analytic_load(bm.mesh, case)
    return bm, [model.solve(f * s) for s in lam]


@pytest.mark.parametrize("model_name", ["nonlinear", "nonlinear_take_up"])
def test_the_nonlinear_belt_is_the_linear_one_at_small_sag(model_name):
    """The nonlinear terms are of second order in the displacement, so at a load lam x the bulk's the
    relative difference to the linearised problem with the same supports is of first order in lam: below
    1e-4 at lam = 1e-3 (observed 2e-5), and ten times the load gives 5-20 times the difference. With the
    take-up every station is held along the belt: that linear problem differs from the scene's linear
    belt (end stations free) by the in-plane restraint alone, measured 7e-4 of the sag."""
    case = load_case(QUICK).replace(belt={"shell_model": model_name})
    bm, model = conveyor_model.build_model(case)
    f = cf.analytic_load(bm.mesh, case)
    a = case["belt"]["pitch"]
    sag = lambda sol: mid_sag(bm.mesh, sol.u, a)  # noqa: E731
    rel = []
    for lam in (1e-3, 1e-2):
        nl, lin = model.solve(f * lam), model.solve_linear(f * lam)
        rel.append(abs(sag(nl) / sag(lin) - 1))
        if lam == 1e-3:
            la, na = idler_loads(lin.reactions, bm.mesh.nodes, bm), idler_loads(nl.reactions, bm.mesh.nodes, bm)
            top = max(abs(la[k]) for k in TABLE1_KEYS)
            assert max(abs(na[k] - la[k]) for k in TABLE1_KEYS) < 1e-4 * top
            _, scene_linear = conveyor_model.build_model(case.replace(belt={"shell_model": "linear"}))
            assert abs(sag(lin) / sag(scene_linear.solve(f * lam)) - 1) < (2e-3 if model_name.endswith("take_up") else 1e-12)
    assert rel[0] < 1e-4 and 5 < rel[1] / rel[0] < 20, rel


def test_auto_chooses_the_nonlinear_belt_where_the_run_may_pass_the_linear_range(tmp_path, cli):
    """cases/auto_seed at 1 kN: its predicted sag (2.3 %: the belt's bending carries most of the bed at
    so low a tension) x 1.43, the corpus's run-over-prediction, passes the linear range of 3.3 %, so
    'auto' picks 'nonlinear' and says why; at its own 10 kN it keeps 'linear'. Friction roll supports
    pass with the nonlinear belt (its stick/slip: tests/test_shell_nonlinear_contact.py)."""
    text = (ROOT / "cases" / "auto_seed" / "case.toml").read_text()
    line = next(ln for ln in text.splitlines() if ln.startswith("tension"))
    res = cli("check", _case(tmp_path, text=text.replace(line, "tension = 1.0e3"), name="low"))
    assert res.returncode == 0, res.stderr
    assert "belt.shell_model = 'nonlinear' chosen: the run may pass the linear shell's range" in res.stdout
    res = cli("check", _case(tmp_path, text=text, name="seed"))
    assert res.returncode == 0 and "belt.shell_model = 'linear' chosen" in res.stdout, res.stderr
    res = cli("check", _case(tmp_path, 'shell_model = "nonlinear"\nroll_support = "friction"\n', name="friction"))
    assert res.returncode == 0, res.stderr


def _fe_answer(case, model_name):
    """(idler loads, sag) of the FE belt alone under the fidelity's analytic bulk load and its weight."""
    c = case.replace(belt={"shell_model": model_name})
    bm, model = conveyor_model.build_model(c)
    sol = model.solve(cf.analytic_load(bm.mesh, c), self_weight=True)
    return idler_loads(sol.reactions, bm.mesh.nodes, bm), mid_sag(bm.mesh, sol.u, c["belt"]["pitch"])


def test_the_quick_case_runs_coupled_with_the_nonlinear_belt(tmp_path, quick_conveyor):
    """Two-way, error bars, the main resistance and the report with the nonlinear shell. Against the
    linear run of the same bed (the shared quick run) each answer moves by what the FE alone says under
    the analytic load (measured: sag -3.3 %, the outer wing rolls +4.3 %, the centre roll -1.0 %: the
    belt stretching as it sags lifts its centre and loads its wings), within 3 combined standard errors
    plus 1 % (the DEM bed's load is not the analytic one: its surcharge heap loads the centre more)."""
    out = tmp_path / "results"
    s, _ = run_case_to(_case(tmp_path, 'shell_model = "nonlinear"\n'), out)
    _, ref = quick_conveyor
    assert s["status"] == "done" and s["fe"]["shell_model"] == "nonlinear" and s["mode"] == "two-way"
    case = load_case(QUICK)
    (lin_loads, lin_sag), (nl_loads, nl_sag) = _fe_answer(case, "linear"), _fe_answer(case, "nonlinear")
    assert -0.05 < nl_sag / lin_sag - 1 < -0.01  # the FE alone: the stretch stiffens the sag
    m, r = s["metrics"], ref["metrics"]
    se = np.hypot(m["sag_mid_span_se_m"], r["sag_mid_span_se_m"])
    want = r["sag_mid_span_m"] * nl_sag / lin_sag
    assert abs(m["sag_mid_span_m"] - want) < 3 * se + 0.01 * want, (m["sag_mid_span_m"], r["sag_mid_span_m"], want)
    got, base = s["bearing_loads_middle_station_N"], ref["bearing_loads_middle_station_N"]
    se1, se2 = s["bearing_loads_middle_station_se_N"], ref["bearing_loads_middle_station_se_N"]
    for k in ("Fr1a", "Fr1b", "Fr2a", "Fr2b", "Fr3a", "Fr3b"):
        want = base[k] + nl_loads[k] - lin_loads[k]
        assert abs(got[k] - want) < 3 * np.hypot(se1[k], se2[k]) + 0.01 * abs(base[k]), (k, got[k], base[k], want)
    assert json.loads((out / "summary.json").read_text())["main_resistance"]
