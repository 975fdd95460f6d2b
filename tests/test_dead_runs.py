"""A run that dies where Python cannot write its summary (SIGKILL, a segfault, PETSc's
MPI_Abort) leaves summary.json at 'running' and its folder's lock free: the next coupler
call on that folder (a run, --resume, a study's state or collect) records it as 'crashed'.
Fake scenes test the coupler's own paths; one test kills a real run with SIGKILL."""
import fcntl
import io
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from conftest import ROOT
from coupler.run.run_folder import FAULT_TRACE, LOCK, record_dead_run

PLATE = ROOT / "cases" / "beam_validation_quick"
DEAD_PID = 4194303  # above any pid_max in use here: no process has it


def dead_run(out, pid=DEAD_PID):
    """A results folder as a run killed outright leaves it: 'running', its lock free."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").write_text(json.dumps({"case": "x", "status": "running", "history": [{"iteration": 1}]}))
    (out / LOCK).write_text(f"pid {pid} on somehost, started 2026-01-01T00:00:00+0000\n")
    return out


def status(out):
    return json.loads((out / "summary.json").read_text())


def test_a_dead_run_is_recorded_as_crashed_with_its_pid(tmp_path):
    out = dead_run(tmp_path / "results")
    said = record_dead_run(out)
    s = status(out)
    assert s["status"] == "crashed" and s["history"] == [{"iteration": 1}]  # what it had computed stays
    assert f"pid {DEAD_PID} on somehost" in s["error"] and "ended without writing a record" in s["error"]
    assert "its signal or exit code is unknown" in s["error"] and "Found and recorded at" in s["error"]
    assert str(out) in said and "'crashed'" in said
    assert record_dead_run(out) is None  # once recorded, nothing more to say


def test_a_live_run_holding_its_lock_is_left_alone(tmp_path):
    out = dead_run(tmp_path / "results")
    with open(out / LOCK, "a+") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)  # the run is alive
        assert record_dead_run(out) is None
    assert status(out)["status"] == "running"


@pytest.mark.parametrize("st", ["done", "failed", "interrupted", "crashed"])
def test_a_finished_run_is_left_alone(tmp_path, st):
    out = dead_run(tmp_path / "results")
    (out / "summary.json").write_text(json.dumps({"status": st}))
    assert record_dead_run(out) is None and status(out) == {"status": st}


def test_the_next_run_into_the_folder_records_the_dead_run_first(tmp_path, monkeypatch, capsys):
    """What the run sees of the earlier run when it decides whether it may replace it."""
    from coupler.run import runner
    from coupler.cli import main

    seen = []
    real = runner._refuse_to_discard
    monkeypatch.setattr(runner, "_refuse_to_discard",
                        lambda out, case: (seen.append(status(out)["status"]), real(out, case)))
    fake = type("S", (), {"run": staticmethod(lambda case, out, summary, quiet=False: None), "budget": None,
                          "particles": staticmethod(lambda c: c["bulk"])})()
    monkeypatch.setattr(runner, "_scene", lambda case: fake)
    out = dead_run(tmp_path / "results")
    assert main([str(PLATE), "--out", str(out), "--quiet"]) == 0
    assert seen == ["crashed"]
    err = capsys.readouterr().err
    assert f"note: the earlier run in {out} (pid {DEAD_PID}" in err and "ended without a record" in err
    assert status(out)["status"] == "done"  # then the new run went ahead
    assert not (out / FAULT_TRACE).exists()  # a run that did not crash leaves no empty trace file


def test_a_segfault_in_the_run_leaves_its_python_trace_for_the_record(tmp_path):
    """A real SIGSEGV inside a run (a fake scene dereferences NULL, as a crash in gmsh would):
    faulthandler writes Python's trace into the folder, the record quotes it."""
    out = tmp_path / "results"
    script = f"""
import ctypes, sys
sys.path.insert(0, {str(ROOT)!r})
from coupler.run import runner
from coupler.cli import main
fake = type("S", (), {{"run": staticmethod(lambda case, out, summary, quiet=False: ctypes.string_at(0)),
                       "budget": None, "particles": staticmethod(lambda c: c["bulk"])}})()
runner._scene = lambda case: fake
main([{str(PLATE)!r}, "--out", {str(out)!r}, "--quiet"])
"""
    res = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120,
                         env=dict(os.environ, PYTHONPATH=str(ROOT)))
    # PETSc (loaded with DOLFINx) catches the signal after faulthandler and calls MPI_Abort: exit 59
    assert res.returncode in (-signal.SIGSEGV, -signal.SIGABRT, 59), res.stderr[-2000:]  # (its handler may abort)
    assert status(out)["status"] == "running"  # nothing could write it
    record_dead_run(out)
    s = status(out)
    assert s["status"] == "crashed" and "(Segmentation fault)" in s["error"]
    assert "string_at" in s["fault_trace"]  # the Python frame that crashed


