"""The route from coupled cells (coupler/route/coupled.py, cells.py, fit.py): the fit of a + b/T, the
profile integrated with given resistances against its closed form, the drive force's SE, the passes
(resample where the range leaves the sampled one, stop on the drive force's SE) with fake cells, a cell
read and not rerun for the same case text (and stale for another), the return strand by the real FE
belt, and the errors of [cells]. The real coupled run of cases/route_overland is quoted in docs/route.md
(three cells, 2 min 40 s on one core): too long for the suite."""
import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT
from coupler.baselines.din22101_route import CARRYING, RETURN
from coupler.errors import CaseError
from coupler.route import cells as C
from coupler.route import coupled
from coupler.route.design import design
from coupler.route.fit import fit
from coupler.route.load import load_route

SHIPPED = ROOT / "cases" / "route_overland"


def _route(tmp_path, edit=("", "")):
    shutil.copytree(SHIPPED, tmp_path / "r", ignore=shutil.ignore_patterns("results"))
    p = tmp_path / "r" / "route.toml"
    p.write_text(p.read_text().replace(*edit))
    return tmp_path / "r", load_route(tmp_path / "r")


def test_the_fit_finds_a_and_b_and_states_its_misfit():
    T = np.array([15e3, 27e3, 48e3])
    a, b = 8.8, 6.5e4
    se = np.array([0.03, 0.03, 0.03])
    f = fit(T, a + b / T, se)
    assert f.a == pytest.approx(a, rel=1e-12) and f.b == pytest.approx(b, rel=1e-12) and f.chi2_per_dof < 1e-20
    # one cell 10 SE off: chi2/dof grows and the covariance is widened by it (the form's misfit in the bars)
    g = fit(T, a + b / T + np.array([0.0, 0.3, 0.0]), se)
    assert g.chi2_per_dof > 10 and g.se_at(20e3) > 3 * f.se_at(20e3)
    # no SEs (the FE-only return strand): equal weights, no statistical error
    h = fit(T, a + b / T)
    assert h.chi2_per_dof is None and h.se_at(20e3) == 0.0
    with pytest.raises(ValueError):
        fit([1e4, 1e4], [1.0, 1.0])
    # four cells or more: T0 (the trough's bending stiffness as an added tension) is fitted too, and found
    T4 = np.array([6e3, 15e3, 27e3, 48e3])
    k = fit(T4, 8.3 + 9.8e4 / (T4 + 5.4e3), [0.03] * 4)
    assert k.T0 == pytest.approx(5.4e3, rel=1e-3) and k.a == pytest.approx(8.3, rel=1e-3) and k.chi2_per_dof < 1e-3
    assert k.cov.shape == (3, 3) and f.cov.shape == (2, 2) and f.T0 == 0.0


def test_tensions_log_spaced_rounded_and_snapped_to_held_cells():
    assert C.log_spaced(15254.6, 45943.5, 3) == [15300.0, 26500.0, 45900.0]
    # 26 700 is within 2 % of 26 500: the held cell serves it; 46 900 is not
    assert C.snapped([15300.0, 26500.0, 46900.0], [26700.0, 45900.0]) == [15300.0, 26700.0, 46900.0]


def test_the_profile_with_constant_resistances_is_the_closed_form(tmp_path):
    """With c and r N/m on the loaded carrying and the return strand (loaded from the tail), the drive's
    peripheral force is DIN's less DIN's primary resistance plus (c + r) L, to rounding (1e-9)."""
    _, r = _route(tmp_path)
    d = design(r)
    F_H = sum(v for k, v in d.sums.items() if isinstance(k, tuple) and k[0] == "primary")
    p = coupled.integrate(r, d, lambda T: 20.0, lambda T: 5.0)
    assert p.peripheral_force == pytest.approx(d.din.peripheral_force - F_H + 25.0 * r.length, rel=1e-9)
    # the take-up is DIN's rule: the carrying sag limit at the tail, the same tension there
    assert p.T[0] == pytest.approx(d.din.T[0], rel=1e-12)


