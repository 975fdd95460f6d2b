"""The seed's conveyor scene, reduced variant (cases/three_idlers_quick), two-way coupled
with real LIGGGHTS and DOLFINx."""
import json
import math
import re

import numpy as np
import pytest

from conftest import ROOT

CASE = ROOT / "cases" / "three_idlers_quick"


@pytest.fixture
def run(quick_conveyor):
    """The session's finished run of the quick case (conftest.quick_conveyor), only read."""
    return quick_conveyor


def test_two_way_iteration_converged(run):
    _, s = run
    assert s["status"] == "done" and s["mode"] == "two-way"
    h = s["history"]
    assert s["converged"] and len(h) >= 2
    # The criteria ended the run, not the iteration limit: the true residuals (unrelaxed FE
    # answer against the wall's shape; change of the nodal-force field) are below their
    # bounds, and a bound exceeds the case's 3 % only where it is 2 x the measured noise.
    last = h[-1]
    for name in ("displacement", "load"):
        assert last[f"residual_{name}"] < last["bounds"][name]
        if last["bounds"][f"{name}_by"] == "noise":
            assert last["bounds"][name] == pytest.approx(2 * last[f"noise_{name}"])
        else:
            assert last["bounds"][name] == 0.03
    assert h[0]["residual_load"] is None and h[0]["residual_displacement"] == pytest.approx(1.0)
    # the verdict says whether the noise, not the tolerance, held a criterion
    by_noise = "noise" in (last["bounds"]["displacement_by"], last["bounds"]["load_by"])
    assert s["ended_by"] == ("converged_within_noise" if by_noise else "converged")
    assert all(x["lost_fraction"] <= 0.001 for x in h)


def test_bearing_loads_and_sag_carry_standard_errors(run):
    out, s = run
    se = s["bearing_loads_middle_station_se_N"]
    b = s["bearing_loads_middle_station_N"]
    for k in ("Fr1a", "Fr1b", "Fr2a", "Fr2b", "Fr3a", "Fr3b"):
        # a DEM window's mean is uncertain, but far less than the load itself
        assert 0 < se[k] < 0.1 * abs(b[k]), (k, se[k])
    assert 0 < s["metrics"]["sag_mid_span_se_m"] < 0.1 * s["metrics"]["sag_mid_span_m"]
    assert s["standard_errors"]["samples"] == s["history"][-1]["samples"]
    csv = (out / "bearing_loads.csv").read_text()
    assert "simulation_standard_error," in csv and "± standard error" in (out / "bearing_loads.txt").read_text()
    assert "w_se [m]" in (out / "deflection_longitudinal.csv").read_text().splitlines()[0]
    # every window's steady-state verdict is in the history
    assert all("steady" in h["steady"] for h in s["history"])


def test_one_bed_says_its_error_bars_are_its_window_only(run):
    """dem.beds = 1: every error bar is labelled as this bed's window's, and the
    measured scatter between beds is quoted beside it; the seed's own scene shows Table 1."""
    from coupler.scenes.conveyor.report import typical_scatter

    out, s = run
    assert s["error_bars"] == "this bed's window only" and s["standard_errors"]["meaning"].startswith(s["error_bars"])
    rel = s["bed_scatter"]["relative_sd"]
    measured = {k: v["relative_sd"] for k, v in typical_scatter().items()}  # docs/bed_scatter.csv (the benchmark's)
    assert rel == measured and set(rel) >= {"Fr1a", "Fr3a", "sag_mid_span"}
    assert s["bed_scatter"]["typical_sd"]["Fr2a"] == pytest.approx(measured["Fr2a"] * s["bearing_loads_middle_station_N"]["Fr2a"])
    txt = (out / "bearing_loads.txt").read_text()
    assert ("± standard error, this bed's window only" in txt and f"Fr3a {100 * measured['Fr3a']:.1f} %" in txt
            and "dem.beds = 2" in txt)
    assert "Table 1 FEM-DEM" in txt and s["baselines"]["seed_table1_applies"]
    assert "\ntypical_bed_to_bed_relative_sd," in (out / "bearing_loads.csv").read_text()
    html = (out / "report.html").read_text()
    assert "± 1 SE, this bed&#39;s window only" in html and "typical bed-to-bed sd (measured)" in html


