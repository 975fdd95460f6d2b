"""A long-lived LIGGGHTS process driven through its standard input.

LIGGGHTS reads commands from stdin when started without `-in`; each block of commands
is written to a numbered file in the run's input folder (so the run can be replayed by
hand: `liggghts -in replay.in`), sent as `include FILE`, and followed by a
`print "@@done N"` marker that tells us the block has finished. Under
`mpirun -np N` rank 0 reads stdin. Any LIGGGHTS error makes it exit: we then raise an
EngineError with the log tail and the path of the input that failed.
"""
from __future__ import annotations

import collections
import os
import shutil
import subprocess
import time
from pathlib import Path
from typing import Callable

from .engine_error import EngineError

MARK = "@@done"


def find_executable(executable: str) -> str | None:
    return shutil.which(executable) if os.sep not in executable else (
        executable if os.access(executable, os.X_OK) else None)


class LiggghtsProcess:
    def __init__(self, workdir: Path, executable: str = "liggghts", ranks: int = 1,
                 on_line: Callable[[str], None] | None = None, where: str = "dem.executable"):
        self.workdir = Path(workdir).resolve()
        self.inputs = self.workdir / "inputs"
        self.inputs.mkdir(parents=True, exist_ok=True)
        self.log = self.workdir / "log.liggghts"
        self.on_line = on_line
        self.tail: collections.deque[str] = collections.deque(maxlen=40)
        self.n_blocks = 0
        exe = find_executable(executable)
        if exe is None:
            raise EngineError("LIGGGHTS", f"the binary '{executable}' ({where} in case.toml) was not found "
                              "on PATH. Install it with 'apt-get install liggghts' (or run ./setup.sh), "
                              "or set dem.executable to the full path of a LIGGGHTS 3.8 binary.")
        # LIGGGHTS block-buffers a piped stdout: line-buffer it so markers arrive on time.
        stdbuf = shutil.which("stdbuf")
        cmd = ([stdbuf, "-oL"] if stdbuf else []) + [exe, "-log", str(self.log), "-echo", "none"]
        if ranks > 1:
            mpirun = shutil.which("mpirun")
            if mpirun is None:
                raise EngineError("LIGGGHTS", f"dem.ranks = {ranks} needs 'mpirun' (Debian package "
                                  "openmpi-bin), which was not found on PATH; set dem.ranks = 1 or install it.")
            extra = ["--allow-run-as-root", "--oversubscribe"] if _is_openmpi(mpirun) else []
            cmd = [mpirun, *extra, "-np", str(ranks), *cmd]
        self.command = cmd
        (self.workdir / "replay.in").write_text(
            "# Replays this run by hand: cd here and run  liggghts -in replay.in\n")
        self.proc = subprocess.Popen(cmd, cwd=self.workdir, stdin=subprocess.PIPE, env=_clean_env(),
                                     stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     text=True, errors="replace", bufsize=1)

    def run_block(self, name: str, commands: list[str]) -> None:
        """Write `commands` to inputs/NNN_name.in, run them, return when done."""
        self.n_blocks += 1
        path = self.inputs / f"{self.n_blocks:03d}_{name}.in"
        path.write_text("\n".join(commands) + "\n")
        rel = path.relative_to(self.workdir)
        with open(self.workdir / "replay.in", "a") as fh:
            fh.write(f"include {rel}\n")
        marker = f"{MARK} {self.n_blocks}"
        try:
            self.proc.stdin.write(f"include {rel}\nprint \"{marker}\"\n")
            self.proc.stdin.flush()
        except (BrokenPipeError, OSError):
            self._fail(path, "stopped before this block could be sent.")
        while True:
            line = self.proc.stdout.readline()
            if not line:
                self.proc.wait()
                self._fail(path, f"stopped with exit code {self.proc.returncode}.")
            line = line.rstrip("\n")
            if line.strip() == marker:
                return
            self.tail.append(line)
            if line.startswith("ERROR"):
                # LIGGGHTS exits after an error; collect what it still prints.
                self._drain()
                self._fail(path, "reported an error.")
            if self.on_line:
                self.on_line(line)

    def _drain(self, timeout: float = 10.0):
        t0 = time.time()
        try:
            self.proc.stdin.close()
        except OSError:
            pass
        while time.time() - t0 < timeout:
            line = self.proc.stdout.readline()
            if not line:
                break
            self.tail.append(line.rstrip("\n"))
        try:
            self.proc.wait(timeout=max(0.1, timeout - (time.time() - t0)))
        except subprocess.TimeoutExpired:
            self.proc.kill()

    def _fail(self, path: Path, what: str):
        tail = "\n".join(list(self.tail)[-25:])
        if self.log.exists():
            log_lines = self.log.read_text(errors="replace").splitlines()[-25:]
            tail = "\n".join(log_lines) if log_lines else tail
        raise EngineError("LIGGGHTS", f"the DEM run {what} Its log: {self.log}.", input_path=path,
                          log_tail=tail)

    def close(self):
        if self.proc.poll() is None:
            try:
                self.proc.stdin.close()  # end of input ends LIGGGHTS cleanly
            except OSError:
                pass
            try:
                self.proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _is_openmpi(mpirun: str) -> bool:
    try:
        out = subprocess.run([mpirun, "--version"], capture_output=True, text=True, timeout=20).stdout
    except (OSError, subprocess.SubprocessError):
        return False
    return "Open MPI" in out or "OpenRTE" in out


def _clean_env() -> dict:
    """The coupler's own MPI (a singleton started by mpi4py) leaves OMPI_/PMIX_ variables
    that make a child `mpirun` fail at once: LIGGGHTS gets its own, clean MPI world."""
    drop = ("OMPI_", "PMIX_", "PMI_", "OPAL_", "ORTE_", "HYDRA_")
    return {k: v for k, v in os.environ.items() if not k.startswith(drop)}


def liggghts_version() -> str | None:
    """The installed Debian package's version (LIGGGHTS prints none that a script can read
    without starting a run)."""
    try:
        q = subprocess.run(["dpkg-query", "-W", "-f=${Version}", "liggghts"], capture_output=True,
                           text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return q.stdout.strip() or None
