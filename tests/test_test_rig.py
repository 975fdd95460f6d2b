"""The seed's static test rig, reduced variant (cases/test_rig_quick), with real LIGGGHTS and
DOLFINx: the frames balance the pre-tension and the weights, the sag lies between the
closed forms that bracket it, and the seed's outputs are written."""
import json

import pytest

from conftest import ROOT, module_run

CASE = ROOT / "cases" / "test_rig_quick"


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    return module_run(tmp_path_factory, CASE, "rig")


def test_frames_balance_the_tension_and_the_weights(rig):
    _, s = rig
    m, R = s["metrics"], s["frame_reactions_N"]
    T = 10e3
    assert s["status"] == "done"
    # equilibrium of the FE model: 1 % asked, far above its round-off
    assert abs(m["vertical_balance_error"]) < 0.01
    assert R["sliding"]["Fx_N"] == pytest.approx(T, rel=1e-9)  # the dead load of the threaded bars
    assert abs(R["fixed"]["Fx_N"] + R["sliding"]["Fx_N"]) < 0.01 * T  # the bed pushes little along x
    # the bed rests on the belt, the smooth screens carry a small share of its weight
    assert -0.01 < m["screen_share_of_bulk_weight"] < 0.2
    assert m["bulk_load_on_belt_N"] > 0.8 * 9.81 * m["bulk_mass_kg"]


def test_sag_lies_between_the_closed_forms(rig):
    _, s = rig
    cf, m = s["closed_forms"], s["metrics"]
    upper = max(cf["loaded"]["string_m"], cf["loaded"]["strip_string_m"])
    assert cf["loaded"]["channel_beam_m"] < m["sag_max_m"] < upper
    assert cf["empty"]["channel_beam_m"] < m["sag_empty_m"] < cf["empty"]["string_m"]
    # the gravel heaps over the centre roll: the centre line carries more than the mean
    assert cf["loaded"]["strip_string_m"] > cf["loaded"]["string_m"]
    assert cf["empty"]["strip_string_m"] == pytest.approx(cf["empty"]["string_m"], rel=0.05)  # own weight: uniform
    assert m["sag_between_closed_forms"] is True
    assert m["sag_max_m"] > 2 * m["sag_empty_m"]  # the gravel is most of the load


def test_profiles_and_outputs(rig):
    out, s = rig
    for name in ("I", "II"):
        head = (out / f"profile_{name}.csv").read_text().splitlines()[0]
        assert head == "y [m],z [m],u_y [m],u_z [m],u_z_empty [m]"
        assert (out / f"profile_{name}.png").stat().st_size > 0
    for f in ("deflection_longitudinal.csv", "nodal_forces.csv", "element_loads.csv", "belt.xdmf", "rig.txt", "summary.json"):
        assert (out / f).is_file(), f
    assert s["dem"]["particles_inserted"] >= 0.99 * s["dem"]["particles_requested"]
    text = (out / "rig.txt").read_text()
    assert "string" in text and "channel beam" in text and "pre-tension" in text
    assert json.loads((out / "summary.json").read_text())["kind"] == "test_rig"


def _synthetic(out, tmp_path, truth, sigma=None, seed=4):
    """'Measurements' made by the tool itself at known stiffness factors: w at three cross
    sections of the rig's belt under the run's converged load, plus Gaussian noise."""
    import numpy as np

    from coupler import calibrate as cal
    from coupler.case.case import load_case
    from coupler.scenes import registry

    case = load_case(out)
    mesh, model = registry()["test_rig"].structure(case)
    x, y = np.meshgrid([0.375, 0.75, 1.125], np.linspace(-0.36, 0.36, 13))  # the trough: 0.74 m wide in plan
    x, y = x.ravel(), y.ravel()
    F = cal.read_nodal_forces(out, len(mesh.nodes))
    w = cal.Forward(model, F, cal.sampling_matrix(mesh.nodes, x, y))(truth)
    path = tmp_path / "measured.csv"
    rows = ["x [m],y [m],w [m]" + (",sigma [m]" if sigma else "")]
    rng = np.random.default_rng(seed)
    for xi, yi, wi in zip(x, y, w):
        if sigma:
            rows.append(f"{xi},{yi},{wi + rng.normal(0.0, sigma)},{sigma}")
        else:
            rows.append(f"{xi},{yi},{wi}")
    path.write_text("\n".join(rows) + "\n")
    return path, float(np.abs(w).max())