def test_flexure_resistance_of_the_sagging_belt(run):
    """The power the belt gives the bulk cannot be negative on average (the bulk only
    dissipates): R > -3 sigma. The spans add up to the whole, and the DIN share is the
    resistance over L g (2 q_G + q_B)."""
    out, s = run
    fx, m = s["flexure_resistance"], s["metrics"]
    assert fx["resistance_se_N"] > 0 and fx["resistance_N"] > -3 * fx["resistance_se_N"]
    assert sum(fx["per_span_N"]) == pytest.approx(fx["resistance_N"], rel=1e-9, abs=1e-9)
    L = 2.0  # two spans of 1 m
    q = 9.81 * (2 * m["belt_line_load_kg_per_m"] + m["material_line_load_kg_per_m"])
    assert fx["f_equivalent"] == pytest.approx(fx["resistance_N"] / (L * q), rel=1e-9)
    assert "bulk-flexure resistance" in (out / "bearing_loads.txt").read_text()
    assert "seed's convention" in s["bearing_convention"]


def test_main_resistance_parts_sum_and_din_equivalent(run):
    """summary.json's main_resistance (coupler/scenes/conveyor/energy.py, docs/energy.md): every part
    positive and finite with a DEM error bar far below it (a window's mean); the rubber data's range
    brackets the nominal; the sum is the parts'; f = sum / (g (2 q_B + q_G)) with the report's line
    masses. Band for f: the carrying strand's indentation, belt and bulk flexure lie between
    0.005 and 0.03 — DIN 22101's f for whole conveyors spans about 0.010 (well aligned) to 0.03
    (poor conditions) and includes the return strand and the idlers' bearings, which this sum
    leaves out, while the seed's indentation alone is ~10 N/m (f ~ 0.007, docs/energy.md). The
    bulk part is the flexure_resistance block's per metre; the block is in bearing_loads.txt and
    report.html."""
    out, s = run
    mr, m = s["main_resistance"], s["metrics"]
    parts = [mr[k]["per_metre_N_per_m"] for k in ("indentation", "belt_flexure", "bulk_flexure")]
    assert all(math.isfinite(p) and p > 0 for p in parts), parts
    for k in ("indentation", "belt_flexure"):
        p = mr[k]
        assert 0 < p["per_metre_se_N_per_m"] < 0.1 * p["per_metre_N_per_m"], (k, p["per_metre_se_N_per_m"])
        lo, hi = p["rubber_range_N_per_m"]
        assert lo < p["per_metre_N_per_m"] < hi
    assert mr["bulk_flexure"]["per_metre_N_per_m"] == pytest.approx(s["flexure_resistance"]["per_metre_N_per_m"], rel=1e-9)
    assert mr["sum_N_per_m"] == pytest.approx(sum(parts), rel=1e-12) and mr["sum_se_N_per_m"] > 0
    q = 9.81 * (2 * m["belt_line_load_kg_per_m"] + m["material_line_load_kg_per_m"])
    assert mr["f_equivalent"] == pytest.approx(mr["sum_N_per_m"] / q, rel=1e-6)
    assert 0.005 < mr["f_equivalent"] < 0.03 and mr["f_din"] == 0.02
    rolls = mr["indentation"]["rolls"]  # the centre roll carries most of the load, the wings alike
    assert rolls["roll2"]["force_N"] > max(rolls["roll1"]["force_N"], rolls["roll3"]["force_N"])
    assert "main resistance per metre of conveyor" in (out / "bearing_loads.txt").read_text()
    assert 'id="main-resistance"' in (out / "report.html").read_text()
    # CEMA's classic estimate beside it, of this run's line masses, pitch, tension and roll
    from coupler.baselines import cema

    from coupler.case.case import load_case

    b = load_case(out)["belt"]  # the results folder keeps the case as run
    want = cema.classic(mr["q_B_belt_kg_per_m"], mr["q_G_bulk_kg_per_m"], b["pitch"], b["tension"], b["roll_diameter"])
    assert mr["cema"] == want.as_dict()
    assert "CEMA classic" in (out / "bearing_loads.txt").read_text()


