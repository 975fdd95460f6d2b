"""A conveyor's route by the design code (coupler/route/, coupler/baselines/din22101_*.py): a published
DIN 22101 flight calculation reproduced to 0.5 %, route.toml's errors as one paragraph, the loop's
tension balance, and `coupler route` on the shipped route."""
import csv
import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from coupler.baselines import din22101_resistances as din
from coupler.errors import CaseError
from coupler.route.answer import summary
from coupler.route.design import design
from coupler.route.load import load_route

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "tests" / "data" / "route_din_example.toml"


def _route_dir(tmp_path, text=None):
    d = tmp_path / "route"
    d.mkdir(exist_ok=True)
    (d / "route.toml").write_text(EXAMPLE.read_text() if text is None else text)
    return d


@pytest.fixture(scope="module")
def example(tmp_path_factory):
    return summary(design(load_route(_route_dir(tmp_path_factory.mktemp("ex")))))


# The example's figures as its source prints them [N, W]: F_H, the loading point's acceleration and skirts,
# F_N with the 720 N wrap given, F_S (skirts beyond 1221 N + cleaners 691 N), F_U, the power at the drive
# pulley, the sag limits' tensions; quoted in kN to three figures: 5.14, 3.07, 2.39, 6.18, 1.91, 13.23,
# 63.5 kW, 22.0 and 3.0 (3024 N: 0.8 % from the rounded 3.0, its last digit's half is 1.7 %).
FIGURES = {"F_H": 5142.73, "acceleration": 3066.7, "skirts": 2390.38, "F_N": 6177.05, "F_S": 1912.54,
           "F_U": 13232.32, "P": 63.52e3, "T_min_carry": 22005.0, "T_min_return": 3024.0}
QUOTED = {"F_H": (5.14e3, 5), "acceleration": (3.07e3, 5), "skirts": (2.39e3, 5), "F_N": (6.18e3, 5),
          "F_S": (1.91e3, 5), "F_U": (13.23e3, 5), "P": (63.5e3, 50), "T_min_carry": (22.0e3, 50),
          "T_min_return": (3.0e3, 50)}  # value, half its last digit


def test_the_din_example_within_half_a_percent(example):
    d = example["din22101"]
    got = {"F_H": d["F_H_N"], "acceleration": d["F_N_terms_N"]["acceleration at the loading point"],
           "skirts": d["F_N_terms_N"]["skirts in the acceleration zone"], "F_N": d["F_N_N"], "F_S": d["F_S_N"],
           "F_U": d["peripheral_force_N"], "P": d["power_at_drive_pulley_W"],
           "T_min_carry": example["minimum_tension_N"]["carrying"],
           "T_min_return": example["minimum_tension_N"]["return"]}
    off = {k: got[k] / v - 1.0 for k, v in FIGURES.items()}
    assert all(abs(e) < 0.005 for e in off.values()), off
    rounded = {k: got[k] - v for k, (v, half) in QUOTED.items() if abs(got[k] - v) > half}
    assert not rounded, rounded
    assert d["F_St_N"] == pytest.approx(0.0, abs=1e-9)
    assert example["masses_kg_per_m"]["q_G"] == pytest.approx(133.1, rel=1e-3)
    assert example["masses_kg_per_m"]["q_RO"] == pytest.approx(12.92, rel=1e-3)


def test_the_loop_balances_and_the_take_up_keeps_the_limits(example):
    d = example["din22101"]
    assert d["tight_side_N"] - d["slack_side_N"] == pytest.approx(d["peripheral_force_N"], rel=1e-12)
    assert d["lowest_tension_N"]["carrying"] == pytest.approx(example["minimum_tension_N"]["carrying"], rel=1e-12)
    assert d["lowest_tension_N"]["return"] >= example["minimum_tension_N"]["return"]
    assert d["take_up_force_N"] == pytest.approx(2 * 22005.08, rel=1e-5)  # the tail take-up: twice the tail tension
    assert not d["sag_limit_passed"]


