"""case.fidelity = 'auto': the keys a case leaves out are chosen from the scene's physics,
each with its reason; pinned keys are kept; 'fixed' keeps the documented behaviour."""
import json
import math
import re

import pytest

from adapters.interfaces import RAYLEIGH_LIMIT, rayleigh_time
from conftest import ROOT, module_run
from coupler.case.case import load_case
from coupler.errors import CaseError
from coupler.scenes.conveyor import fidelity as conveyor_fidelity
from coupler.case.schema import AUTO, Key, Section, validate

SEED = (ROOT / "cases" / "auto_seed" / "case.toml").read_text()


def write(tmp_path, text, name="c"):
    d = tmp_path / name
    d.mkdir()
    (d / "case.toml").write_text(text)
    return d


def with_keys(text, **keys):
    """The case text with `section.key = value` lines set (added under the section if absent)."""
    for dotted, value in keys.items():
        section, key = dotted.split("__")
        if re.search(rf"\n{key} = ", text):
            text = re.sub(rf"\n{key} = [^\n]*", f"\n{key} = {value}", text, count=1)
        else:
            text = text.replace(f"[{section}]\n", f"[{section}]\n{key} = {value}\n", 1)
    return text


def choices(case):
    return {c["key"]: c for c in case.fidelity["choices"]}


def test_schema_leaves_auto_keys_open_only_with_auto(tmp_path):
    sec = {"s": Section("", {"a": Key(float, "a", auto=True), "b": Key(float, "b", default=2.0, auto=True)})}
    got = validate("x.toml", {"s": {}}, sec, fidelity="auto")
    assert got["s"]["a"] is AUTO and got["s"]["b"] is AUTO
    assert validate("x.toml", {"s": {}}, sec | {"s": Section("", {"b": sec["s"].keys["b"]})}, "fixed")["s"]["b"] == 2.0
    with pytest.raises(CaseError) as err:
        validate("x.toml", {"s": {}}, sec, fidelity="fixed")
    assert "s.a" in str(err.value) and "fidelity" in str(err.value)


def test_seed_choices_and_their_reasons(tmp_path):
    case = load_case(write(tmp_path, SEED))
    ch = choices(case)
    b, m, d = case["belt"], case["bulk"], case["dem"]
    # every chosen key has a value in the case and a reason that names its source
    for key, c in ch.items():
        if c["value"] is not None:
            s, k = key.split(".")
            assert case[s][k] == c["value"] and c["reason"]
    assert m["radius"] == pytest.approx(0.1 * b["centre_roll"] / 2, abs=1e-4)
    t_r = rayleigh_time(m["radius"], m["density"], m["youngs_modulus"], m["poisson_ratio"])
    assert d["timestep"] <= RAYLEIGH_LIMIT * t_r  # the margin: chosen under the refusal limit
    assert d["timestep"] == pytest.approx(0.7 * RAYLEIGH_LIMIT * t_r, rel=0.1)
    # windows of one transit of the periodic cell (2 m at 2 m/s), 50 samples each
    assert d["average_time"] == pytest.approx(b["pitch"] * b["spans"] / b["speed"])
    assert d["sample_interval"] == pytest.approx(d["average_time"] / 50, rel=0.05)
    assert b["element_size"] == pytest.approx(min(b["pitch"] / 20, b["width"] / 16))
    # the idler layer is the bending length sqrt(D11 / N0), N0 = T / B
    from coupler.case.belt_section import section_from_case

    sec = section_from_case(case["belt_section"], b)
    assert b["idler_layer"] == pytest.approx(math.sqrt(sec.D11_neutral / (b["tension"] / b["width"])), rel=0.01)
    # the predicted 12.1 mm is 0.77 r: two-way (one-way was measured 5 % off there), coupled start-up
    assert case["coupling"]["mode"] == "two-way" and "radius" in ch["coupling.mode"]["reason"]
    assert case["coupling"]["startup"] == "coupled"
    assert case.fidelity["setting"] == "auto" and case.fidelity["pinned"] == []


def test_a_taut_belt_runs_one_way(tmp_path):
    # 60 kN: the predicted sag falls below 0.3 particle radius, where one-way is within 2 %
    case = load_case(write(tmp_path, with_keys(SEED, belt__tension="6.0e4")))
    from coupler.scenes.conveyor.model import build_model

    assert conveyor_fidelity.predicted_fe_sag(case, build_model) < 0.3 * case["bulk"]["radius"]
    assert case["coupling"]["mode"] == "one-way" and case["coupling"]["startup"] == "rigid"