def test_vertical_equilibrium_per_idler(run):
    _, s = run
    # Sum of vertical roll loads = weight of material and belt per pitch; 3 % (the
    # scene's acceptance bound) covers the time-averaging noise of the DEM load and its fore/aft shift.
    for name, err in s["metrics"]["equilibrium_error_per_idler"].items():
        assert abs(err) <= 0.03, (name, err)
    # The material on the belt is the load cross-section's: every poured particle stayed.
    assert s["dem"]["particles_on_belt_at_start"] == s["dem"]["particles_requested"]


def test_wing_roll_symmetry(run):
    _, s = run
    # Left and right wing rolls under a symmetric stream, one bed: their difference within 3 sigma
    # of what a bed's packing gives (the measured scatter between six beds of this very case,
    # MEASURED_SCATTER; 5 % flat was inside it: this bed's rigid-wall window is 7 % asymmetric on
    # the outer wings), or the scene's acceptance bound of 5 % where that is larger.
    from coupler.scenes.conveyor.report import MEASURED_SCATTER as sd

    b = s["bearing_loads_middle_station_N"]
    for key, rel in s["metrics"]["wing_symmetry"].items():
        if key == "Fa":
            continue  # the axial loads: below
        side = key[-1]  # 'a' outer, 'b' inner bearings
        bound = max(0.05, 3 * math.hypot(sd[f"Fr1{side}"], sd[f"Fr3{side}"]))
        assert rel <= bound, (key, rel, bound, b[f"Fr1{side}"], b[f"Fr3{side}"])
    b = s["bearing_loads_middle_station_N"]
    assert abs(b["Fa1"] + b["Fa3"]) <= 0.05 * (b["Fr1a"] + b["Fr1b"])  # mirrored axial loads


def test_result_files(run):
    out, s = run
    for f in ("bearing_loads.csv", "bearing_loads.txt", "deflection_longitudinal.csv", "deflection_longitudinal.png",
              "section_midspan.png", "convergence.png", "nodal_forces.csv", "belt.xdmf", "belt_traction.vtu", "particles.vtu"):
        assert (out / f).stat().st_size > 0, f
    assert "Fr2a" in (out / "bearing_loads.txt").read_text()
    w = s["wall_time_s"]
    assert 0 <= w["overhead_fraction"] < 1
    # the bulk's load per element: every element under the bed once, the nodal forces' total (the
    # paper's weight factors sum to 1 per element), the bed pressing on the belt's upper side
    e = np.genfromtxt(out / "element_loads.csv", delimiter=",", names=True)  # names: 'Fx_N' for "Fx [N]"
    n = np.genfromtxt(out / "nodal_forces.csv", delimiter=",", names=True)
    assert len(np.unique(e["element"])) == len(e) > 0
    for k in ("Fx_N", "Fy_N", "Fz_N"):
        assert e[k].sum() == pytest.approx(n[k].sum(), rel=1e-6, abs=1e-6 * np.abs(n["Fz_N"]).sum())  # 9 digits
    # on the centre roll's part the pressure is the vertical load; on the 30 deg wings it is at least its cos
    pa = (e["pressure_Pa"] * e["area_m2"]).sum()
    assert pa > math.cos(math.radians(30.0)) * -e["Fz_N"].sum() > 0
    # traction x area is the force, to the file's 9 significant digits (1e-6 leaves room for the rounding)
    assert np.allclose(e["tz_Pa"] * e["area_m2"], e["Fz_N"], rtol=1e-6, atol=1e-9)


