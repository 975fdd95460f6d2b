"""The seed's numerical validation end to end with real LIGGGHTS and DOLFINx
(cases/beam_validation_quick: the reduced variant of cases/beam_validation)."""
import json

import pytest

from conftest import ROOT, run_case_to

CASE = ROOT / "cases" / "beam_validation_quick"


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("beam") / "results"
    summary, res = run_case_to(CASE, out)
    return out, summary, res


def test_deflection_error_within_one_percent(run):
    out, s, _ = run
    assert s["status"] == "done"
    for ct in ("triangle6", "quad9"):
        e = s["element_types"][ct]
        # The seed's claim: <= 1 % on the max (beam-line) deflection
        # against the same FE model under the uniform pressure of the same total force.
        assert e["error_max_deflection"] <= 0.01, (ct, e["error_max_deflection"])
        # The FE model itself against Timoshenko beam theory (poisson_ratio = 0 makes it exact):
        # discretisation error of quadratic elements at 20 x 10 elements, well under 1 %.
        assert e["fe_uniform_vs_closed_form"] <= 0.01, (ct, e["fe_uniform_vs_closed_form"])
        # A bed at rest presses down; its friction forces on the plate cancel to well under
        # 1 % of its weight (nothing drives it sideways in a periodic box).
        assert e["total_force_N"][2] < 0 and abs(e["total_force_N"][0]) < 0.01 * abs(e["total_force_N"][2])


def test_result_files(run):
    out, s, res = run
    for ct in ("triangle6", "quad9"):
        assert (out / f"deflection_{ct}.csv").stat().st_size > 100
        assert (out / f"deflection_{ct}.png").stat().st_size > 10000
        assert (out / f"belt_{ct}.xdmf").exists()
    assert (out / "dem" / "replay.in").exists() and (out / "dem" / "inputs" / "001_setup.in").exists()
    w = s["wall_time_s"]
    for phase in ("dem", "fe", "transfer", "io", "total"):
        assert w[phase] >= 0
    assert w["dem"] + w["fe"] <= w["total"]
    assert s["engines"]["dolfinx"] and s["engines"]["liggghts"]
    assert 0 < s["dem"]["timestep_over_rayleigh"] <= 0.2
    # Progress lines: phase, simulated time, ETA.
    assert "t_sim" in res.stderr and "ETA" in res.stderr


def test_broken_dem_input_keeps_results(tmp_path, cli):
    case = tmp_path / "case"
    case.mkdir()
    text = (CASE / "case.toml").read_text().replace("[dem]\n", '[dem]\nextra_commands = ["fix broken all no/such/style"]\n')
    (case / "case.toml").write_text(text)
    res = cli(case)
    assert res.returncode == 2, res.stderr[-4000:]
    assert "Traceback" not in res.stderr
    assert "ERROR" in res.stderr and "no/such/style" in res.stderr  # the LIGGGHTS log tail
    assert "001_setup.in" in res.stderr  # the input that failed
    out = case / "results"
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed" and "no/such/style" in s["error"]
    assert (out / "dem" / "inputs" / "001_setup.in").exists()
    assert list((out / "dem").glob("belt_000.stl"))


def test_a_killed_plate_run_resumes_in_its_second_element_type(tmp_path):
    """SIGKILL in the last iteration of the second element type (the first is done and its entry
    and deflection line live only in the checkpoint and the summary); --resume goes on in that
    type on its checkpointed wall. One serial LIGGGHTS rank repeats its trajectory from the
    restart, so round-off only (1e-9). The run's machinery is under test, not the validation: the
    small plate of conftest.MICRO_PLATE, its uninterrupted run the reference."""
    from conftest import killed_and_resumed, micro_plate_case

    case = micro_plate_case(tmp_path / "case")
    ref, _ = run_case_to(case, tmp_path / "reference")
    types = list(ref["element_types"])
    last = ref["element_types"][types[-1]]["iterations"]
    s = killed_and_resumed(case, tmp_path / "results", lambda d: d["scene"]["type_index"] == len(types) - 1
                           and d["loop"].iteration >= last, into=0.1)  # its last window: about 0.5 s
    assert s["status"] == "done" and s["resumed"][-1]["from_iteration"] == last
    assert list(s["element_types"]) == types
    for k, v in ref["metrics"].items():
        assert s["metrics"][k] == pytest.approx(v, rel=1e-9), k
    for ct in types:
        assert s["element_types"][ct]["w_max_dem_m"] == pytest.approx(ref["element_types"][ct]["w_max_dem_m"], rel=1e-9)
    assert all((tmp_path / "results" / f"deflection_{ct}.csv").is_file() for ct in types)  # the first type's, kept
