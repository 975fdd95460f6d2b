"""LIGGGHTS' time breakdown per run: the adapter's parser (adapters/liggghts_timing.py) on a real
log excerpt, and the coupler's summary of it per phase (coupler/run/dem_timing.py).

tests/data/liggghts_timing.log is cut from log.liggghts of a real run of cases/three_idlers_quick
(LIGGGHTS 3.8.0, 1 rank, 4311 particles): its first seven runs — settle, belt start, the window of
iteration 1, the particle snapshot's `run 0`, two staged swaps, the relax — each with the thermo
line before it."""
import pytest

from conftest import ROOT

from adapters.liggghts_timing import TimingReader, read_log
from coupler.run import dem_timing

LOG = (ROOT / "tests" / "data" / "liggghts_timing.log").read_text()
LABELS = ["settle", "belt start", "average", "check", "swap", "swap", "relax"]
# LIGGGHTS prints seconds and percentages with 6 significant digits (%g): the parts of a run add
# up to its loop time within 8 parts x 5e-6 of it, the shares to 100 % within 8 x 5e-4 percentage points.
SUM_REL, SHARE_PTS = 4e-5, 0.01


def _labelled():
    """The log fed as the adapter feeds it: each line with the label of its block and the steps
    done before the block."""
    reader, labels = TimingReader(), iter(LABELS)
    label, step = "", 0
    for line in LOG.splitlines():
        if line.startswith("Loop time"):
            label, step = next(labels), (reader.runs[-1].step_after if reader.runs else 0)
        reader.feed(line, label, step)
    return reader.runs


def test_every_run_of_the_log_is_read_with_its_parts():
    runs = read_log(LOG)
    assert [r.steps for r in runs] == [2500, 5000, 1250, 0, 125, 125, 500]
    assert all(r.atoms == 4311 and r.ranks == 1 for r in runs)
    assert runs[0].loop_s == 3.78239
    assert runs[0].seconds == {"pair": 1.62288, "neigh": 0.422793, "comm": 0.0157547, "output": 0.00130189,
                               "other": 1.71966}
    for r in runs:
        assert sum(r.seconds.values()) == pytest.approx(r.loop_s, rel=SUM_REL)
    assert [r.step_after for r in runs] == [2500, 7500, 8750, 8750, 8875, 9000, 9500]


def test_a_run_cut_before_its_last_part_line_is_not_recorded():
    cut = LOG[:LOG.index("Other time (%) = 1.71966")]
    assert read_log(cut) == []


def test_the_runs_are_grouped_by_what_the_coupler_was_doing():
    runs = _labelled()
    assert [r.label for r in runs] == LABELS
    t = dem_timing.summarise(runs, timestep=2e-4, history=[{"sim_time_s": 1.75}], engine_wall_s=30.0)
    ph = t["phases"]
    assert list(ph) == ["settle", "start-up", "windows", "relax+swaps", "snapshots"]
    assert ph["relax+swaps"]["runs"] == 3 and ph["relax+swaps"]["steps"] == 750
    assert ph["settle"]["particle_steps_per_s_per_rank"] == pytest.approx(4311 * 2500 / 3.78239, rel=1e-6)
    assert ph["windows"]["share_pct"]["output"] == pytest.approx(7.21975, abs=1e-3)  # the window's dumps
    for group in (*ph.values(), t["total"]):
        if group["loop_s"] > 1e-3:  # the snapshot's run 0 lasts 0.3 us
            assert sum(group["share_pct"].values()) == pytest.approx(100.0, abs=SHARE_PTS)
    total = t["total"]
    assert total["runs"] == 7 and total["steps"] == 9500
    assert total["loop_s"] == pytest.approx(sum(r.loop_s for r in runs), abs=1e-4)
    assert total["outside_loops_s"] == pytest.approx(30.0 - total["loop_s"], abs=1e-3)
    # the window ends at step 8750 = 1.75 s: iteration 1's
    assert [r.get("iteration") for r in t["runs"] if r["phase"] == "windows"] == [1]
    assert t["windows_loop_s_per_iteration"] == [{"iteration": 1, "loop_s": 6.2785}]


def test_the_progress_line():
    t = dem_timing.summarise(_labelled(), engine_wall_s=30.0)
    said = dem_timing.line(t)
    assert said.startswith("DEM: 24 s loop (+6 s outside the loops), pair 40 %, neigh 11 %, other 46 %, ")
    assert "1.7e6 particle-steps/s/rank over 7 runs" in said


@pytest.mark.parametrize("label, phase", [("settle", "settle"), ("belt start", "start-up"), ("startup", "start-up"),
                                          ("average", "windows"), ("contacts", "windows"), ("relax", "relax+swaps"),
                                          ("swap", "relax+swaps"), ("quad9 swap", "relax+swaps"),
                                          ("top up", "top-ups"), ("final", "snapshots"), ("settled", "snapshots")])
def test_labels_of_the_scenes_and_the_loop(label, phase):
    assert dem_timing.phase_of(label) == phase
