"""The bed library's bound (coupler/run/bed_library.py): a size limit over every family, least
recently used entries evicted, an entry larger than the limit not kept, another engine build or
coupler version a miss; `coupler beds` lists and clears (coupler/run/bed_command.py). Small fakes:
restart files of known sizes stored through BedLibrary.store, each test in a library of its own
(tests/conftest.py switches the user's off)."""
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from coupler.case.case import load_case
from coupler.errors import UserError
from coupler.run import bed_library as bl
from coupler.scenes.conveyor import dem as conveyor_dem
from coupler.scenes.conveyor import beds as cb

ROOT = Path(__file__).resolve().parents[1]
QUICK = ROOT / "cases" / "three_idlers_quick" / "case.toml"
KB = 1000  # B
BUILD = {"executable": "/opt/liggghts/lmp_auto", "bytes": 7_000_000, "mtime_ns": 1_700_000_000_000_000_000}


def _on_disk(root: Path) -> int:
    """Every byte under the library's folder, counted apart from the library's own sums."""
    return sum(p.stat().st_size for p in root.rglob("*") if p.is_file())


def _restart(tmp_path, size: int) -> Path:
    p = tmp_path / f"fake-{size}.restart"
    p.write_bytes(os.urandom(size))
    return p


def _lib(tmp_path, what, limit, build=BUILD):
    return bl.BedLibrary(tmp_path / "lib", what, build, limit)


def test_the_library_never_exceeds_its_limit_filled_past_it(tmp_path):
    """12 entries of 100 kB over two families into 450 kB: after every store at most 450 kB on disk
    (bed.json and last_used counted), the last four stored kept, every seed's newest entry found."""
    limit = 450 * KB
    restart = _restart(tmp_path, 100 * KB)
    families = [_lib(tmp_path, {"bulk": 1}, limit), _lib(tmp_path, {"bulk": 2}, limit)]
    stored = []
    for k in range(12):
        lib = families[k % 2]
        e = lib.store(10007 + 2 * k, restart, {"made_by": "pour", "particles": k})
        assert e is not None and not lib.notes
        stored.append(e.folder)
        assert _on_disk(tmp_path / "lib") <= limit, k
        assert sum(h.bytes for h in bl.scan(tmp_path / "lib")) == _on_disk(tmp_path / "lib")
        assert e.folder.is_dir()  # the entry just stored is never the one evicted
    kept = sorted(h.folder for h in bl.scan(tmp_path / "lib"))
    assert kept == sorted(stored[-4:])  # 4 x 100.5 kB fit, 5 do not
    assert not [p for p in (tmp_path / "lib").rglob(".*")]  # no trash or temporary folder left


def test_the_most_recently_used_entries_survive(tmp_path):
    limit = 450 * KB
    restart = _restart(tmp_path, 100 * KB)
    lib = _lib(tmp_path, {"bulk": 1}, limit)
    other = _lib(tmp_path, {"bulk": 2}, limit)
    for seed in (10007, 10009, 10037):
        lib.store(seed, restart, {"made_by": "pour"})
    other.store(10039, restart, {"made_by": "pour"})
    # a run reads the oldest entry (find marks it used), then two more beds are stored
    assert _lib(tmp_path, {"bulk": 1}, limit).find(10007) is not None
    lib.store(10061, restart, {"made_by": "pour"})
    assert lib.find(10009) is None and lib.find(10007) is not None  # the oldest unused went, the used one stays
    other.store(10067, restart, {"made_by": "pour"})
    names = {h.name.split("/")[1] for h in bl.scan(tmp_path / "lib")}
    assert names == {"seed-10007", "seed-10039", "seed-10061", "seed-10067"}  # 10037 (unused since stored) went
    # a re-mix's parent is marked used too
    before = (lib.folder / "seed-10007" / bl.USED).stat().st_mtime_ns
    time.sleep(0.01)
    assert lib.parent_for(20000).seed == 10007 and (lib.folder / "seed-10007" / bl.USED).stat().st_mtime_ns > before


def test_an_entry_larger_than_the_whole_limit_is_not_kept(tmp_path):
    lib = _lib(tmp_path, {"bulk": 1}, 50 * KB)
    small = lib.store(10007, _restart(tmp_path, 10 * KB), {"made_by": "pour"})
    assert small is not None
    assert lib.store(10009, _restart(tmp_path, 100 * KB), {"made_by": "pour"}) is None
    assert "larger than the bed library's whole limit" in lib.notes[-1] and bl.LIMIT_ENV in lib.notes[-1]
    assert "dem.bed_cache_limit" in lib.notes[-1]
    assert not (lib.folder / "seed-10009").exists() and lib.find(10007) is not None  # nothing evicted for it
    assert _on_disk(tmp_path / "lib") <= 50 * KB


