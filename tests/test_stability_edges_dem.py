"""The DEM's edges of the stability envelope, at the edge, without running the engines: the
time-step limit (adapters/interfaces.py RAYLEIGH_LIMIT, measured by benchmarks/stability/
timestep.py), one mesh swap's kick and relaxation (coupler/preflight/swap_limits.py and dem.max_jump's
maximum, benchmarks/stability/swaps.py), and the linear shell's sag range (coupler/scenes/
conveyor/model.py LINEAR_SAG_RATIO, charted by benchmarks/stability/linear_shell.py). The committed
constants must be the ones the maps measured (docs/stability/*_limit.json)."""
import csv
import json
import re
import shutil

import pytest

from adapters.interfaces import RAYLEIGH_LIMIT, rayleigh_time
from conftest import ROOT
from coupler.run import runner
from coupler.preflight import swap_limits
from coupler.case.case import load_case
from coupler.errors import CaseError
from coupler.case.sections import DEM

PLATE = ROOT / "cases" / "beam_validation_quick"
BELT = ROOT / "cases" / "three_idlers_quick"
LIMITS = ROOT / "docs" / "stability"


def _limit(name):
    return json.loads((LIMITS / f"{name}_limit.json").read_text())


def _rayleigh(case):
    p = runner._scene(case).particles(case)
    return rayleigh_time(p["radius"], p["density"], p["youngs_modulus"], p["poisson_ratio"])


# --- time step ------------------------------------------------------------------------------

def test_the_rayleigh_limit_is_the_measured_one():
    edge = _limit("timestep")
    assert RAYLEIGH_LIMIT == pytest.approx(edge["rayleigh_limit"], rel=1e-12)
    assert edge["rayleigh_limit"] == pytest.approx(edge["safety_margin"] * edge["first_symptom_dt_over_rayleigh"])
    # the margin is real: the last clean ratio lies above the limit
    assert edge["last_clean_dt_over_rayleigh"] > RAYLEIGH_LIMIT
    doc = DEM.keys["timestep"].doc
    assert f"{100 * RAYLEIGH_LIMIT:g} %" in doc and "benchmarks/stability/timestep.py" in doc


@pytest.mark.parametrize("factor", [1.001, 0.999])
def test_a_time_step_at_the_limit_is_refused_just_above_and_passes_just_below(factor):
    case = load_case(PLATE)
    t_r = _rayleigh(case)
    case = case.replace(dem={"timestep": factor * RAYLEIGH_LIMIT * t_r})
    if factor > 1:
        with pytest.raises(CaseError) as exc:
            runner.preflight(case)
        msg = str(exc.value)
        # the key, the limit (as a factor and in seconds) and where the number comes from
        assert "dem.timestep" in msg and f"at most {RAYLEIGH_LIMIT:g} x the Rayleigh time" in msg
        assert f"{RAYLEIGH_LIMIT * t_r:.3g} s" in msg and "benchmarks/stability/timestep.py" in msg
    else:
        lines = runner.preflight(case)
        assert any(f"{100 * factor * RAYLEIGH_LIMIT:.1f} % of the Rayleigh time" in x for x in lines)


def test_the_command_line_refuses_a_time_step_just_above_the_limit(tmp_path, cli):
    folder = tmp_path / "case"
    shutil.copytree(PLATE, folder, ignore=shutil.ignore_patterns("results"))
    t_r = _rayleigh(load_case(folder))
    text = (folder / "case.toml").read_text()
    (folder / "case.toml").write_text(re.sub(r"\ntimestep = \S+", f"\ntimestep = {1.01 * RAYLEIGH_LIMIT * t_r:.6e}",
                                             text, count=1))
    res = cli("check", folder)
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert "dem.timestep" in res.stderr and f"{RAYLEIGH_LIMIT:g} x the Rayleigh time" in res.stderr


def test_every_shipped_case_is_inside_the_time_step_limit():
    for folder in sorted((ROOT / "cases").glob("*/case.toml")):
        case = load_case(folder.parent)
        assert case["dem"]["timestep"] <= RAYLEIGH_LIMIT * _rayleigh(case), folder


# --- mesh swaps -----------------------------------------------------------------------------

def test_the_swap_constants_are_the_measured_ones():
    edge = _limit("swaps")
    assert swap_limits.LOSING_JUMP == edge["first_jump_losing_particles_r"]
    assert swap_limits.MAX_JUMP == pytest.approx(edge["safety_margin"] * edge["first_jump_losing_particles_r"])
    assert swap_limits.RECORD_S == edge["record_s"]
    measured = [(j, t) for j, t in edge["relax_s"] if t is not None]
    assert [list(x) for x in swap_limits.RELAX_S] == [list(x) for x in measured]
    seed = edge["seed_bulk"]
    assert (swap_limits.SEED_RADIUS, swap_limits.SEED_YOUNGS, swap_limits.SEED_DENSITY) == (
        seed["radius_m"], seed["youngs_modulus_Pa"], seed["density_kg_m3"])
    # the key's hard maximum stays below the jump that lost particles from the softest bulk
    assert edge["last_jump_without_loss_r"] <= DEM.keys["max_jump"].max < swap_limits.LOSING_JUMP


