"""No run dies without a word (coupler/run/supervisor.py, coupler/run/stop_signals.py,
meshes/gmsh_session.py).

The deaths are provoked in the run's own process, as they happened: a C-level exit(1) right after
the run wrote its first summary (where gmsh 4.8's exit hit, before the DEM), a fatal signal, and a
DEM engine that closed its input before the coupler wrote to it (the broken pipe PETSc's handler
turned into MPI_Abort). Each must end with the status recorded and one paragraph said, by the run
itself or its watcher, without a second command. Real engines run (DOLFINx, and LIGGGHTS or a
stand-in for it where the point is an engine that dies)."""
import json
import os
import signal
import subprocess
import sys
import types
from pathlib import Path

import pytest

from conftest import ROOT

QUICK = ROOT / "cases" / "three_idlers_quick" / "case.toml"

# In the watched child only: die as the hook says once the run has started (case_used.toml is
# written just before the scene starts, the moment of the silent exit seen on a fresh machine).
HOOK = """
import os, threading, time
if os.environ.get("COUPLER_SUPERVISED") and os.environ.get("TEST_DIE_WHEN"):
    def _die():
        path = os.environ["TEST_DIE_WHEN"]
        while not os.path.exists(path):
            time.sleep(0.02)
        time.sleep(0.5)
        how = os.environ["TEST_DIE_HOW"]
        if how == "exit1":
            os._exit(1)  # what a C library's exit(1) leaves: no Python clean-up, no word
        os.kill(os.getpid(), getattr(__import__("signal"), how))
    threading.Thread(target=_die, daemon=True).start()
"""


def _case(tmp_path, extra=""):
    folder = tmp_path / "case"
    folder.mkdir()
    text = QUICK.read_text() + "\n[output]\nvtk = false\nplots = false\n"
    (folder / "case.toml").write_text(text.replace("[dem]\n", "[dem]\n" + extra))
    return folder


def _run_dying(tmp_path, how):
    hook = tmp_path / "hook"
    hook.mkdir()
    (hook / "sitecustomize.py").write_text(HOOK)
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(hook), str(ROOT)]),
               TEST_DIE_WHEN=str(out / "case_used.toml"), TEST_DIE_HOW=how)
    res = subprocess.run([sys.executable, "-m", "coupler", str(_case(tmp_path)), "--out", str(out), "--quiet"],
                         capture_output=True, text=True, env=env, timeout=600)
    return res, json.loads((out / "summary.json").read_text())


def test_a_silent_exit_1_of_the_run_is_said_and_recorded_by_its_watcher(tmp_path):
    """Before the watcher this ended with exit 1, nothing on stderr and summary.json at 'running'."""
    res, s = _run_dying(tmp_path, "exit1")
    assert res.returncode == 1
    assert "without recording its end (exit status 1)" in res.stderr and "now says 'crashed'" in res.stderr
    assert s["status"] == "crashed" and s["ended"] == {"how": "exit status 1", "recorded_by": "watcher",
                                                       "at": s["ended"]["at"]}
    assert "exit status 1" in s["error"]


def test_a_fatal_signal_in_the_run_is_recorded_with_python_s_trace(tmp_path):
    """A segfault dies of the signal (not PETSc's MPI_Abort, exit 59), after faulthandler's trace."""
    res, s = _run_dying(tmp_path, "SIGSEGV")
    assert res.returncode == 128 + signal.SIGSEGV, res.stderr[-2000:]
    assert "PETSC ERROR" not in res.stderr and "(killed by SIGSEGV)" in res.stderr
    assert s["status"] == "crashed" and s["ended"]["how"] == "killed by SIGSEGV"
    assert "Segmentation fault" in s["fault_trace"]


STAND_IN = """#!/bin/sh
# LIGGGHTS 3.8's banner for the version probe; in a run, stdin closed at once, then alive a while
case "$*" in *-nocite*) echo "LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, compiled 2019-01-01)"; exit 0;; esac
exec 0<&-
sleep 3
"""


def test_a_write_to_an_engine_that_closed_its_input_is_an_engine_error(tmp_path):
    """The coupler's first block goes into a pipe nobody reads: SIGPIPE is ignored, so that is a
    BrokenPipeError, an EngineError: exit 2, 'failed', one paragraph (deterministic: the pipe's
    reader is gone before the write)."""
    exe = tmp_path / "liggghts_stand_in"
    exe.write_text(STAND_IN)
    exe.chmod(0o755)
    case = _case(tmp_path, f'executable = "{exe}"\n')
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    res = subprocess.run([sys.executable, "-m", "coupler", str(case), "--out", str(out), "--quiet"],
                         capture_output=True, text=True, env=env, timeout=600)
    assert res.returncode == 2, res.stderr[-3000:]
    assert "PETSC ERROR" not in res.stderr and "Traceback" not in res.stderr
    assert "stopped before this block could be sent" in res.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed" and "LIGGGHTS" in s["error"]