def test_the_drive_force_se_is_the_fits_carried_through_the_integration(tmp_path):
    """A T-independent resistance of SE s per metre on the loaded carrying strand gives the drive force an
    SE of s L (the take-up is set by the sag limit, not by the resistance), to 1e-6."""
    _, r = _route(tmp_path)
    d = design(r)
    T = [15e3, 30e3, 45e3]
    carry = {"resistance": fit(T, [13.0] * 3, [0.1] * 3)}
    ret = {"resistance": fit(T, [1.5] * 3)}
    prof, T_se, F_se = coupled.answer(r, d, carry, ret, (10.0, 3.0))
    # to first order F_U moves by da L + db int dx/T along the carrying strand (loaded from the tail)
    on = prof.strand == CARRYING
    j = np.array([r.length, np.trapz(1.0 / prof.T[on], prof.x[on])])
    expect = math.sqrt(j @ carry["resistance"].cov @ j)
    assert F_se > 0 and F_se == pytest.approx(expect, rel=1e-3)
    assert T_se[0] == 0.0 and T_se[on][-1] == pytest.approx(F_se, rel=1e-3)


class FakeHook:
    """A cell whose resistance, sag and roll loads are known functions of T (no engine)."""
    names = ("resistance", "sag_ratio", "centre_roll", "wing_roll")

    def __init__(self, R):
        self.R = R

    def carrying(self, s, pitch):
        T = s["T"]
        return {"resistance": (self.R(T), 0.05), "sag_ratio": (1220.0 / (8 * T), 1e-5),
                "centre_roll": (780.0, 1.0), "wing_roll": (250.0, 0.5)}

    def load_per_metre(self, s):
        return 98.0

    def mismatches(self, case, want):
        return []

    def return_strand(self, case, pitch, tensions, workdir=None):
        return [{"resistance": (1.5, None), "sag_ratio": (777.0 / (8 * T), None), "centre_roll": (777.0, None),
                 "wing_roll": (None, None)} for T in tensions]


def _fake_cells(monkeypatch, R):
    ran = []
    hook = FakeHook(R)
    monkeypatch.setattr(C, "base_case", lambda r, d: (SHIPPED / "cell", None, hook))
    monkeypatch.setattr(C.Cells, "run", lambda self, Ts, *a: ran.append(list(Ts)) or 0)
    monkeypatch.setattr(C.Cells, "held", lambda self: sorted({T for Ts in ran for T in Ts}))
    monkeypatch.setattr(C.Cells, "summaries", lambda self, Ts: {T: {"status": "done", "T": T, "_dir": "x"}
                                                                for T in Ts})
    monkeypatch.setattr(C, "return_strand", lambda folder, case, h, pitch, Ts: {
        T: v for T, v in zip(Ts, h.return_strand(case, pitch, Ts))})
    return ran


def test_one_pass_when_the_coupled_range_stays_inside(tmp_path, monkeypatch):
    d_, r = _route(tmp_path)
    ran = _fake_cells(monkeypatch, lambda T: 8.8 + 6.5e4 / T)
    c = coupled.run(r, d_, design(r), folder=tmp_path / "cells")
    assert c.converged and len(c.passes) == 1 and len(ran) == 1 and len(ran[0]) == r["cells"]["count"] == 4
    assert "inside the sampled" in c.why


def test_resampled_where_the_range_leaves_and_stopped_on_the_drive_force_se(tmp_path, monkeypatch):
    """A resistance three times DIN's carrying one lifts the head's tension past the sampled range: a second
    pass samples the new range (the first pass's cells kept in the fit), and the third changes the drive
    force by less than its SE, or the range is inside: it stops, converged."""
    d_, r = _route(tmp_path)
    ran = _fake_cells(monkeypatch, lambda T: 80.0 + 1e5 / T)
    c = coupled.run(r, d_, design(r), folder=tmp_path / "cells")
    assert len(c.passes) >= 2 and len(ran) >= 2
    assert max(ran[1]) > max(ran[0]) * 1.02 and set(ran[0]) <= set(ran[1])
    assert c.converged
    hi = c.passes[-1]["carrying_range_N"][1]
    assert hi <= max(c.passes[-1]["cells_T_N"]) * 1.02


def _done_cell(run, summary):
    run.results.mkdir(parents=True, exist_ok=True)
    (run.results / "case.toml").write_text(run.text)
    (run.results / "summary.json").write_text(json.dumps(summary))


