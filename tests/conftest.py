import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
# No test reads or writes a bed library it does not name itself (coupler/run/bed_library.py): a bed
# left by an earlier run must not change what a test sees. The CLI runs the tests start inherit it.
os.environ["COUPLER_BED_CACHE"] = "off"


# The engines by what a test asks for: a program on PATH, or a Python package (the Debian package of each)
ENGINE_PACKAGES = {"liggghts": "liggghts", "mpirun": "openmpi-bin"}
PYTHON_ENGINES = {"dolfinx": "python3-dolfinx"}


def need(tool: str) -> str:
    """The path of an engine a test needs (a program, or DOLFINx's package). The project installs its
    engines (./setup.sh): a missing one fails the test that needs it, saying how to fix it, instead of
    skipping it."""
    import shutil

    if tool in PYTHON_ENGINES:
        import importlib

        try:
            return importlib.import_module(tool).__file__
        except Exception as exc:  # noqa: BLE001 - any import failure is the engine missing
            pytest.fail(f"'{tool}' does not import ({type(exc).__name__}: {exc}): ./setup.sh installs it (Debian "
                        f"package {PYTHON_ENGINES[tool]}); a missing engine fails the tests that need it, it does "
                        "not skip them", pytrace=False)
    path = shutil.which(tool)
    if path is None:
        pytest.fail(f"'{tool}' is not on PATH: ./setup.sh installs it (Debian package "
                    f"{ENGINE_PACKAGES.get(tool, tool)}); a missing engine fails the tests that need it, it does "
                    "not skip them")
    return path


def fe_servers() -> list[int]:
    """The FE engine processes (python -m adapters.fe_server) below this test's interpreter."""
    from adapters.engine_process import _descendants

    out = []
    for pid in _descendants(os.getpid()):
        try:
            if b"adapters.fe_server" in open(f"/proc/{pid}/cmdline", "rb").read():
                out.append(pid)
        except OSError:
            pass
    return out


def run_cli(*args, cwd=None, timeout=900):
    """Run the coupler CLI as a user would: a separate interpreter."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "coupler", *map(str, args)], capture_output=True,
                          text=True, cwd=cwd or ROOT, env=env, timeout=timeout)


@pytest.fixture
def cli():
    return run_cli


def run_case_to(case_dir, out):
    """Run a case with the CLI into `out`; returns its summary.json and the process result."""
    import json

    res = run_cli(case_dir, "--out", out, timeout=1200)
    assert res.returncode == 0, res.stderr[-3000:]
    return json.loads((Path(out) / "summary.json").read_text()), res


def module_run(tmp_path_factory, case_dir, name):
    """(results folder, summary) of one CLI run of a case, for a module-scoped fixture."""
    out = tmp_path_factory.mktemp(name) / "results"
    return out, run_case_to(case_dir, out)[0]


@pytest.fixture(scope="session")
def quick_conveyor(tmp_path_factory):
    """(results folder, summary) of one run of cases/three_idlers_quick for the session: the
    tests that only read a finished quick run request it (test_conveyor.py, test_report_browser.py)
    and go to the xdist group "quick_conveyor" (below): one worker runs it once, and them all."""
    return module_run(tmp_path_factory, ROOT / "cases" / "three_idlers_quick", "quick_conveyor")


# The quick conveyor made small for the tests of the run's machinery (a rerun, a resume, a killed engine,
# the bed library): half its load (about 2 200 particles), the study's short times (0.3 s settle and belt
# start, 0.1 s windows), 3 iterations. About 15 s a run against the quick case's 50 s; what the tests of
# the physics assert stays on the quick case (test_conveyor.py's readers of quick_conveyor).
MICRO_CONVEYOR = (("settle_time = 0.5 ", "settle_time = 0.3 "), ("accelerate_time = 1.0 ", "accelerate_time = 0.3 "),
                  ("average_time = 0.25 ", "average_time = 0.1 "), ("cross_section = 0.07 ", "cross_section = 0.035 "),
                  ("max_iterations = 8", "max_iterations = 3"),
                  ('name = "three_idlers_quick"', 'name = "three_idlers_micro"'))


def micro_conveyor_text(edits=()) -> str:
    """cases/three_idlers_quick's case.toml made small (MICRO_CONVEYOR), then ``edits`` (old, new)."""
    text = (ROOT / "cases" / "three_idlers_quick" / "case.toml").read_text()
    for old, new in (*MICRO_CONVEYOR, *edits):
        assert text.count(old) == 1, old  # the quick case changed: say so, not a silent no-op
        text = text.replace(old, new)
    return text