def test_the_equivalent_jump_is_conservative_for_the_stiffer_bulk_measured():
    """The map's E = 50 MPa runs against the seed bulk's curve at their equivalent jump: particles
    were lost exactly where the equivalent jump reaches the seed's losing jump, and the measured
    relaxation never exceeds the one the check asks for."""
    with open(LIMITS / "swaps.csv", newline="") as fh:
        rows = [r for r in csv.DictReader(fh)
                if r["kind"] == "lift" and float(r["youngs_modulus"]) != swap_limits.SEED_YOUNGS]
    assert len(rows) >= 3
    for r in rows:
        j_eq = swap_limits.equivalent_jump(float(r["jump_r"]), float(r["youngs_modulus"]), swap_limits.SEED_DENSITY)
        assert (int(float(r["lost"])) > 0) == (j_eq >= swap_limits.LOSING_JUMP), r
        need = swap_limits.relax_needed(j_eq, swap_limits.SEED_RADIUS)
        if r["relax_time_s"]:
            assert need is None or need >= float(r["relax_time_s"]), r


def _swap_case(mode="two-way"):
    case = load_case(BELT).replace(coupling={"mode": mode})
    return case, runner._scene(case).particles(case)


@pytest.mark.parametrize("factor", [1.001, 0.999])
def test_max_jump_warns_just_past_the_measured_margin_naming_the_key(factor):
    case, p = _swap_case()
    scale = swap_limits.equivalent_jump(1.0, p["youngs_modulus"], p["density"])
    case = case.replace(dem={"max_jump": factor * swap_limits.MAX_JUMP / scale,
                             "relax_time": 10.0})  # only the kick is judged here
    said = swap_limits.check(case, p)
    if factor > 1:
        assert said.startswith("WARNING: ") and "dem.max_jump" in said and f"{swap_limits.MAX_JUMP:g} r" in said
        assert "benchmarks/stability/swaps.py" in said
    else:
        assert said is None


@pytest.mark.parametrize("factor", [0.999, 1.001])
def test_relax_time_warns_just_below_the_measured_relaxation_naming_the_key(factor):
    case, p = _swap_case()
    case = case.replace(dem={"max_jump": 0.1})
    need = swap_limits.relax_needed(swap_limits.equivalent_jump(0.1, p["youngs_modulus"], p["density"]), p["radius"])
    # three_idlers_quick is the seed's bulk: 0.1 r is a measured point, 0.32 s
    assert need == pytest.approx(dict(swap_limits.RELAX_S)[0.1], rel=1e-9)
    # the steadiness test discards relaxing windows: a note
    noted = swap_limits.check(case.replace(dem={"relax_time": factor * need, "steady_wait_windows": 2}), p)
    # nothing else keeps a relaxing bed out of the average
    case = case.replace(dem={"relax_time": factor * need, "steady_wait_windows": 0})
    said = swap_limits.check(case, p)
    if factor < 1:
        assert said.startswith("WARNING: ") and "dem.relax_time" in said and f"{need:.2g} s" in said
        assert "kicks this bulk" not in said  # 0.1 r of the seed's bulk is inside the kick's margin
        assert noted.startswith("note: ") and "dem.relax_time" in noted and "steady_wait_windows = 2" in noted
    else:
        assert said is None and noted is None
    # and the run's pre-flight reports it (the check is wired in)
    lines = runner.preflight(case)
    assert any(x == said for x in lines) if said else not any("dem.relax_time" in x for x in lines)


def test_beyond_the_measured_jumps_the_relaxation_is_unknown_and_warned_about():
    case, p = _swap_case()
    # the key's maximum; three_idlers_quick is the seed's bulk: j_eq = 0.25
    case = case.replace(dem={"max_jump": 0.25, "relax_time": 100.0})
    j_eq = swap_limits.equivalent_jump(0.25, p["youngs_modulus"], p["density"])
    assert swap_limits.relax_needed(j_eq, p["radius"]) is not None  # 0.25 < 0.3: still measured
    assert swap_limits.relax_needed(0.31, p["radius"]) is None
    # larger particles than the seed's relax longer (the sqrt(r) scaling above r_seed), never shorter
    assert swap_limits.relax_needed(0.1, 4 * swap_limits.SEED_RADIUS) == pytest.approx(
        2 * swap_limits.relax_needed(0.1, swap_limits.SEED_RADIUS))
    assert swap_limits.relax_needed(0.1, swap_limits.SEED_RADIUS / 4) == swap_limits.relax_needed(
        0.1, swap_limits.SEED_RADIUS)


def test_a_one_way_case_never_swaps_and_is_not_warned():
    case, p = _swap_case("one-way")
    assert swap_limits.check(case.replace(dem={"relax_time": 1e-3}), p) is None


def test_max_jump_past_the_keys_maximum_is_refused(tmp_path):
    folder = tmp_path / "case"
    shutil.copytree(BELT, folder, ignore=shutil.ignore_patterns("results"))
    text = (folder / "case.toml").read_text()
    top = DEM.keys["max_jump"].max
    (folder / "case.toml").write_text(re.sub(r"\nmax_jump = [^\s#]+", f"\nmax_jump = {1.01 * top:g}", text, count=1))
    with pytest.raises(CaseError, match=rf"dem\.max_jump.*<= {top:g}"):
        load_case(folder)


# --- linear shell ---------------------------------------------------------------------------

def test_the_enforced_sag_ratio_is_the_charted_one():
    from coupler.scenes.conveyor.model import LINEAR_SAG_RATIO

    edge = _limit("linear_shell")
    assert LINEAR_SAG_RATIO == pytest.approx(edge["closed_idler_sag_ratio"], abs=1e-5)
    # the FE strip (linear vs geometrically nonlinear shell) lands on its closed form: the
    # closed forms the tool enforces are what the FE models do
    assert edge["fe_strip_sag_ratio"] == pytest.approx(edge["closed_dead_end_sag_ratio"], abs=5e-4)
    assert edge["worst_fe_nonlinear_vs_exact"] < 1e-3  # the nonlinear shell is the exact answer
    # the enforced case is the strictest of the three
    assert LINEAR_SAG_RATIO < edge["fe_strip_sag_ratio"] < edge["closed_mid_sag_ratio"]