def test_a_cell_done_for_the_same_case_is_read_not_rerun_wherever_its_case_lives(tmp_path, capfd):
    """The cells' identity is the base case's keys and the tension: a study folder per base content, the
    run texts independent of where the route's cell case lives. A folder whose results were made from its
    run's text is done (read: the study runs nothing, no engine starts here), for this cell case and for a
    copy elsewhere with other comments and description; a changed key is another study (nothing of the
    first is overwritten or made stale)."""
    from coupler.run.launch import DONE, state
    from coupler.study import runs as R
    from coupler.study.spec import load_study

    base = tmp_path / "cell"
    shutil.copytree(SHIPPED / "cell", base)
    cells = C.Cells(tmp_path / "cells", base, "route.toml")
    cells.write([15300.0, 26500.0])
    for run in R.prepare(load_study(cells.folder)):
        _done_cell(run, {"status": "done"})
    assert cells.run([15300.0, 26500.0], cores=1) == 0
    err = capfd.readouterr().err
    assert "tension_15300: done, skipped" in err and "nothing to run" in err
    assert set(cells.summaries([15300.0])) == {15300.0}
    text = (base / "case.toml").read_text()
    other = tmp_path / "elsewhere" / "my_cell"
    other.mkdir(parents=True)
    (other / "case.toml").write_text("# another route's copy\n" + text.replace(
        'description = "', 'description = "copied: ', 1).replace('name = "route_overland_cell"', 'name = "x"', 1))
    again = C.Cells(tmp_path / "cells", other, "other/route.toml")
    assert again.folder == cells.folder and again.held() == [15300.0, 26500.0]
    again.write([15300.0])
    assert {state(r) for r in R.prepare(load_study(again.folder), write=False)} == {DONE}
    changed = tmp_path / "changed"
    changed.mkdir()
    (changed / "case.toml").write_text(text.replace("friction = 0.6 ", "friction = 0.7 ", 1))
    third = C.Cells(tmp_path / "cells", changed, "route.toml")
    assert third.folder != cells.folder and third.held() == []
    assert {state(r) for r in R.prepare(load_study(cells.folder), write=False)} == {DONE}


def test_the_return_strand_by_the_fe_belt_alone():
    """The empty belt on flat rolls at 3 m (the real FE, linear belt, one periodic span): the roll carries
    the belt's weight over a pitch (equilibrium, to 1e-9); the sag lies below the string's q a²/(8T) by the
    belt's bending (within 20 %) and falls with T; the resistance (indentation and flexure) falls with T."""
    from coupler.case.case import load_case
    from coupler.scenes import registry

    case = load_case(SHIPPED / "cell")
    got = registry()["conveyor"].route_cell.return_strand(case, 3.0, [14e3, 20e3])
    w = 26.4 * 9.81
    for T, g in zip((14e3, 20e3), got):
        assert g["centre_roll"][0] == pytest.approx(w * 3.0, rel=1e-9)
        string = w * 3.0 / (8 * T)
        assert 0.8 * string < g["sag_ratio"][0] < string
    assert got[1]["sag_ratio"][0] < got[0]["sag_ratio"][0] and got[1]["resistance"][0] < got[0]["resistance"][0]


def test_cells_errors_name_the_route_file_and_the_key(tmp_path):
    from coupler.route.cells import base_case, check_same_conveyor

    folder, r = _route(tmp_path, ('base = "cell"', 'base = "nope"'))
    with pytest.raises(CaseError) as err:
        base_case(r, folder)
    assert err.value.key == "cells.base" and "route.toml" in str(err.value) and "no case.toml" in str(err.value)
    folder, r = _route(tmp_path / "b", ("speed = 2.0                  # m/s [seed]", "speed = 2.5"))
    case_dir, case, hook = base_case(r, folder)
    with pytest.raises(CaseError) as err:
        check_same_conveyor(r, case, hook, design(r).masses)
    assert err.value.key == "cells.base" and "belt.speed = 2, the route 2.5" in str(err.value)
    folder, r = _route(tmp_path / "v", ('return_form = "flat"', 'return_form = "v"'))
    with pytest.raises(CaseError) as err:
        check_same_conveyor(r, case, hook, design(r).masses)
    assert err.value.key == "idlers.return_form" and "flat" in str(err.value)
    with pytest.raises(CaseError) as err:  # fewer than three cells leave no residual to judge a + b/T by
        _route(tmp_path / "c", ("count = 4 ", "count = 2 "))
    assert err.value.key == "cells.count" and "route.toml" in str(err.value)