def test_another_engine_build_or_coupler_version_is_a_miss_not_damage(tmp_path, monkeypatch):
    restart = _restart(tmp_path, 10 * KB)
    lib = _lib(tmp_path, {"bulk": 1}, bl.DEFAULT_LIMIT)
    e = lib.store(10007, restart, {"made_by": "pour"})
    meta = json.loads((e.folder / bl.META).read_text())
    assert meta["build"] == BUILD and meta["coupler_version"] == bl.__version__
    assert _lib(tmp_path, {"bulk": 1}, bl.DEFAULT_LIMIT).find(10007) is not None
    # the same LIGGGHTS version built again (another binary, here its mtime): a miss, the entry left in place
    rebuilt = _lib(tmp_path, {"bulk": 1}, bl.DEFAULT_LIMIT, {**BUILD, "mtime_ns": BUILD["mtime_ns"] + 1})
    assert rebuilt.find(10007) is None and rebuilt.parents() == [] and e.folder.is_dir()
    assert rebuilt.notes and not any("damaged" in n for n in rebuilt.notes)
    assert "another engine build" in rebuilt.notes[0] and len(rebuilt.notes) == 1  # said once
    # another coupler version
    monkeypatch.setattr(bl, "__version__", "99.0")
    newer = _lib(tmp_path, {"bulk": 1}, bl.DEFAULT_LIMIT)
    assert newer.find(10007) is None and "another coupler version (0.1.0, this is 99.0)" in newer.notes[0]
    assert not any("damaged" in n for n in newer.notes)
    # ... whose own bed then replaces it
    assert newer.store(10007, restart, {"made_by": "pour"}) is not None and newer.find(10007) is not None
    monkeypatch.undo()
    # an entry of before the coupler recorded its version and build: a miss too, not damage
    meta = json.loads((e.folder / bl.META).read_text())
    for k in ("coupler_version", "build"):
        meta.pop(k)
    (e.folder / bl.META).write_text(json.dumps(meta))
    old = _lib(tmp_path, {"bulk": 1}, bl.DEFAULT_LIMIT)
    assert old.find(10007) is None and "not recorded" in old.notes[0] and "damaged" not in old.notes[0]


def test_the_engine_build_is_the_binary_itself(tmp_path):
    exe = tmp_path / "liggghts"
    exe.write_bytes(b"#!/bin/sh\n")
    exe.chmod(0o755)
    link = tmp_path / "lmp"
    link.symlink_to(exe)
    b = cb.engine_build({"dem": {"executable": str(link)}})
    assert b == {"executable": str(exe), "bytes": 10, "mtime_ns": exe.stat().st_mtime_ns}
    os.utime(exe, ns=(1, 1))  # rebuilt in place
    assert cb.engine_build({"dem": {"executable": str(exe)}})["mtime_ns"] == 1
    assert cb.engine_build({"dem": {"executable": str(tmp_path / "none")}}) == {"executable": None}


def test_leftovers_of_dead_runs_go_and_writers_beside_stay(tmp_path):
    lib = _lib(tmp_path, {"bulk": 1}, bl.DEFAULT_LIMIT)
    lib.store(10007, _restart(tmp_path, KB), {"made_by": "pour"})
    young, old, trash = (lib.folder / n for n in (".tmp-seed-10009-1-a", ".tmp-seed-10037-2-b", ".trash-seed-10039-c"))
    for p in (young, old, trash):
        p.mkdir()
        (p / bl.RESTART).write_bytes(b"x" * KB)
    hour_ago = time.time() - bl.LEFTOVER_AGE - 60
    for p in (old, trash):
        os.utime(p, (hour_ago, hour_ago))
    assert lib.store(10061, _restart(tmp_path, KB), {"made_by": "pour"}) is not None
    assert young.is_dir() and not old.exists() and not trash.exists()


def test_the_limit_from_the_case_the_environment_or_the_default(tmp_path, monkeypatch):
    assert bl.resolve_limit(None, {}) == bl.DEFAULT_LIMIT == 2e9
    assert bl.resolve_limit(None, {bl.LIMIT_ENV: "5G"}) == 5e9
    assert bl.resolve_limit(None, {bl.LIMIT_ENV: "2.5e8"}) == 2.5e8
    assert bl.resolve_limit(3e6, {bl.LIMIT_ENV: "5G"}) == 3e6  # the case key wins
    for bad in ("lots", "-1", "0", "1e16", "nan", "2 GiB"):
        with pytest.raises(UserError, match=bl.LIMIT_ENV) as err:
            bl.resolve_limit(None, {bl.LIMIT_ENV: bad})
        assert "\n" not in str(err.value)
    # the case key reaches the conveyor's library, and wins over a bad variable; without it, the run stops on it
    case, scene = _conveyor(tmp_path, "limited", "bed_cache_limit = 3e6\n")
    src = cb.BedSource(case, scene, _Wall(), False, "3.8.0")
    assert src.lib.limit == 3e6 and "executable" in src.lib.build and src.case_name == "three_idlers_quick"
    monkeypatch.setenv(bl.LIMIT_ENV, "lots")
    assert cb.BedSource(case, scene, _Wall(), False, "3.8.0").lib.limit == 3e6
    with pytest.raises(UserError, match=bl.LIMIT_ENV):
        cb.BedSource(*_conveyor(tmp_path, "unlimited", ""), _Wall(), False, "3.8.0")