def test_pinned_keys_are_kept_and_shown_beside_the_rule(tmp_path):
    case = load_case(write(tmp_path, with_keys(SEED, bulk__radius="0.012", coupling__mode='"two-way"')))
    assert case["bulk"]["radius"] == 0.012 and case["coupling"]["mode"] == "two-way"
    pinned = {c["key"]: c for c in case.fidelity["pinned"]}
    assert pinned["bulk.radius"]["rule"] == pytest.approx(0.0158, abs=1e-4)
    assert pinned["coupling.mode"]["value"] == "two-way"
    # the later rules see the pinned radius: the time step follows r = 12 mm
    m = case["bulk"]
    t_r = rayleigh_time(0.012, m["density"], m["youngs_modulus"], m["poisson_ratio"])
    assert case["dem"]["timestep"] == pytest.approx(0.7 * RAYLEIGH_LIMIT * t_r, rel=0.1)


def test_a_belt_past_the_linear_range_gets_the_nonlinear_shell_or_is_refused_before_the_run(tmp_path):
    # 1.5 m pitch at 1 kN: the run-time guard stopped this belt past 3.3 % of the pitch
    # (tests/test_conveyor.py); 'auto' now runs it with the nonlinear shell (its range 10 %), and
    # refuses it before the run where the case pins the linear one.
    text = with_keys(SEED, belt__pitch="1.5", belt__tension="1.0e3")
    case = load_case(write(tmp_path, text))
    assert case["belt"]["shell_model"] == "nonlinear"
    why = next(c["reason"] for c in case.fidelity["choices"] if c["key"] == "belt.shell_model")
    assert "linear shell's range" in why
    with pytest.raises(CaseError) as err:
        load_case(write(tmp_path, with_keys(text, belt__shell_model='"linear"'), "pinned"))
    msg = str(err.value)
    assert "belt.tension" in msg and "linear" in msg and "belt.shell_model = 'nonlinear'" in msg
    # 'fixed' runs it as written (the run-time guard stops it later): only the keys are missing
    with pytest.raises(CaseError) as err:
        load_case(write(tmp_path, with_keys(text, case__fidelity='"fixed"'), "f"))
    assert "required with case.fidelity = 'fixed'" in str(err.value)


def test_shipped_seed_cases_are_fixed_and_unchanged():
    for name in ("three_idlers_quick", "three_idlers"):
        case = load_case(ROOT / "cases" / name)
        assert case.fidelity == {"setting": "fixed", "choices": [], "pinned": []}
        assert case["dem"]["target_error"] is None and case["coupling"]["startup"] == "rigid"


@pytest.fixture(scope="module")
def auto_run(tmp_path_factory):
    return module_run(tmp_path_factory, ROOT / "cases" / "auto_seed", "auto_seed")


@pytest.mark.whole_machine  # its beds run side by side on both cores
def test_auto_run_records_its_choices(auto_run):
    out, s = auto_run
    assert s["status"] == "done"
    keys = {c["key"] for c in s["fidelity"]["choices"]}
    assert {"bulk.radius", "dem.timestep", "belt.element_size", "coupling.mode", "dem.target_error",
            "dem.beds", "dem.max_beds"} <= keys
    assert any(line.startswith("fidelity: coupling.mode") for line in s["checks"])
    target = next(c["value"] for c in s["fidelity"]["choices"] if c["key"] == "dem.target_error")
    longest = next(c["value"] for c in s["fidelity"]["choices"] if c["key"] == "dem.max_average_time")
    # independent beds, as many as the target needed: the growing says how it ended
    b = s["beds"]
    assert b["combined"] >= 2 and b["grown_by"] in ("target_error", "max_beds", "max_wall_hours")
    if b["grown_by"] == "target_error":
        assert b["rounds"][-1]["worst_relative_error"] <= target
    else:
        assert b["rounds"][-1]["worst_relative_error"] > target
    # every bed's windows ended on the chosen target error or at their longest, and its summary says which
    beds = sorted((out / "beds").glob("bed_*/summary.json"))
    assert len(beds) == b["combined"]
    for path in beds:
        bed = json.loads(path.read_text())
        window = bed["history"][-1]["window"]
        se, f = bed["bearing_loads_middle_station_se_N"], bed["bearing_loads_middle_station_N"]
        assert all(se[k] > 0 for k in ("Fr1a", "Fr2a"))
        if window["ended_by"] == "target_error":  # every output known to the target (1e-4: rounding)
            assert all(se[k] <= target * abs(f[k]) * 1.0001 for k in ("Fr1a", "Fr1b", "Fr2a", "Fr2b"))
            assert window["max_relative_error"] <= target
        else:  # the longest window ran out first, and the summary says what was not reached
            assert window["ended_by"] == "max_average_time"
            assert window["length_s"] >= 0.999 * longest and window["max_relative_error"] > target
    assert json.loads((out / "summary.json").read_text())["fidelity"]["setting"] == "auto"
    # the results folder holds the case as run, which loads with every chosen value
    used = load_case_file(out / "case_used.toml")
    assert used["bulk"]["radius"] == next(c["value"] for c in s["fidelity"]["choices"] if c["key"] == "bulk.radius")
    assert used["dem"]["beds"] == 2 and used["dem"]["max_beds"] == 8
    assert (out / "scene_oblique.png").is_file()  # the renderer reads the case as run