def test_a_cell_that_did_not_finish_stops_the_route_where_it_stands(tmp_path, monkeypatch):
    """The route's low-tension end, the tail, is where a cell is most stretched: a cell that ends refused
    stops the route with its tension and its position along the carrying strand."""
    from coupler.errors import UserError

    d_, r = _route(tmp_path)
    _fake_cells(monkeypatch, lambda T: 10.0)
    monkeypatch.setattr(C.Cells, "summaries", lambda self, Ts: {T: {"status": "refused" if T == min(Ts) else "done",
                                                                    "T": T, "_dir": f"runs/tension_{T:g}"}
                                                                for T in Ts})
    with pytest.raises(UserError) as err:
        coupled.run(r, d_, design(r), folder=tmp_path / "cells")
    said = str(err.value)
    assert "15.3 kN (the carrying strand at x = 0 m" in said and "refused" in said and "tension_15300" in said


def test_cells_submitted_to_slurm_are_read_on_the_next_call(tmp_path, monkeypatch):
    """--executor slurm submits the array and returns; the route answers once the cells are done."""
    d_, r = _route(tmp_path)
    _fake_cells(monkeypatch, lambda T: 10.0)
    done = {"now": False}
    monkeypatch.setattr(C.Cells, "summaries", lambda self, Ts: {
        T: {"status": "done" if done["now"] else "pending", "T": T, "_dir": "x"} for T in Ts})
    c = coupled.run(r, d_, design(r), executor="slurm", folder=tmp_path / "cells")
    assert c.pending and "run 'coupler route' again" in c.pending and not c.passes
    done["now"] = True
    c = coupled.run(r, d_, design(r), executor="slurm", folder=tmp_path / "cells")
    assert not c.pending and c.converged


def test_coupler_route_writes_the_coupled_answer_beside_the_design_code(tmp_path, monkeypatch, capsys):
    """route.csv's coupled columns with their SEs at every node, summary.json's coupled block (drive force
    and power ± SE beside DIN's and CEMA's, the fits, the cells, their identity), route.png and route.html,
    from fake cells (no engine; the real run: docs/route.md)."""
    import csv

    from coupler.route import command

    d_, r = _route(tmp_path)
    _fake_cells(monkeypatch, lambda T: 8.8 + 6.5e4 / T)
    assert command.main([str(d_), "--cells", str(tmp_path / "cells")]) == 0
    out = d_ / "results"
    s = json.loads((out / "summary.json").read_text())
    c = s["coupled"]
    v = s["speed_m_per_s"]
    assert c["power_at_drive_pulley_W"] == pytest.approx(c["peripheral_force_N"] * v, rel=1e-12)
    assert c["peripheral_force_se_N"] > 0 and c["beside"]["din22101_f"]["peripheral_force_N"] == \
        s["din22101"]["peripheral_force_N"]
    assert set(c["fits"]["carrying"]) == set(FakeHook.names) and len(c["cells"]) == 4 and c["converged"]
    assert "belt.tension" in c["cell_identity"] and c["sag_limit_passed"] == []
    with open(out / "route.csv") as fh:
        rows = list(csv.DictReader(fh))
    loaded = [x for x in rows if x["strand"] == "carrying"]
    assert all(x["tension coupled [N]"] and x["main resistance coupled se [N/m]"] for x in loaded)
    # the fake's sag is the string's q a/(8T), which a + b/T fits exactly: the coupled sag column follows it
    # at each node's tension, to the CSV's six figures
    for x in loaded[::10]:
        T = float(x["tension coupled [N]"])
        assert float(x["sag ratio coupled [-]"]) == pytest.approx(1220.0 / (8 * T), rel=1e-5)
    assert (out / "route.png").stat().st_size > 1000 and "coupled cells" in (out / "route.html").read_text()
    assert "F_U" in capsys.readouterr().out


def test_the_empty_carrying_strand_before_the_loading_point_keeps_dins_f(tmp_path):
    """Loaded at x = 100 m: no cell is run empty, so the carrying strand's first 100 m keep DIN's primary
    resistance and the cells' c N/m act from the loading point on (the closed form to 1e-9)."""
    from coupler.route.design import din_pieces

    _, r = _route(tmp_path, ("position = 0.0               # at the tail", "position = 100.0"))
    d = design(r)
    pieces = din_pieces(r, d.masses)
    empty = sum(p.per_metre * (p.x1 - p.x0) for p in pieces if p.what == "primary" and p.strand == CARRYING
                and p.x1 <= 100.0)
    F_H = sum(v for k, v in d.sums.items() if isinstance(k, tuple) and k[0] == "primary")
    p = coupled.integrate(r, d, lambda T: 20.0, lambda T: 5.0)
    assert empty > 0
    assert p.peripheral_force == pytest.approx(d.din.peripheral_force - F_H + empty + 20.0 * (r.length - 100.0)
                                               + 5.0 * r.length, rel=1e-9)