def test_the_study_collector_and_state_record_a_dead_run(tmp_path, capsys):
    from coupler.run import launch
    from coupler.study import collect, runs
    from coupler.study.spec import load_study

    d = tmp_path / "study"
    d.mkdir()
    (d / "study.toml").write_text(f'[study]\nbase = "{PLATE}"\n[axes]\n"plate.thickness" = [0.01, 0.012]\n')
    study = load_study(d)
    dead_run(study.run_dir(study.runs[0]) / "results")
    table = collect.rows(study)
    assert [r["status"] for r in table] == ["crashed", "not run"]
    assert "ended without a record" in capsys.readouterr().err
    dead_run(study.run_dir(study.runs[1]) / "results")
    (run,) = [r for r in runs.prepare(study, write=False) if r.spec == study.runs[1]]
    assert launch.state(run) == launch.PENDING  # it runs again from the start
    assert status(run.results)["status"] == "crashed"


def test_a_run_killed_with_sigkill_is_recorded_by_the_next_call(tmp_path):
    """A real run (the small plate of conftest.MICRO_PLATE) killed with SIGKILL once its DEM is running: the next
    call on its folder (a plain rerun, which then refuses to wipe the resumable run) records it as
    'crashed' first, and the
    LIGGGHTS it had started did not outlive it."""
    from conftest import micro_plate_case

    plate = micro_plate_case(tmp_path / "case")  # the small plate: its settle, the time to the kill, is 0.3 s
    out = tmp_path / "results"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    said = open(tmp_path / "run.log", "w")
    proc = subprocess.Popen([sys.executable, "-m", "coupler", str(plate), "--out", str(out), "--quiet"],
                            env=env, stdout=said, stderr=subprocess.STDOUT)
    state = out / "dem" / "checkpoint.pkl"  # its first checkpoint: the DEM has settled, a run to resume
    t0 = time.monotonic()
    while not state.is_file() and proc.poll() is None and time.monotonic() - t0 < 120:
        time.sleep(0.2)
    assert proc.poll() is None, "the run ended before its DEM started: " + (tmp_path / "run.log").read_text()[-2000:]
    engine = [int(p) for p in subprocess.run(["pgrep", "-P", str(proc.pid)], capture_output=True,
                                             text=True).stdout.split()]
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    said.close()
    assert status(out)["status"] == "running"
    res = subprocess.run([sys.executable, "-m", "coupler", str(plate), "--out", str(out)],
                         capture_output=True, text=True, env=env, timeout=120)
    assert res.returncode == 2 and "add --resume to continue it" in res.stderr, res.stderr
    assert f"note: the earlier run in {out} (pid {proc.pid} on" in res.stderr
    s = status(out)
    assert s["status"] == "crashed" and f"pid {proc.pid}" in s["error"]
    time.sleep(1.0)  # the kernel's SIGTERM to the engine (setpriv --pdeathsig) takes effect
    assert engine and not any(os.path.exists(f"/proc/{p}") and
                              open(f"/proc/{p}/stat").read().rsplit(")", 1)[1].split()[0] != "Z" for p in engine)


def test_the_local_pool_records_how_a_run_it_started_died(tmp_path):
    """The study's pool saw the run's exit (SIGKILL): the record names it instead of 'unknown'."""
    from types import SimpleNamespace

    from coupler.run.local import run_pool

    run = SimpleNamespace(name="r0", ranks=1, estimate_s=1.0, results=tmp_path / "r0" / "results",
                          dir=tmp_path / "r0")
    dead_run(run.results)
    job = SimpleNamespace(run=run, log=run.dir / "run.log", poll=lambda: -signal.SIGKILL, fraction=lambda: 1.0)
    codes = run_pool([(run, "pending")], cores=1, start=lambda r, how: job, poll=0, every=0, out=io.StringIO())
    assert codes == {"r0": -signal.SIGKILL}
    s = status(run.results)
    assert s["status"] == "crashed" and "(killed by SIGKILL)" in s["error"]


def test_a_failing_clean_up_does_not_hide_the_engine_error(tmp_path, monkeypatch):
    """A scene whose `finally` fails while it handles an engine error (a log it cannot
    parse, a file it cannot close): the user still gets the engine's one-paragraph error
    (exit 2), summary.json says 'failed' with it, and the clean-up's traceback is kept."""
    from types import SimpleNamespace

    from coupler.errors import EngineError
    from coupler.run import runner

    def run(case, out, summary, quiet=False):
        try:
            raise EngineError("LIGGGHTS", "the DEM run reported an error.")
        finally:
            raise RuntimeError("clean-up broke")

    monkeypatch.setattr(runner, "_scene", lambda case: SimpleNamespace(run=run))
    case = SimpleNamespace(source=SimpleNamespace(path=tmp_path / "case.toml"))
    out = tmp_path / "results"
    out.mkdir()
    with pytest.raises(EngineError) as err:
        runner._run_scene(case, out, {"status": "running"}, quiet=True)
    assert err.value.exit_code == 2 and "reported an error" in str(err.value) and str(out) in str(err.value)
    s = status(out)
    assert s["status"] == "failed" and "reported an error" in s["error"]
    assert "RuntimeError: clean-up broke" in s["cleanup_error"]