def micro_conveyor_case(folder, edits=()) -> Path:
    """The small conveyor (micro_conveyor_text) in ``folder``/case.toml, no VTK or plots; returns the folder."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "case.toml").write_text(micro_conveyor_text(edits) + "\n[output]\nvtk = false\nplots = false\n")
    return folder


@pytest.fixture(scope="session")
def micro_conveyor(tmp_path_factory):
    """(case folder, results folder, summary) of one uninterrupted two-way run of the small conveyor: the
    reference of the resume tests (group "micro_conveyor": one worker runs it once)."""
    case = micro_conveyor_case(tmp_path_factory.mktemp("micro_case") / "case")
    out, s = module_run(tmp_path_factory, case, "micro_conveyor")
    return case, out, s


# The modules of the longest engine runs first (pytest --durations, 2026-12-18: the studies
# 1-2.5 min, the beam case 2.5 min, the quick conveyor's 1-2 min each): the workers start on
# them and end on the short tests, not one of them on a last 2-minute run while the other waits.
LONGEST_FIRST = ("test_study_run.py", "test_beam_validation.py", "test_conveyor.py", "test_scene_corpus.py",
                 "test_test_rig.py", "test_report_browser.py", "test_beds.py", "test_fidelity.py")


def _shared_group(item):
    """The xdist group of a test that reads a fixture of this folder shared beyond one test: a
    session fixture's name, else its module's file name; None for a test that shares nothing."""
    module = None
    for defs in getattr(getattr(item, "_fixtureinfo", None), "name2fixturedefs", {}).values():
        d = defs[-1]
        code = getattr(d.func, "__code__", None)
        if d.scope == "function" or code is None or Path(code.co_filename).parent != Path(__file__).parent:
            continue  # pytest's own fixtures (tmp_path_factory is session-wide) share no run
        if d.scope == "session":
            return d.argname
        module = item.path.name
    return module


def pytest_collection_modifyitems(config, items):
    # A module or session fixture is one per xdist worker: the tests that read one go to one
    # worker (--dist loadgroup), so its engine run is made once.
    for item in items:
        group = _shared_group(item)
        if group:
            item.add_marker(pytest.mark.xdist_group(group))
    rank = {name: i for i, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda it: rank.get(it.path.name, len(rank)))  # stable: the order within a module stays


def killed_and_resumed(case_dir, out, until, timeout=600, into=1.0):
    """A power cut in the middle of a run: SIGKILL to the coupler and everything it started once
    its newest checkpoint satisfies ``until(checkpoint dict)`` (plus ``into`` seconds, into that
    iteration's window: less than the window lasts); then a plain rerun must refuse to wipe it and ``--resume`` finish it.
    Returns the resumed run's summary.json."""
    import json
    import pickle
    import signal
    import time

    from adapters.liggghts_process import _descendants

    env = dict(os.environ, PYTHONPATH=str(ROOT))
    p = subprocess.Popen([sys.executable, "-m", "coupler", str(case_dir), "--out", str(out), "--quiet"], env=env,
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    state, t0 = Path(out) / "dem" / "checkpoint.pkl", time.time()

    def reached():
        try:
            return until(pickle.loads(state.read_bytes()))
        except (OSError, EOFError, pickle.UnpicklingError, KeyError, AttributeError):
            return False

    while not reached() and p.poll() is None and time.time() - t0 < timeout:
        time.sleep(0.1)
    assert reached(), f"the run ended (exit {p.poll()}) or timed out before its checkpoint was reached"
    time.sleep(into)
    victims = [p.pid, *_descendants(p.pid)]
    for pid in victims:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    p.wait(timeout=30)
    time.sleep(0.5)
    assert json.loads((Path(out) / "summary.json").read_text())["status"] == "running"  # what SIGKILL leaves
    res = run_cli(case_dir, "--out", out, "--quiet")
    assert res.returncode == 2 and "--resume" in res.stderr, res.stderr
    res = run_cli(case_dir, "--out", out, "--quiet", "--resume", timeout=timeout)
    assert res.returncode == 0, res.stderr[-3000:]
    assert not [q for q in victims if os.path.exists(f"/proc/{q}") and "zombie" not in
                open(f"/proc/{q}/status").read().lower()]
    return json.loads((Path(out) / "summary.json").read_text())


def one_run_study(folder, case_dir, results, key, values):
    """A study of ``case_dir`` over ``key`` = ``values`` whose first run's results folder is a copy of
    ``results`` (a real run's), the others not run; collected. Returns (rows of study.csv, study.html)."""
    import csv
    import shutil

    from coupler.study.collect import collect
    from coupler.study.spec import load_study

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "study.toml").write_text(f'[study]\nbase = "{Path(case_dir) / "case.toml"}"\n[axes]\n"{key}" = {values!r}\n')
    study = load_study(folder)
    first = study.run_dir(study.runs[0]) / "results"
    first.parent.mkdir(parents=True)
    shutil.copytree(results, first)
    collect(folder)
    with open(folder / "study.csv") as fh:
        return list(csv.DictReader(fh)), (folder / "study.html").read_text()


# The quick plate case made small for the tests of the run's machinery (a resume, a killed run's record):
# half the plate each way and coarser, fewer particles (about 400 against 9 000), a shorter settle. About
# 12 s a run against 70 s; the seed's validation numbers stay the quick case's (test_beam_validation.py).
MICRO_PLATE = (("length = 0.4 ", "length = 0.2 "), ("width = 0.2 ", "width = 0.1 "),
               ("radius = 0.004 ", "radius = 0.006 "), ("fill_height = 0.1 ", "fill_height = 0.06 "),
               ("settle_time = 0.6 ", "settle_time = 0.3 "), ('name = "beam_validation_quick"', 'name = "plate_micro"'))


def micro_plate_case(folder) -> Path:
    """cases/beam_validation_quick made small (MICRO_PLATE) in ``folder``/case.toml; returns the folder."""
    text = (ROOT / "cases" / "beam_validation_quick" / "case.toml").read_text()
    for old, new in MICRO_PLATE:
        assert text.count(old) == 1, old  # the quick case changed: say so, not a silent no-op
        text = text.replace(old, new)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "case.toml").write_text(text)
    return folder
