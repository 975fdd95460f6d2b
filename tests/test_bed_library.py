"""The bed library (coupler/run/bed_library.py) and the conveyor's use of it
(coupler/scenes/conveyor/beds.py): the key, atomic entries, broken entries, switching it off
(small fakes); one real LIGGGHTS + DOLFINx case run twice, the second from the library.
Every test names its own library folder: tests/conftest.py switches the user's off."""
import hashlib
import json
import os
from pathlib import Path

import numpy as np
import pytest

from adapters.interfaces import DemCheckpoint
from coupler.case.case import load_case
from coupler.case.sections import is_prime
from coupler.run import bed_library as bl
from coupler.scenes.conveyor import dem as conveyor_dem
from coupler.scenes.conveyor import beds as cb

ROOT = Path(__file__).resolve().parents[1]
QUICK = ROOT / "cases" / "three_idlers_quick" / "case.toml"


class Wall:
    def __init__(self, z=0.0):
        self.vertices = np.array([[[0, 0, z], [1, 0, z], [0, 1, z]], [[1, 0, z], [1, 1, z], [0, 1, z]]], float)


def _case(tmp_path, edits=(), name="c"):
    text = QUICK.read_text()
    for old, new in edits:
        assert text.count(old) == 1, old
        text = text.replace(old, new)
    folder = tmp_path / name
    k = 0
    while folder.exists():  # the same case again: a folder of its own
        k += 1
        folder = tmp_path / f"{name}-{k}"
    folder.mkdir()
    (folder / "case.toml").write_text(text)
    return load_case(folder)


def _key(case, wall=None, coupled=False):
    scene = conveyor_dem.dem_scene(case, conveyor_dem.particle_count(case))
    stage = cb.SETTLED if coupled else cb.BELT_STARTED
    return bl.family_key(cb.description(case, scene, wall or Wall(), stage, "3.8.0"))


def test_the_key_changes_with_what_makes_the_bed_and_with_nothing_else(tmp_path):
    base = _case(tmp_path)
    k0 = _key(base)
    same = {  # the coupling, the output, the belt's stiffness and tension do not make the bed
        "tension": [("tension = 10.0e3 ", "tension = 12.0e3 ")],
        "coupling": [("max_iterations = 8", "max_iterations = 3"), ('relaxation = "aitken"', 'relaxation = "constant"')],
        "windows": [("average_time = 0.25 ", "average_time = 0.5 "), ("max_jump = 0.15 ", "max_jump = 0.1 ")],
        "output": [("[coupling]", "[output]\nplots = false\n\n[coupling]")],
        "seed": [("[bulk]\n", "[bulk]\nseed = 1000003\n")],
    }
    differ = {  # the bulk, the DEM's bed settings, the trough and the belt speed do
        "radius": [("radius = 0.016 ", "radius = 0.017 ")],
        "friction": [("\nfriction = 0.6 ", "\nfriction = 0.5 ")],
        "cross_section": [("cross_section = 0.07 ", "cross_section = 0.06 ")],
        "timestep": [("timestep = 2.0e-4", "timestep = 1.5e-4")],
        "settle_time": [("settle_time = 0.5 ", "settle_time = 0.6 ")],
        "accelerate_time": [("accelerate_time = 1.0 ", "accelerate_time = 1.2 ")],
        "speed": [("speed = 2.0 ", "speed = 2.5 ")],
        "width": [("width = 0.8 ", "width = 0.9 ")],
        "troughing": [("troughing_angle_deg = 30.0", "troughing_angle_deg = 35.0")],
        "extra": [("[dem]\n", '[dem]\nextra_commands = ["neigh_modify every 1"]\n')],
    }
    for name, edits in same.items():
        assert _key(_case(tmp_path, edits, name)) == k0, name
    for name, edits in differ.items():
        assert _key(_case(tmp_path, edits, name)) != k0, name
    # the wall the engine gets (geometry, thickness, mesh, facet split): its facets are hashed
    assert _key(base, Wall(z=0.001)) != k0
    # a settled bed on the resting belt does not know the belt speed or the start-up time
    k_settled = _key(base, coupled=True)
    assert k_settled != k0
    for name in ("speed", "accelerate_time"):
        assert _key(_case(tmp_path, differ[name], name + "_s"), coupled=True) == k_settled, name


def _library(tmp_path, what=None):
    return bl.BedLibrary(tmp_path / "lib", what or {"bulk": 1})


