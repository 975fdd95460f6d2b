"""The pour is not the load (coupler/scenes/conveyor/load.py), with the real engines: the reduced
seed conveyor poured at 1.25 x its DIN 22101 capacity (30 deg surcharge) spills 2.6 % of its
particles over the edges when the skirts drop at the belt start (docs/stability.md, map 7).
That spill is the set-up's: the run is not refused for it, the running belt's bed is topped up,
and the run reports the load it actually carried, with a warning naming the shortfall.

The case is validated at the capacity and its cross-section raised afterwards, as the overload
map does (the check refuses a load above the capacity before any run)."""
import json

import pytest

from conftest import ROOT
from coupler.baselines import analytic
from coupler.case.case import load_case
from coupler.run import runner
from coupler.run.run_folder import RunFolder
from coupler.scenes.conveyor import load as conveyor_load

QUICK = ROOT / "cases" / "three_idlers_quick"


def test_an_overfull_pour_is_topped_up_and_the_load_carried_is_reported(tmp_path):
    text = (QUICK / "case.toml").read_text().replace('mode = "two-way"', 'mode = "one-way"')
    text = text.replace("max_iterations = 8", "max_iterations = 1")
    folder = tmp_path / "overfull"
    folder.mkdir()
    (folder / "case.toml").write_text(text + "\n[output]\nvtk = false\nplots = false\n")
    case = load_case(folder)
    b = case["belt"]
    cap = analytic.din_cross_section(b["width"], b["centre_roll"], b["troughing_angle_deg"], 30.0).A
    case = case.replace(bulk={"cross_section": 1.25 * cap})
    out = folder / "results"
    with RunFolder(out):
        runner._run(case, runner.preflight(case), out, quiet=True)
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "done"  # not refused for the pour's spill
    rec = s["load_carried"]
    asked = rec["asked_particles"]
    # the skirts' drop spilled some of the pour; the top-ups poured again over the running belt's bed
    assert rec["on_belt_after_start"] < conveyor_load.CARRIED * asked
    assert 1 <= len(rec["top_ups"]) <= conveyor_load.PASSES and all(p["poured"] > 0 for p in rec["top_ups"])
    assert rec["top_ups"][0]["on_belt_after"] > rec["on_belt_after_start"]
    # their DEM time is booked as the top-ups' own phase, steps as the passes asked (a pass: 2 falls of the region)
    ph = s["dem"]["timing"]["phases"]["top-ups"]
    assert ph["runs"] == len(rec["top_ups"]) and ph["steps"] > 0
    assert rec["on_belt"] == rec["top_ups"][-1]["on_belt_after"] == s["dem"]["particles_on_belt_at_start"]
    assert rec["fraction"] == pytest.approx(rec["on_belt"] / asked, rel=1e-12)
    # the load reported is the one carried: said in a warning when short of CARRIED, never silently
    short = [w for w in s["warnings"] if w.startswith("the running belt carries")]
    assert bool(short) == (rec["fraction"] < conveyor_load.CARRIED)
    # the loop judged the running belt only: what spilled before it is recorded, not refused
    h = s["history"][0]
    assert h["running_spill_fraction"] <= case["dem"]["spill_fraction_limit"]