def load_case_file(path):
    import shutil
    import tempfile
    from pathlib import Path

    d = Path(tempfile.mkdtemp())
    shutil.copy(path, d / "case.toml")
    return load_case(d)


def test_case_used_repeats_the_run_settings(tmp_path):
    from coupler.case.case import used_case_text

    case = load_case(write(tmp_path, SEED))
    again = load_case(write(tmp_path, used_case_text(case), "again"))
    assert again.fidelity["setting"] == "fixed"
    # every key as the run used it: the derived ones (a construction's thickness, the executable) as derived
    as_run = {("belt", "thickness"): case.derived.belt_thickness, ("dem", "executable"): case.derived.executable}
    for s, sec in case.items():
        assert {k: as_run.get((s, k), v) for k, v in sec.items() if k != "fidelity"} == \
            {k: v for k, v in again[s].items() if k != "fidelity"}, s
    assert case["belt"]["thickness"] is None and again.derived.belt_thickness == case.derived.belt_thickness


def test_a_wrong_geometry_is_refused_before_the_rules_run(tmp_path):
    # a centre roll wider than the belt: the predicted-shape solve must not be where it fails
    with pytest.raises(CaseError) as err:
        load_case(write(tmp_path, with_keys(SEED, belt__centre_roll="0.79")))
    assert "belt.centre_roll" in str(err.value)


def test_resume_refuses_settings_chosen_differently(tmp_path):
    from coupler.run import runner
    from coupler.case.case import used_case_text
    from coupler.errors import UserError

    case = load_case(write(tmp_path, SEED))
    out = tmp_path / "results"
    out.mkdir()
    text = used_case_text(case)
    (out / "case_used.toml").write_text(text)
    runner._refuse_changed_choices(out, case)  # the same choices: resumable
    (out / "case_used.toml").write_text(text.replace('mode = "two-way"', 'mode = "one-way"'))
    with pytest.raises(UserError) as err:
        runner._refuse_changed_choices(out, case)
    assert "--fresh" in str(err.value) and "case_used.toml" in str(err.value)


@pytest.mark.parametrize("youngs", ["1.0e7", "5.0e7", "1.0e9"])
def test_no_preflight_line_holds_autos_own_choices_against_them(tmp_path, youngs):
    """The seed's scene with a soft, a medium and a stiff bulk: every pre-flight line of the case
    as auto chose it is information, none a warning or a note (before, dem.max_jump rounded up
    to 0.079 r kicked the 50 MPa bulk like 0.1504 r of the seed's, past the 0.15 r margin, and the
    default relax time auto kept was noted as shorter than the measured relaxation)."""
    from coupler.run import runner

    case = load_case(write(tmp_path, with_keys(SEED, bulk__youngs_modulus=youngs)))
    lines = runner.preflight(case)
    assert not [line for line in lines if line.lower().startswith(("warning", "note"))], lines


def test_relax_time_is_autos_choice_with_its_reason(tmp_path):
    from coupler.preflight import swap_limits
    from coupler.case.sections import DEM

    ch = choices(load_case(write(tmp_path, SEED)))
    # kept at the default while the steady-state test discards windows still relaxing
    assert ch["dem.relax_time"]["value"] == DEM.keys["relax_time"].default
    assert "steady-state test" in ch["dem.relax_time"]["reason"]
    # a user's relax time is the user's: the pre-flight still notes it
    pinned = load_case(write(tmp_path, SEED + "\n[dem]\nrelax_time = 0.01\n", "pinned"))
    p = pinned["bulk"]
    assert swap_limits.check(pinned, p).startswith("note: dem.relax_time = 0.01 s")
    # without the test nothing keeps a relaxing bed out of the average: auto waits the measured relaxation
    off = load_case(write(tmp_path, SEED + "\n[dem]\nsteady_wait_windows = 0\n", "off"))
    d, m = off["dem"], off["bulk"]
    need = swap_limits.relax_needed(swap_limits.equivalent_jump(d["max_jump"], m["youngs_modulus"], m["density"]),
                                    m["radius"])
    assert need <= d["relax_time"] < need + 0.01
    assert swap_limits.check(off, m) is None


def test_the_start_up_cost_is_quoted_from_the_benchmark_rows(tmp_path):
    import csv

    with open(ROOT / "docs" / "fidelity_geometries.csv", newline="") as fh:
        rows = {(r["geometry"], r["variant"]): float(r["wall_time_s"]) for r in csv.DictReader(fh)}
    ratios = [t / rows[(g, "auto one-way")] for (g, v), t in rows.items() if v == "auto"]
    assert len(ratios) == 4  # seed, wide, narrow, steep
    reason = choices(load_case(write(tmp_path, SEED)))["coupling.startup"]["reason"]
    assert f"two-way at {min(ratios):.2f}-{max(ratios):.2f} x the one-way wall time" in reason