class FakeGmsh(types.ModuleType):
    """gmsh 4.8's contract as it bit: any API call while not initialised ends the process."""

    def __init__(self):
        super().__init__("gmsh")
        self.up, self.calls = False, []
        fake = self

        class Api:
            def __getattr__(self, name):
                def call(*a, **k):
                    if not fake.up:
                        raise AssertionError(f"gmsh API '{name}' called while gmsh is not initialised: exit(1)")
                    fake.calls.append(name)
                    return 0
                return call

        self.model, self.option = Api(), Api()

    def initialize(self, argv=()):
        assert not self.up, "initialised twice"
        self.up = True
        signal.signal(signal.SIGINT, signal.SIG_DFL)  # what gmsh 4.11+ does here

    def finalize(self):
        assert self.up
        self.up = False
        signal.signal(signal.SIGINT, signal.default_int_handler)  # gmsh restores what it saw at import


def test_gmsh_is_never_asked_anything_before_it_is_initialised_and_sigint_is_kept(monkeypatch):
    from meshes import gmsh_session

    fake = FakeGmsh()
    monkeypatch.setitem(sys.modules, "gmsh", fake)
    mine = lambda signum, frame: None  # noqa: E731
    old = signal.signal(signal.SIGINT, mine)
    try:
        for _ in range(2):  # a second session after a finalize: where 4.8 read a dead context
            with gmsh_session.gmsh_model("a") as g:
                assert signal.getsignal(signal.SIGINT) is mine
                with gmsh_session.gmsh_model("nested"):  # inside an open session: no second initialize
                    pass
                assert g.up
            assert not fake.up and signal.getsignal(signal.SIGINT) is mine
    finally:
        signal.signal(signal.SIGINT, old)
    assert fake.calls.count("add") == 4 and fake.calls.count("remove") == 4


@pytest.mark.parametrize("code, name", [(-11, "killed by SIGSEGV"), (139, "exit status 139"), (1, "exit status 1")])
def test_how_a_child_ended_is_named(code, name):
    from coupler.run.supervisor import how_it_ended

    assert how_it_ended(code) == name


@pytest.mark.skipif(os.geteuid() != 0, reason="mounting a small file system needs root (CI runs as root)")
def test_a_full_disk_ends_failed_in_the_space_the_run_kept(tmp_path):
    """A 1.5 MB file system: the pipe's quick case fills it within seconds. The run kept 256 kB for
    its last record (coupler/run/run_folder.py RESERVE), so summary.json says 'failed' and why;
    without the reserve it stayed at 'running' (checked by setting RESERVE_BYTES to 0)."""
    disk = tmp_path / "disk"
    disk.mkdir()
    subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1500k", "tmpfs", str(disk)], check=True)
    try:
        out = disk / "out"
        env = dict(os.environ, PYTHONPATH=str(ROOT))
        res = subprocess.run([sys.executable, "-m", "coupler", str(ROOT / "cases" / "pipe_quick"), "--out", str(out),
                              "--quiet"], capture_output=True, text=True, env=env, timeout=600)
        assert res.returncode == 2 and "the disk is full" in res.stderr and "Traceback" not in res.stderr, res.stderr
        s = json.loads((out / "summary.json").read_text())
        assert s["status"] == "failed" and "disk is full" in s["error"]
        assert not (out / ".coupler.reserve").exists()
    finally:
        subprocess.run(["umount", str(disk)], check=True)


def test_a_second_run_into_a_live_run_s_folder_is_told_another_run_is_writing(tmp_path, cli):
    """A live run's summary says 'running': the second run must not be told that run 'stopped'
    and may be discarded with --fresh (the lock then refused both, but the first words were wrong)."""
    import fcntl

    out = tmp_path / "results"
    out.mkdir()
    (out / "summary.json").write_text(json.dumps({"status": "running"}))
    with open(out / ".coupler.lock", "a+") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        fh.write("pid 12345 on host\n")
        fh.flush()
        for extra in ((), ("--fresh",), ("--resume",)):
            res = cli(QUICK.parent, "--out", out, "--quiet", *extra)
            assert res.returncode == 2 and res.stderr.startswith("error: another run (pid 12345 on host) is writing"), \
                res.stderr
    assert json.loads((out / "summary.json").read_text())["status"] == "running"  # nobody recorded a live run