def test_calibrate_recovers_known_stiffnesses(rig, tmp_path):
    """Exact synthetic data: G_LT x 2 and E_T x 0.5 recovered within 2 % (the least-squares
    optimum is exact; 2 % is the bar asked for, the optimizer's tolerance is far below it)."""
    from coupler.calibrate import calibrate

    out, _ = rig
    truth = {"G_LT": 2.0, "E_T": 0.5}
    measured, _ = _synthetic(out, tmp_path, truth)
    res = calibrate(out, measured, ("G_LT", "E_T"), quiet=True)
    for k, v in truth.items():
        assert res["parameters"][k]["factor"] == pytest.approx(v, rel=0.02), res
    assert res["residual_rms_m"] < 1e-9
    assert (out / "calibration.json").is_file() and (out / "calibration_fit.csv").is_file()


def test_calibrate_with_noise_brackets_the_truth(rig, tmp_path):
    """Noise of 2 % of the largest deflection (given as sigma): each true factor lies inside
    its 95 % interval (fixed noise seed), and the fit says whether the two are separable."""
    from coupler.calibrate import calibrate

    out, _ = rig
    truth = {"G_LT": 2.0, "E_T": 0.5}
    _, wmax = _synthetic(out, tmp_path, truth)
    measured, _ = _synthetic(out, tmp_path, truth, sigma=0.02 * wmax)
    res = calibrate(out, measured, ("G_LT", "E_T"), quiet=True)
    for k, v in truth.items():
        lo, hi = res["parameters"][k]["ci95"]
        assert lo < v < hi, (k, lo, hi, res)
    assert isinstance(res["separable"], bool) and "verdict" in res


def test_a_killed_rig_run_resumes_to_the_uninterrupted_numbers(rig, tmp_path):
    """As the pipe's (tests/test_pipe_scene.py): SIGKILL in the last iteration, --resume; one serial
    LIGGGHTS rank repeats its trajectory from the restart, so round-off only (1e-9)."""
    from conftest import killed_and_resumed

    _, ref = rig
    last = ref["iterations"]
    s = killed_and_resumed(CASE, tmp_path / "results", lambda d: d["loop"].iteration >= last)
    assert s["status"] == "done" and s["resumed"][-1]["from_iteration"] == last
    assert [h["iteration"] for h in s["history"]] == list(range(1, last + 1)) and s["ended_by"] == ref["ended_by"]
    assert s["history"][-1]["sag_max_m"] == pytest.approx(ref["history"][-1]["sag_max_m"], rel=1e-9)
    for k, v in ref["metrics"].items():
        if isinstance(v, float):
            assert s["metrics"][k] == pytest.approx(v, rel=1e-9, abs=1e-12), k


def test_a_rig_study_collects_the_rig_s_own_outputs(rig, tmp_path):
    """A study of the rig (its first run the real quick run's folder): study.csv has the rig's columns
    (the largest sag with its SE beside the string and the channel beam that bracket it, the frames'
    vertical force, the balances), not the conveyor's; the page and a chart show them."""
    from conftest import one_run_study

    out, s = rig
    rows, page = one_run_study(tmp_path / "study", CASE, out, "belt.tension", [10.0e3, 15.0e3])
    first = rows[0]
    m, cf = s["metrics"], s["closed_forms"]["loaded"]
    assert first["status"] == "done" and rows[1]["status"] == "not run"
    assert float(first["sag_max [m]"]) == pytest.approx(m["sag_max_m"], rel=1e-12)
    assert float(first["sag_max_se [m]"]) == pytest.approx(m["sag_max_se_m"], rel=1e-12)
    assert float(first["sag_channel_beam [m]"]) <= float(first["sag_max [m]"]) <= float(first["sag_string [m]"]) * 1.5
    assert float(first["frame_vertical [N]"]) == pytest.approx(m["frame_vertical_N"], rel=1e-12)
    assert float(first["sag_string [m]"]) == pytest.approx(cf["string_m"], rel=1e-12)
    assert not any(c.startswith(("Fr2a", "sag_mid_span", "flexure")) for c in first)
    assert "sag_max [mm]" in page and f"{1e3 * m['sag_max_m']:.2f}" in page
    assert (tmp_path / "study" / "study_belt.tension.png").stat().st_size > 10_000