def test_liggghts_time_breakdown_per_phase(run):
    """summary["dem"]["timing"]: LIGGGHTS' own breakdown of every run, grouped by what the coupler
    was doing. LIGGGHTS prints each part with 6 significant digits and "Other" is the loop minus
    the other parts, so the shares add up to 100 % within 0.01 percentage points."""
    out, s = run
    t = s["dem"]["timing"]
    assert set(t["phases"]) >= {"settle", "start-up", "windows", "relax+swaps"}  # a two-way run with a rigid start-up
    for name, g in [*t["phases"].items(), ("total", t["total"])]:
        if g["loop_s"] > 1e-3:  # a snapshot's `run 0` lasts microseconds
            assert sum(g["share_pct"].values()) == pytest.approx(100.0, abs=0.01), name
            assert g["particle_steps_per_s_per_rank"] > 0
    # every step of the DEM is in a run: the last window ends the run (then only the final snapshot's run 0)
    assert t["total"]["steps"] == round(s["history"][-1]["sim_time_s"] / s["dem"]["timestep_s"])
    # every iteration's window is counted, and LIGGGHTS' loops fit inside the coupler's DEM time
    assert [w["iteration"] for w in t["windows_loop_s_per_iteration"]] == [h["iteration"] for h in s["history"]]
    assert 0 < t["total"]["loop_s"] <= t["total"]["engine_wall_s"]
    assert 'id="dem-timing"' in (out / "report.html").read_text()


def test_a_too_short_start_up_waits_for_steady_state(tmp_path, cli):
    """The belt starts for 0.05 s only: the first window would average the bed's acceleration.
    The run discards transient windows (up to dem.steady_wait_windows = 2 of them, really
    simulated) and stops waiting on a steady window or when the waits run out; it warns that
    it averaged a transient exactly when the window it kept is not steady by the statistics'
    rule (drift within 3 standard errors or 1 % of the level)."""
    from coupler.statistics.statistics import TRANSIENT_RTOL, TRANSIENT_Z

    case = tmp_path / "case"
    case.mkdir()
    text = (CASE / "case.toml").read_text().replace('mode = "two-way"', 'mode = "one-way"')
    text = re.sub(r"\naccelerate_time = \S+", "\naccelerate_time = 0.05", text)
    text = re.sub(r"\naverage_time = \S+", "\naverage_time = 0.25\nsteady_wait_windows = 2", text)
    (case / "case.toml").write_text(text)
    res = cli(case, "--quiet")
    assert res.returncode == 0, res.stderr[-2000:]
    s = json.loads((case / "results" / "summary.json").read_text())
    h = s["history"][0]
    st = h["steady"]
    waited = st["waited_s"] / 0.25  # whole discarded windows
    assert waited == round(waited) and 1 <= round(waited) <= 2, st  # the first window was a transient
    # the discarded windows were run: the kept window starts after settle (0.5 s), start-up and them
    settle = float(re.search(r"\nsettle_time = (\S+)", text).group(1))
    assert h["sim_time_s"] == pytest.approx(settle + 0.05 + st["waited_s"] + h["window"]["length_s"],
                                            abs=s["dem"]["timestep_s"])
    assert st["steady"] == all(z <= TRANSIENT_Z or st["drift_relative"][k] <= TRANSIENT_RTOL
                               for k, z in st["drift_z"].items())
    assert st["steady"] or round(waited) == 2  # it waits while it may
    assert any("averaged a transient" in w for w in s["warnings"]) == (not st["steady"])