def _conveyor(tmp_path, name, dem_keys):
    """The quick case with its library in tmp_path/beds and ``dem_keys``: (case, its DEM scene)."""
    text = QUICK.read_text().replace("[dem]\n", f'[dem]\nbed_cache = "{tmp_path / "beds"}"\n{dem_keys}', 1)
    (tmp_path / name).mkdir()
    (tmp_path / name / "case.toml").write_text(text)
    case = load_case(tmp_path / name)
    return case, conveyor_dem.dem_scene(case, conveyor_dem.particle_count(case))


class _Wall:
    vertices = [[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]]


def _beds(lib_root, *args, **env):
    full = {k: v for k, v in os.environ.items() if k != bl.LIMIT_ENV}
    full.update({"PYTHONPATH": str(ROOT), bl.ENV: str(lib_root), **env})
    return subprocess.run([sys.executable, "-m", "coupler", "beds", *args], capture_output=True, text=True,
                          env=full, cwd=ROOT, timeout=120)


def test_coupler_beds_lists_and_clears(tmp_path):
    what = {"stage": "belt-started", "scene": {"material": {"radius": 0.016}, "timestep": 2e-4},
            "settle_time_s": 0.5, "belt_speed_m_s": 2.0, "wall": {"facets": 960}, "engine_version": "3.8.0"}
    a, b = _lib(tmp_path, what, bl.DEFAULT_LIMIT), _lib(tmp_path, {**what, "settle_time_s": 0.6}, bl.DEFAULT_LIMIT)
    restart = _restart(tmp_path, 200 * KB)
    info = {"made_by": "pour", "particles": 4321, "engine_version": "LIGGGHTS-PUBLIC 3.8.0", "case": "quick"}
    for lib, seed in ((a, 10007), (a, 10009), (b, 10007)):
        lib.store(seed, restart, info)
    res = _beds(tmp_path / "lib")
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    first = [line for line in lines if line.startswith(f"{a.key}/seed-10007  0.20 MB  made ")]
    assert len(lines) == 4 and len(first) == 1
    for text in ("used ", "pour", "4321 particles", "LIGGGHTS-PUBLIC 3.8.0", f"coupler {bl.__version__}",
                 "quick: belt-started, r 16 mm, dt 0.0002 s, settle 0.5 s, belt 2 m/s, wall facets 960"):
        assert text in first[0], text
    assert lines[-1].startswith("3 entries, 0.6 MB; the library holds 0.6 MB of its limit 2000 MB (the default")
    only = _beds(tmp_path / "lib", "--seed", "10009")
    assert only.stdout.splitlines()[-1].startswith("1 of 3 entries")
    # clear one family (named by the first characters of its key, as listed)
    freed = _on_disk(a.folder)
    res = _beds(tmp_path / "lib", "clear", "--family", a.key[:8])
    assert res.returncode == 0, res.stderr
    assert res.stdout.splitlines() == [f"removed {a.key}/seed-10007 (0.20 MB)", f"removed {a.key}/seed-10009 (0.20 MB)",
                                       f"freed {freed} B (0.4 MB) in {tmp_path / 'lib'}"]
    assert not a.folder.exists() and b.find(10007) is not None
    assert _beds(tmp_path / "lib", "clear").stdout.startswith(f"removed {b.key}/seed-10007")
    assert _on_disk(tmp_path / "lib") == 0
    off = _beds("off")
    assert off.returncode == 0 and "the bed library is off" in off.stdout


def test_a_bad_limit_in_the_environment_is_one_clear_paragraph(tmp_path):
    res = _beds(tmp_path / "lib", **{bl.LIMIT_ENV: "a lot"})
    assert res.returncode == 2 and res.stderr.startswith(f"error: the environment variable {bl.LIMIT_ENV} = 'a lot'")
    assert "Traceback" not in res.stderr and res.stderr.count("\n") == 1 and "5G" in res.stderr


def test_a_bad_limit_in_the_environment_is_said_by_check_before_any_engine(tmp_path):
    """`coupler check` (and so a run's pre-flight) names the variable: the run does not start LIGGGHTS first."""
    import os
    import subprocess
    import sys

    env = dict(os.environ, PYTHONPATH=str(ROOT), COUPLER_BED_CACHE=str(tmp_path / "beds"), COUPLER_BED_CACHE_LIMIT="lots")
    res = subprocess.run([sys.executable, "-m", "coupler", "check", str(ROOT / "cases" / "three_idlers_quick")],
                         capture_output=True, text=True, env=env, timeout=300)
    assert res.returncode == 2 and "COUPLER_BED_CACHE_LIMIT = 'lots'" in res.stderr and "Traceback" not in res.stderr
