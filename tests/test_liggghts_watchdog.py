"""The coupler's own handling of a DEM process that hangs, exits or errs, with small fake
executables (shell scripts standing in for LIGGGHTS: this tests our error handling, not
LIGGGHTS), plus one real-binary check: a LIGGGHTS that stops printing without exiting is
killed after `silence_timeout` seconds, with every process it started, and the EngineError
names the block, the time and the case key to raise."""
import os
import shutil
import time

import pytest

from conftest import need

from adapters.engine_error import EngineError
from adapters.liggghts_process import LiggghtsProcess, liggghts_version

# Process start-up, SIGTERM and reaping on a loaded 2-core machine.
MARGIN = 5.0


def fake(tmp_path, body, name="fake_liggghts"):
    path = tmp_path / name
    path.write_text("#!/bin/sh\n" + body)
    path.chmod(0o755)
    return str(path)


def gone(pid, wait=MARGIN):
    """True once `pid` no longer runs (a zombie left to be reaped counts as gone)."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < wait:
        try:
            with open(f"/proc/{pid}/stat") as fh:
                if fh.read().rsplit(")", 1)[1].split()[0] == "Z":
                    return True
        except OSError:
            return True
        time.sleep(0.05)
    return False


def read_pid(path, wait=MARGIN):
    t0 = time.monotonic()
    while time.monotonic() - t0 < wait:
        if path.exists() and path.read_text().strip():
            return int(path.read_text())
        time.sleep(0.05)
    raise AssertionError(f"{path} was not written")


def test_silent_process_is_killed_with_its_children(tmp_path):
    # Reads its input, then waits for ever on two children: one in its process group and
    # one that left it (as mpirun's ranks may).
    exe = fake(tmp_path, 'echo "fake LIGGGHTS"\n'
                         'sleep 600 &\necho $! > "$PWD/child.pid"\n'
                         "setsid -w sh -c 'echo $$ > \"$PWD/escaped.pid\"; exec sleep 600' &\n"
                         "read line\nwait\n")
    work = tmp_path / "run"
    proc = LiggghtsProcess(work, exe, silence_timeout=1.0)
    t0 = time.monotonic()
    with pytest.raises(EngineError) as err:
        proc.run_block("settle", ["run 1000"])
    elapsed = time.monotonic() - t0
    assert 1.0 <= elapsed < 1.0 + MARGIN
    msg = str(err.value)
    assert "printed nothing for 1 s" in msg and "001_settle" in msg
    assert "dem.silence_timeout" in msg and "case.toml" in msg and "hung" in msg
    assert err.value.input_path == work / "inputs" / "001_settle.in"
    assert "fake LIGGGHTS" in err.value.log_tail
    assert proc.proc.poll() is not None
    assert gone(read_pid(work / "child.pid"))
    assert gone(read_pid(work / "escaped.pid"))
    proc.close()  # nothing left to close: must not hang or raise


def test_silence_is_measured_from_the_last_line(tmp_path):
    # Prints a line every 0.3 s for 1.5 s (longer than the timeout), then goes silent.
    exe = fake(tmp_path, "read line\nfor i in 1 2 3 4 5 6; do echo \"Step $i\"; sleep 0.3; done\n"
                         "exec sleep 600\n")
    seen = []
    proc = LiggghtsProcess(tmp_path / "run", exe, on_line=seen.append, silence_timeout=1.0)
    t0 = time.monotonic()
    with pytest.raises(EngineError, match="printed nothing for 1 s"):
        proc.run_block("flow", ["run 1000"])
    elapsed = time.monotonic() - t0
    assert seen == [f"Step {i}" for i in range(1, 7)]
    assert 1.5 + 1.0 - 0.1 <= elapsed < 1.5 + 1.0 + MARGIN
    assert proc.proc.poll() is not None


# Answers every `print "..."` line with its text, like LIGGGHTS' print command.
ECHO = ('while IFS= read -r line; do\n  case "$line" in\n'
        '    print*) m=${line#print \\"}; echo "${m%\\"}";;\n'
        '    include*) echo "running ${line#include }";;\n  esac\ndone\n')


@pytest.mark.parametrize("timeout", [5.0, None])
def test_markers_and_lines_unchanged(tmp_path, timeout):
    seen = []
    proc = LiggghtsProcess(tmp_path / "run", fake(tmp_path, ECHO), on_line=seen.append,
                           silence_timeout=timeout)
    proc.run_block("a", ["run 1"])
    proc.run_block("b", ["run 2"])
    assert seen == ["running inputs/001_a.in", "running inputs/002_b.in"]
    assert list(proc.tail) == seen  # markers are not part of the tail
    proc.close()
    assert proc.proc.returncode == 0


def test_exit_code_failure_unchanged(tmp_path):
    proc = LiggghtsProcess(tmp_path / "run", fake(tmp_path, 'read line\necho "bye"\nexit 3\n'),
                           silence_timeout=5.0)
    with pytest.raises(EngineError, match="stopped with exit code 3") as err:
        proc.run_block("a", ["run 1"])
    assert "bye" in err.value.log_tail


def test_error_line_unchanged(tmp_path):
    exe = fake(tmp_path, 'read line\necho "ERROR: Unknown command"\necho "after"\nexit 1\n')
    proc = LiggghtsProcess(tmp_path / "run", exe, silence_timeout=5.0)
    with pytest.raises(EngineError, match="reported an error") as err:
        proc.run_block("a", ["bad"])
    assert "ERROR: Unknown command" in err.value.log_tail and "after" in err.value.log_tail


def test_bad_timeout_rejected(tmp_path):
    with pytest.raises(ValueError, match="silence_timeout"):
        LiggghtsProcess(tmp_path / "run", fake(tmp_path, ECHO), silence_timeout=-1)


def test_silent_mpirun_ranks_are_killed(tmp_path):
    need("mpirun")
    exe = fake(tmp_path, 'echo "rank up"\necho $$ > "$PWD/rank.$OMPI_COMM_WORLD_RANK.pid"\n'
                         "exec sleep 600\n")
    work = tmp_path / "run"
    proc = LiggghtsProcess(work, exe, ranks=2, silence_timeout=3.0)
    with pytest.raises(EngineError, match="printed nothing for 3 s"):
        proc.run_block("settle", ["run 1000"])
    assert proc.proc.poll() is not None
    for r in (0, 1):
        assert gone(read_pid(work / f"rank.{r}.pid"))


def test_real_liggghts_hang_is_killed(tmp_path):
    need("liggghts")
    """The real binary, held up by `shell sleep` (prints nothing while it waits)."""
    proc = LiggghtsProcess(tmp_path / "run", "liggghts", silence_timeout=1.0)
    proc.run_block("ok", ['print "hello"'])
    t0 = time.monotonic()
    with pytest.raises(EngineError, match="dem.silence_timeout"):
        proc.run_block("hang", ["shell sleep 600"])
    assert time.monotonic() - t0 < 1.0 + MARGIN
    assert proc.proc.poll() is not None


def test_version_from_the_binary():
    need("liggghts")
    v = liggghts_version()
    assert v is not None and "3.8" in v
    assert liggghts_version(shutil.which("liggghts")) == v


def test_version_of_a_missing_or_silent_binary(tmp_path):
    assert liggghts_version(str(tmp_path / "no-such-liggghts")) is None
    assert liggghts_version("no-such-liggghts-on-path") is None
    assert liggghts_version(fake(tmp_path, "exit 1\n")) is None
    assert os.listdir(tmp_path) == ["fake_liggghts"]  # asking writes no files here


def test_launcher_command_lines():
    """What goes before LIGGGHTS for dem.ranks > 1: mpirun with the extra arguments before -np
    (a hostfile, a mapping), or srun inside a Slurm allocation."""
    from adapters.liggghts_process import launch_command

    need("mpirun")  # the project installs it: its absence fails here, the branch is not left out
    cmd = launch_command("mpirun", 4, ("--hostfile", "/h", "--map-by", "node"))
    assert cmd[0].endswith("mpirun") and cmd[-2:] == ["-np", "4"] and cmd.index("--hostfile") < cmd.index("-np")
    with pytest.raises(ValueError):
        launch_command("mpiexec.hydra", 2)
    if shutil.which("srun") is None:
        with pytest.raises(EngineError, match="dem.launcher = 'srun' needs 'srun'"):
            launch_command("srun", 2)


def test_launcher_arguments_reach_mpirun(tmp_path):
    need("mpirun")
    """Two ranks under mpirun with arguments of the case (a hostfile naming this machine):
    each rank runs and the blocks come back as before. Rank 0 answers a block only once rank 1
    has written its file (as LIGGGHTS' ranks meet in every run): without that, rank 0 could end
    the block before rank 1 had started (seen once in CI); a rank 1 that never runs leaves the
    block unanswered and the watchdog's 20 s silence fails the test."""
    hosts = tmp_path / "hosts"
    hosts.write_text("localhost slots=2\n")
    exe = fake(tmp_path, 'echo "rank $OMPI_COMM_WORLD_RANK up" > "$PWD/rank.$OMPI_COMM_WORLD_RANK"\n'
                         'while read -r line; do case "$line" in print*) [ "$OMPI_COMM_WORLD_RANK" = 0 ] && '
                         '{ while [ ! -e "$PWD/rank.1" ]; do sleep 0.05; done; '
                         'echo "${line#print }" | tr -d \'"\'; };; esac; done\n')
    work = tmp_path / "run"
    proc = LiggghtsProcess(work, exe, ranks=2, silence_timeout=20.0, launcher_args=("--hostfile", str(hosts)))
    try:
        assert "--hostfile" in proc.command and str(hosts) in proc.command
        proc.run_block("a", ["run 1"])
        assert (work / "rank.0").exists() and (work / "rank.1").exists()
    finally:
        proc.close()