def _restart(tmp_path, data=b"restart bytes " * 100):
    p = tmp_path / "x.restart"
    p.write_bytes(data)
    return p


def test_an_entry_round_trips_per_seed_and_a_broken_one_is_a_miss(tmp_path):
    lib = _library(tmp_path)
    assert lib.find(10007) is None and lib.parents() == []
    e = lib.store(10007, _restart(tmp_path), {"made_by": "pour", "particles": 12})
    assert e is not None and lib.find(10007).meta["particles"] == 12 and lib.find(10009) is None
    assert json.loads((e.folder / bl.META).read_text())["seed"] == 10007
    # another description: another family folder, no entry
    assert _library(tmp_path, {"bulk": 2}).find(10007) is None
    # a changed restart (a truncated copy, another file) does not match its checksum: a miss, noted
    e.restart.write_bytes(b"restart bytes")
    lib2 = _library(tmp_path)
    assert lib2.find(10007) is None and "damaged" in lib2.notes[0]
    # ... and the next store replaces it
    assert lib2.store(10007, _restart(tmp_path), {"made_by": "pour"}) is not None
    assert _library(tmp_path).find(10007) is not None
    # a JSON cut short, or missing: a miss, never an exception
    (e.folder / bl.META).write_text('{"format": 1, "se')
    assert _library(tmp_path).find(10007) is None
    (e.folder / bl.META).unlink()
    assert _library(tmp_path).find(10007) is None


def test_writes_are_atomic_and_the_first_of_two_writers_is_kept(tmp_path):
    lib = _library(tmp_path)
    # what a writer has in its temporary folder is not an entry for anyone
    half = lib.folder / ".tmp-seed-10007-1-abc"
    half.mkdir(parents=True)
    (half / bl.RESTART).write_bytes(b"half")
    assert lib.find(10007) is None and lib.parents() == []
    first = lib.store(10007, _restart(tmp_path, b"first"), {"made_by": "pour"})
    assert first is not None
    assert lib.store(10007, _restart(tmp_path, b"second"), {"made_by": "pour"}) is None  # theirs is kept
    assert lib.find(10007).restart.read_bytes() == b"first"
    assert not [p for p in lib.folder.iterdir() if p.name.startswith(".tmp") and p != half]  # none left over


def test_an_unwritable_library_costs_a_note_not_the_run(tmp_path):
    (tmp_path / "lib").write_text("a file where the folder should be")
    lib = _library(tmp_path)
    assert lib.find(10007) is None and lib.parents() == []
    assert lib.store(10007, _restart(tmp_path), {"made_by": "pour"}) is None
    assert "could not be written" in lib.notes[-1]


def test_the_parents_of_a_remix_are_the_poured_entries(tmp_path):
    lib = _library(tmp_path)
    for seed, how in ((10007, "pour"), (10009, "remix of x/seed-10007"), (10037, "pour")):
        lib.store(seed, _restart(tmp_path), {"made_by": how})
    assert [e.seed for e in lib.parents()] == [10007, 10037]
    assert lib.parent_for(20011).seed in (10007, 10037) and lib.parent_for(20011) == lib.parent_for(20011)


def test_where_the_library_is_and_how_to_switch_it_off(tmp_path):
    env = {"HOME": "/home/u"}
    assert bl.resolve_root(None, env) == Path("/home/u/.cache/coupler/beds")
    assert bl.resolve_root(None, {**env, "XDG_CACHE_HOME": "/x"}) == Path("/x/coupler/beds")
    assert bl.resolve_root(None, {**env, bl.ENV: "/y"}) == Path("/y")
    assert bl.resolve_root(None, {**env, bl.ENV: "off"}) is None
    assert bl.resolve_root("off", env) is None and bl.resolve_root("/z", {**env, bl.ENV: "off"}) == Path("/z")
    # the test suite's own runs read no library (tests/conftest.py)
    assert os.environ[bl.ENV] == "off"


def _source(tmp_path, mode, cache, seed=None):
    edits = [("[dem]\n", f'[dem]\nbed_library = "{mode}"\nbed_cache = "{cache}"\n')]
    if seed:
        edits.append(("[bulk]\n", f"[bulk]\nseed = {seed}\n"))
    case = _case(tmp_path, edits, f"{mode}-{seed}")
    scene = conveyor_dem.dem_scene(case, conveyor_dem.particle_count(case))
    return cb.BedSource(case, scene, Wall(), False, "3.8.0")