def test_single_formulas():
    assert din.acceleration_length(4.8, 0.0, 0.5) == pytest.approx(4.8 ** 2 / (2 * 9.81 * 0.5))
    assert din.coefficient_c(80.0) == 1.92 and din.coefficient_c(5000.0) == 1.03
    assert din.coefficient_c(250.0) == pytest.approx(1.38)
    assert din.tilt_factor(37.5) == pytest.approx(0.45)
    assert din.transmission_slack_tension(1000.0, 0.35, 180.0) == pytest.approx(1000.0 / (math.exp(0.35 * math.pi) - 1))
    with pytest.raises(ValueError):
        din.coefficient_c(50.0)


def test_a_given_take_up_force_shows_where_the_sag_limit_is_passed(tmp_path):
    text = EXAMPLE.read_text().replace("[special]", "[take_up]\nforce = 30000.0\n\n[special]")
    s = summary(design(load_route(_route_dir(tmp_path, text))))
    d = s["din22101"]
    assert d["take_up_force_N"] == pytest.approx(30000.0) and d["take_up_governed_by"] == "the take-up force given"
    assert [p["strand"] for p in d["sag_limit_passed"]] == ["carrying"]


@pytest.mark.parametrize("edit, key", [
    (("mass_per_length = 16.44", "mass_per_length = 16.44\nmass_per_area = 13.7"), "belt.mass_per_area"),
    (("capacity_t_per_h = 2300.0", ""), "bulk.capacity_t_per_h"),
    (("length = 143.0", "length = 143.0\nlift = 150.0"), "flights[0].lift"),
    (("[[flights]]\nlength = 143.0", ""), "flights"),
    (("skirt_length = 4.8", "skirt_length = 4.8\nposition = 200.0"), "loading.position"),
    (("cleaner_pressure = 3.0e4", ""), "special.cleaner_pressure"),
    (("speed = 4.8", "speed = -1.0"), "belt.speed"),
    (("f = 0.02", "f = 0.02\nsecondary = \"coefficient\"\nwarp = 1"), "resistances.warp"),
])
def test_route_errors_name_the_file_and_the_key(tmp_path, edit, key):
    text = EXAMPLE.read_text().replace(*edit)
    with pytest.raises(CaseError) as err:
        load_route(_route_dir(tmp_path, text))
    assert err.value.key == key and "route.toml" in str(err.value) and "Allowed" in str(err.value)


def test_coupler_route_writes_the_answer_of_the_shipped_route(tmp_path):
    src = ROOT / "cases" / "route_overland"
    shutil.copy(src / "route.toml", tmp_path / "route.toml")
    # the design code alone (its [cells] are tests/test_route_coupled.py's)
    res = subprocess.run([sys.executable, "-m", "coupler", "route", str(tmp_path), "--design-only"],
                         capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert res.returncode == 0, res.stderr
    out = tmp_path / "results"
    s = json.loads((out / "summary.json").read_text())
    d = s["din22101"]
    assert s["length_m"] == 500.0 and s["lift_m"] == pytest.approx(15.0)
    # F_St is the load's lift alone: the belt's gradient cancels round the loop
    assert d["F_St_N"] == pytest.approx(s["masses_kg_per_m"]["q_G"] * 9.81 * 15.0, rel=1e-9)
    assert s["cema"]["peripheral_force_N"] > 0 and (out / "route.png").stat().st_size > 1000
    with open(out / "route.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert {r["strand"] for r in rows} == {"carrying", "return"} and len(rows) > 80
    bad = subprocess.run([sys.executable, "-m", "coupler", "route", str(tmp_path / "nope")], capture_output=True,
                         text=True, cwd=ROOT, timeout=60)
    assert bad.returncode == 2 and "ROUTE_DIR" in bad.stderr and "Traceback" not in bad.stderr