def test_one_way_mode(tmp_path, cli):
    """Rigid belt: loads once, deflection once; no shape is sent back to the DEM. The rolls
    hold the belt by friction here (roll_support = 'friction'), and the bulk-flexure
    resistance of a straight rigid belt must read zero within its error bar."""
    case = tmp_path / "case"
    case.mkdir()
    text = (CASE / "case.toml").read_text().replace('mode = "two-way"', 'mode = "one-way"')
    text = text.replace('cell_type = "quad9"', 'cell_type = "quad9"\nroll_support = "friction"\nroll_friction = 0.2')
    # and the window ends on a target error: 0.2 % of every bearing load and the sag, 1 sigma (a 0.25 s window gives 0.3 %)
    text = text.replace("ranks = 1", "ranks = 1\ntarget_error = 0.002\nmax_average_time = 0.75")
    (case / "case.toml").write_text(text)
    res = cli(case, "--quiet")
    assert res.returncode == 0, res.stderr[-2000:]
    s = json.loads((case / "results" / "summary.json").read_text())
    assert s["mode"] == "one-way" and s["iterations"] == 1 and s["converged"] is None
    assert s["history"][0]["swaps"] == 0
    # every wall the DEM got is the undeformed belt (the start and the belt start re-import it)
    walls = sorted((case / "results" / "dem").glob("belt_*.stl"))
    assert len(walls) == 2 and walls[0].read_bytes() == walls[1].read_bytes()
    assert abs(s["metrics"]["equilibrium_error_per_idler"]["middle"]) <= 0.03
    w = s["history"][0]["window"]
    assert w["ended_by"] in ("target_error", "max_average_time") and 0.25 <= w["length_s"] <= 0.75 + 1e-9
    if w["ended_by"] == "target_error":  # the reported error bars are those of the window judged
        se, bl = s["bearing_loads_middle_station_se_N"], s["bearing_loads_middle_station_N"]
        assert all(se[k] <= 0.002 * abs(bl[k]) * (1 + 1e-9) for k in ("Fr1a", "Fr1b", "Fr2a", "Fr2b", "Fr3a", "Fr3b"))
    # A flat rigid belt does not flex the bulk: every face contains the travel direction, and
    # the power it gives the bed only changes the bed's momentum (a bed creeping to the belt
    # speed), at most a small fraction of the load.
    fx = s["flexure_resistance"]
    assert abs(fx["resistance_N"]) < 1e-9 * s["fe"]["belt_weight_N"] and fx["resistance_se_N"] < 1e-9
    assert abs(fx["bed_acceleration_force_N"]) < 0.01 * -s["history"][0]["total_force_N"][2]
    # Coulomb: each wing roll's axial load at most mu times its radial bearing loads
    bl, mu = s["bearing_loads_middle_station_N"], 0.2
    for k in (1, 3):
        assert abs(bl[f"Fa{k}"]) <= mu * (bl[f"Fr{k}a"] + bl[f"Fr{k}b"]) * (1 + 1e-9)
    assert abs(bl["Fa1"]) > 0.0
    ss = s["roll_support"]["stick_slip_middle_station"]
    assert s["roll_support"]["kind"] == "friction" and ss["converged"]
    assert all(ss[f"roll{k}"]["stick"] + ss[f"roll{k}"]["slip"] == ss[f"roll{k}"]["nodes"] > 0 for k in (1, 2, 3))
    text = (case / "results" / "bearing_loads.txt").read_text()
    assert "Coulomb friction mu = 0.2" in text and "bulk-flexure resistance" in text


def test_rerun_of_an_edited_case_reads_only_its_own_files(tmp_path, cli):
    """The second run into the same results folder (sample interval doubled) must not average
    the force dumps the first one left there. The small conveyor (conftest.MICRO_CONVEYOR), one-way."""
    from conftest import micro_conveyor_case

    case = micro_conveyor_case(tmp_path / "case", [('mode = "two-way"', 'mode = "one-way"')])
    text = (case / "case.toml").read_text()
    assert cli(case, "--quiet").returncode == 0
    first = json.loads((case / "results" / "summary.json").read_text())["history"][0]["samples"]
    (case / "case.toml").write_text(re.sub(r"\nsample_interval = \S+", "\nsample_interval = 0.02", text))
    res = cli(case, "--quiet")
    assert res.returncode == 0, res.stderr[-2000:]
    second = json.loads((case / "results" / "summary.json").read_text())["history"][0]["samples"]
    # 0.1 s windows: 10 samples at 0.01 s, 5 at 0.02 s (whole intervals), not 10 + 5
    assert first == 10 and second == 5, (first, second)