def test_a_bed_source_pours_reads_or_remixes(tmp_path):
    cache = tmp_path / "beds"
    off = _source(tmp_path, "off", cache)
    assert off.lib is None and off.source is None and off.record() == {"bed": "poured",
                                                                       "library": "off (dem.bed_library)"}
    first = _source(tmp_path, "exact", cache)
    assert first.source is None and first.how == "poured"
    ck = DemCheckpoint(str(_restart(tmp_path)), {"step": 7500, "inserted": 10, "atoms": 9, "temporary_walls": False,
                                                "n_walls": 3, "n_blocks": 9})
    first.keep(ck, {"particles_inserted": 10})
    assert first.record()["stored"] is None  # kept aside until the run ends well
    rec = first.store("3.8.0")
    assert rec["stored"].endswith("seed-15485863") and not Path(first.kept[0]).exists()
    again = _source(tmp_path, "exact", cache)
    assert again.how == "library" and again.checkpoint().engine_state == {
        "step": 7500, "inserted": 10, "atoms": 9, "temporary_walls": False, "n_walls": 0, "n_blocks": 0}
    assert again.dem_summary() == {"particles_inserted": 10}
    # another seed: 'exact' pours, 'remix' starts from the poured entry
    assert _source(tmp_path, "exact", cache, seed=1000003).how == "poured"
    rm = _source(tmp_path, "remix", cache, seed=1000003)
    assert rm.how == "remixed" and rm.parent.seed == 15485863


def test_a_remix_is_fixed_by_its_seed(tmp_path):
    case = _case(tmp_path)
    scene = conveyor_dem.dem_scene(case, conveyor_dem.particle_count(case))
    a, b = cb.remix_plan(1000003, scene), cb.remix_plan(1000033, scene)
    assert a == cb.remix_plan(1000003, scene) and a["shift_m"] != b["shift_m"]
    length = scene.box[0, 1] - scene.box[0, 0]
    assert 0.0 <= a["shift_m"][0] < length and a["shift_m"][1:] == [0.0, 0.0]  # along the periodic axis only
    assert all(is_prime(s) and 10000 < s <= 900_000_000 for s in a["seeds"]) and len(set(a["seeds"])) == len(a["seeds"])
    r = scene.material.radius
    assert a["kick_sd_m_s"] == pytest.approx(cb.REMIX_KICK * np.sqrt(9.81 * 2 * r), rel=1e-3)


def _quick_case(tmp_path, edits):
    """The small conveyor (conftest.MICRO_CONVEYOR) with `edits`, no VTK or plots, its library in
    tmp_path/beds: the case folder."""
    from conftest import micro_conveyor_case

    return micro_conveyor_case(tmp_path / "case", [*edits, ("[dem]\n", f'[dem]\nbed_cache = "{tmp_path / "beds"}"\n')])


def _run(cli, case, out):
    res = cli(case, "--out", out, "--quiet")
    assert res.returncode == 0, res.stderr[-3000:]
    return json.loads((out / "summary.json").read_text())


def _same_answer(a, b):
    """Round-off only (see the tests' docstrings): one LIGGGHTS rank is deterministic."""
    for key in ("bearing_loads_middle_station_N", "metrics"):
        for name in ("Fr1a", "Fr1b", "Fr2a", "Fr2b", "Fr3a", "Fr3b", "sag_mid_span_m"):
            if name in a[key]:
                assert b[key][name] == pytest.approx(a[key][name], rel=1e-9, abs=1e-12), name


def test_a_second_run_reads_its_bed_from_the_library_and_repeats_the_answer(tmp_path, cli):
    """The small conveyor (one-way: one window after its short settle and belt start, no VTK or
    plots) run twice into a library of its own, then a third time after its entry was replaced by
    a file the engine cannot read.
    Tolerance: the restart holds the whole DEM state (positions, velocities, contact histories,
    step counter) and one LIGGGHTS rank is deterministic, so the second run repeats the first's
    trajectory (measured identical to the last digit), and so does a new pour of the same seed.
    1e-9 relative leaves room for round-off only; a statistical tolerance (the window's standard
    error) would not see a lost contact history, which moves the answer by about that much."""
    case = _quick_case(tmp_path, [('mode = "two-way"', 'mode = "one-way"')])
    summaries = [_run(cli, case, tmp_path / "run0"), _run(cli, case, tmp_path / "run1")]
    first, second = (s["bed_library"] for s in summaries)
    assert first["bed"] == "poured" and first["stored"] and first["entry"] is None
    assert second["bed"] == "library" and second["entry"] == first["stored"] and not second["stored"]
    entry = tmp_path / "beds" / second["entry"]
    assert (entry / bl.RESTART).is_file()
    assert summaries[1]["dem"]["particles_inserted"] == summaries[0]["dem"]["particles_inserted"]
    _same_answer(*summaries)
    # the second run skipped the pour, the settle and the belt start (0.6 of the first's 0.8 s of DEM time)
    phases = [set(s["dem"]["timing"]["phases"]) for s in summaries]
    assert {"settle", "start-up"} <= phases[0] and not phases[1] & {"settle", "start-up"}
    # an entry whole on disk (its checksum matches) that LIGGGHTS cannot read: noted, removed, poured again
    junk = b"not a restart file " * 100
    meta = json.loads((entry / bl.META).read_text())
    meta.update(restart_bytes=len(junk), restart_sha256=hashlib.sha256(junk).hexdigest())
    (entry / bl.RESTART).write_bytes(junk)
    (entry / bl.META).write_text(json.dumps(meta))
    third = _run(cli, case, tmp_path / "run2")
    assert third["bed_library"]["bed"] == "poured" and "could not be read" in third["bed_library"]["notes"][0]
    assert third["bed_library"]["stored"] == first["stored"] and (entry / bl.RESTART).read_bytes() != junk
    _same_answer(summaries[0], third)


def test_a_settled_bed_from_the_library_repeats_the_coupled_start_up(tmp_path, cli):
    """The coupled start-up's entry is the settled bed before the belt starts; the belt start then
    re-imports the wall, which drops the particles' wall contact histories in the run that poured.
    LIGGGHTS re-applies a restart's fix states to every fix of the same id created before the first
    run, so without a `run 0` after the read the re-imported belt kept the settled bed's histories
    and the rerun departed from the first chunk on (measured on a bed of cases/auto_seed: Fr2a
    404.80 against 397.64 N). Same tolerance as above: the same trajectory, round-off only; the
    start-up's chunk loads are compared too (the first place the two runs could part)."""
    case = _quick_case(tmp_path, [("max_iterations = 3", 'max_iterations = 1\nstartup = "coupled"')])
    first, second = _run(cli, case, tmp_path / "run0"), _run(cli, case, tmp_path / "run1")
    assert first["bed_library"]["stage"] == cb.SETTLED and first["bed_library"]["bed"] == "poured"
    assert second["bed_library"]["bed"] == "library" and second["bed_library"]["entry"] == first["bed_library"]["stored"]
    assert "settle" in first["dem"]["timing"]["phases"] and "settle" not in second["dem"]["timing"]["phases"]
    chunks = [[c["load_N"] for c in s["startup_coupling"]] for s in (first, second)]
    assert len(chunks[0]) >= 4 and chunks[1] == pytest.approx(chunks[0], rel=1e-9)
    _same_answer(first, second)


def test_a_relative_library_folder_is_refused_with_its_key(tmp_path):
    from coupler.errors import CaseError

    with pytest.raises(CaseError, match="dem.bed_cache"):
        _case(tmp_path, [("[dem]\n", '[dem]\nbed_cache = "beds"\n')])


def test_the_remix_commands_are_ones_liggghts_3_8_takes():
    from adapters import liggghts_scripts as S

    # 3.8 refuses displace_atoms right after read_restart until a run has set the fixes up
    assert S.displace((0.5, 0.0, 0.0)) == ["run 0", "displace_atoms all move 0.5 0 0 units box"]
    kick = S.kick(0.14, (1000003, 1000033, 1000037))
    # no `velocity create` in 3.8: per-atom normal() variables added to the velocity, then removed
    assert kick[:3] == ["variable bedkx atom normal(0,0.14,1000003)", "variable bedky atom normal(0,0.14,1000033)",
                        "variable bedkz atom normal(0,0.14,1000037)"]
    assert kick[3] == "velocity all set v_bedkx v_bedky v_bedkz sum yes" and kick[4:] == [
        "variable bedkx delete", "variable bedky delete", "variable bedkz delete"]