def _start_small_run(tmp_path, **pipes):
    """The small conveyor (conftest.MICRO_CONVEYOR) in tmp_path/case, started with the CLI in the background."""
    import os
    import subprocess
    import sys

    from conftest import micro_conveyor_case

    case = micro_conveyor_case(tmp_path / "case")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return case / "results", subprocess.Popen([sys.executable, "-m", "coupler", str(case), "--quiet"], cwd=ROOT,
                                              env=env, text=True, **pipes)


def _wait_for_liggghts(out, timeout=120):
    import time

    log, t0 = out / "dem" / "log.liggghts", time.time()
    while not (log.exists() and "run" in log.read_text(errors="replace")) and time.time() - t0 < timeout:
        time.sleep(0.5)
    time.sleep(2.0)
    return log


@pytest.mark.parametrize("name, code", [("SIGTERM", 143), ("SIGABRT", 134)])
def test_a_stop_signal_records_interrupted_and_stops_the_engines(tmp_path, name, code):
    """A batch scheduler's stop (SIGTERM) or an abort sent to the coupler during the DEM run:
    exit 128 + signal, summary.json says 'interrupted' and why, no LIGGGHTS process of this
    run is left, and the coupler started no MPI helper (`orted`) that a kill could hit."""
    import os
    import signal
    import subprocess

    out, p = _start_small_run(tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    log = _wait_for_liggghts(out)
    from adapters.liggghts_process import _descendants

    tree = [open(f"/proc/{q}/comm").read().strip() for q in _descendants(p.pid) if os.path.exists(f"/proc/{q}")]
    assert "liggghts" in tree and "orted" not in tree, tree  # neither the coupler nor LIGGGHTS spawned one
    p.send_signal(getattr(signal, name))
    _, err = p.communicate(timeout=120)
    assert p.returncode == code, err[-2000:]
    assert f"interrupted ({name})" in err and "Traceback" not in err
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "interrupted" and name in s["error"]
    left = subprocess.run(["pgrep", "-f", str(log)], capture_output=True, text=True).stdout.split()
    assert not left, left


def test_a_coupler_killed_outright_leaves_no_engine_running(tmp_path):
    """SIGKILL cannot be handled: the engine must still not run on as an orphan (the kernel
    stops it when its parent dies), and the summary keeps saying 'running' - what --resume
    is for."""
    import os
    import signal
    import subprocess
    import time

    from adapters.liggghts_process import _descendants

    out, p = _start_small_run(tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    log = _wait_for_liggghts(out)
    engines = _descendants(p.pid)
    assert engines
    os.kill(p.pid, signal.SIGKILL)
    p.wait(timeout=30)
    t0 = time.time()
    while time.time() - t0 < 10 and subprocess.run(["pgrep", "-f", str(log)], capture_output=True).returncode == 0:
        time.sleep(0.2)
    left = subprocess.run(["pgrep", "-f", str(log)], capture_output=True, text=True).stdout.split()
    assert not left, left
    assert json.loads((out / "summary.json").read_text())["status"] == "running"


def test_a_killed_run_resumes_to_the_uninterrupted_result(micro_conveyor, tmp_path, cli):
    """A power cut (SIGKILL to the coupler and its LIGGGHTS at once) during the last iteration
    of the uninterrupted run (2 or more): a plain rerun refuses to wipe it, `--resume` continues
    from the checkpoint at the top of that iteration and ends as the uninterrupted run did, within 3 combined standard errors
    (a serial LIGGGHTS restart is exact: here the numbers come out identical). The small conveyor
    (conftest.MICRO_CONVEYOR): its uninterrupted run the reference."""
    import os
    import pickle
    import signal
    import subprocess
    import time

    from adapters.liggghts_process import _descendants

    _, _, ref = micro_conveyor
    last = ref["iterations"]
    assert last >= 2  # the case is two-way: there is an iteration after the rigid wall's
    out, p = _start_small_run(tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    case = out.parent
    state, t0 = out / "dem" / "checkpoint.pkl", time.time()

    def at_iteration():
        try:
            return pickle.loads(state.read_bytes())["loop"].iteration
        except (OSError, EOFError, pickle.UnpicklingError, KeyError):
            return 0

    while at_iteration() < last and p.poll() is None and time.time() - t0 < 300:
        time.sleep(0.2)
    assert at_iteration() == last, f"no checkpoint of iteration {last} appeared"
    time.sleep(0.2)  # into that iteration's relax and window (0.2 s simulated, about 1 s)
    victims = [p.pid, *_descendants(p.pid)]
    for pid in victims:
        os.kill(pid, signal.SIGKILL)
    p.wait(timeout=30)
    time.sleep(0.5)
    assert json.loads((out / "summary.json").read_text())["status"] == "running"  # what SIGKILL leaves

    res = cli(case, "--quiet")
    assert res.returncode == 2 and "--resume" in res.stderr and f"iteration {last}" in res.stderr, res.stderr
    res = cli(case, "--quiet", "--resume")
    assert res.returncode == 0, res.stderr[-3000:]
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "done" and s["resumed"][-1]["from_iteration"] == last
    assert [h["iteration"] for h in s["history"]] == list(range(1, s["iterations"] + 1))
    assert s["iterations"] == ref["iterations"] and s["ended_by"] == ref["ended_by"]
    got, want = s["bearing_loads_middle_station_N"], ref["bearing_loads_middle_station_N"]
    se1, se2 = s["bearing_loads_middle_station_se_N"], ref["bearing_loads_middle_station_se_N"]
    for k in ("Fr1a", "Fr1b", "Fr2a", "Fr2b", "Fr3a", "Fr3b"):
        assert abs(got[k] - want[k]) <= 3 * (se1[k] ** 2 + se2[k] ** 2) ** 0.5, (k, got[k], want[k])
    m1, m2 = s["metrics"], ref["metrics"]
    assert abs(m1["sag_mid_span_m"] - m2["sag_mid_span_m"]) <= 3 * (m1["sag_mid_span_se_m"] ** 2
                                                                   + m2["sag_mid_span_se_m"] ** 2) ** 0.5
    assert not [q for q in victims if os.path.exists(f"/proc/{q}") and "zombie" not in
                open(f"/proc/{q}/status").read().lower()]
    # a finished run has nothing to resume
    res = cli(case, "--quiet", "--resume")
    assert res.returncode == 2 and "nothing to resume" in res.stderr


def test_a_coupled_start_up_ends_where_the_iterations_end(run, tmp_path, cli):
    """coupling.startup = 'coupled': the wall follows the FE answer during the belt's
    start-up, so iteration 1 already runs on a sagging wall and there is no one-way answer.
    Its result is the rigid start-up's two-way result within the run-to-run scatter of this
    case (bearing loads 1-1.5 %, sag 3 %, README): 3 % on Fr2a, 5 % on the sag."""
    _, ref = run
    case = tmp_path / "case"
    case.mkdir()
    text = (CASE / "case.toml").read_text().replace('mode = "two-way"', 'mode = "two-way"\nstartup = "coupled"')
    (case / "case.toml").write_text(text)
    res = cli(case, "--quiet")
    assert res.returncode == 0, res.stderr[-2000:]
    s = json.loads((case / "results" / "summary.json").read_text())
    chunks = s["startup_coupling"]
    assert len(chunks) == 4 and chunks[-1]["residual_displacement"] < chunks[0]["residual_displacement"]
    assert s["history"][0]["w_max_wall_m"] > 0.5 * s["history"][0]["w_max_m"]  # not the rigid wall
    assert s["metrics"]["one_way_sag_mid_span_m"] is None
    # it ends on its criteria: how many iterations that takes is driven by the windows' noise (here
    # 2-4 against the rigid start-up's 2-3), a cost that benchmarks/two_way_cost.py measures
    assert s["ended_by"] in ("converged", "converged_within_noise")
    got, want = s["bearing_loads_middle_station_N"]["Fr2a"], ref["bearing_loads_middle_station_N"]["Fr2a"]
    assert abs(got - want) <= 0.03 * want
    assert abs(s["metrics"]["sag_mid_span_m"] - ref["metrics"]["sag_mid_span_m"]) <= 0.05 * ref["metrics"]["sag_mid_span_m"]


def test_a_sag_past_the_linear_range_stops_the_run(tmp_path, cli):
    """Idlers 1.5 m apart at 1 kN: the belt sags about 8 % of the pitch, past the 3.3 % up to
    which the linear shell is within 1 % of the catenary (at 1 m pitch the trough carries the
    load like a beam: 2.7 % even at 0.3 kN). The run stops at iteration 1 naming the limit and
    what to change, summary.json says 'failed', nothing computed is lost. The belt's start-up is
    cut to 0.3 s and the first window is averaged as it comes (the bed has settled: its weight,
    not its speed, makes the sag): 1.05 s of DEM to that stop instead of 1.75 s."""
    case = tmp_path / "case"
    case.mkdir()
    text = re.sub(r"\ntension = \S+", "\ntension = 1.0e3", (CASE / "case.toml").read_text())
    text = re.sub(r"\npitch = \S+", "\npitch = 1.5", text)
    text = re.sub(r"\naccelerate_time = \S+", "\naccelerate_time = 0.3\nsteady_wait_windows = 0", text)
    (case / "case.toml").write_text(text)
    res = cli(case, "--quiet")
    assert res.returncode == 2 and "linear shell's measured range of 3.3 %" in res.stderr, res.stderr[-2000:]
    assert "belt.tension" in res.stderr and "Traceback" not in res.stderr
    s = json.loads((case / "results" / "summary.json").read_text())
    assert s["status"] == "failed" and "sags" in s["error"]


def test_one_span_cell_reads_its_seam_idler(tmp_path):
    """belt.spans = 1: an endless chain of equal spans is periodic over one pitch: the FE belt's end
    x = a is tied to x = 0 (periodic), and the idler the report reads is station 0, the only one. Its
    vertical load must balance belt + bulk weight of one pitch within 1 % (the FE reactions balance
    the nodal loads exactly; what is left is the time-averaged wall force against the bed's weight,
    measured 0.2 % here), its wing loads must be mirror images within the wing-symmetry bound of the
    two-span case (3 sigma of the measured between-bed scatter, 7.2 %), and the main resistance must
    use both halves (indentation within 5 % of the two-span seed value 10.2 N/m: the loads differ
    by the between-bed scatter only, ~1 %, the model's F^(4/3) makes it ~1.5 %)."""
    from conftest import run_case_to

    text = (CASE / "case.toml").read_text()
    case = tmp_path / "case"
    case.mkdir()
    new = re.sub(r"(?m)^spans = 2\b.*$", "spans = 1", text)
    assert new != text
    (case / "case.toml").write_text(new)
    s, _ = run_case_to(case, tmp_path / "results")
    assert s["status"] == "done"
    m = s["metrics"]
    assert abs(m["equilibrium_error_per_idler"]["middle"]) < 0.01
    assert m["equilibrium_error_per_idler"]["middle"] == m["equilibrium_error_per_idler"]["seam"]
    b = s["bearing_loads_middle_station_N"]
    assert abs(b["Fr1a"] - b["Fr3a"]) / b["Fr1a"] < 0.072 and abs(b["Fr1b"] - b["Fr3b"]) / b["Fr1b"] < 0.072
    # the idler carries the whole pitch's load (a mirror-plane half would carry about half of q a)
    vert = sum(x["vertical_N"] for x in s["bearing_loads_all_stations"])
    assert vert == pytest.approx(m["roll_load_total_N"], rel=1e-9)
    assert b["Fr2a"] + b["Fr2b"] > 0.45 * vert
    assert s["main_resistance"]["indentation"]["per_metre_N_per_m"] == pytest.approx(10.2, rel=0.05)
