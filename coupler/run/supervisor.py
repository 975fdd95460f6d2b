"""The run's watcher: ``python -m coupler CASE`` does its work in a child process and records how
that child ended.

Why: a run can die where its own Python cannot say so: a C library calling ``exit()``, a fatal
signal, PETSc's MPI_Abort, SIGKILL, the out-of-memory killer. Such a death used to leave
summary.json at 'running' until the next command touched the folder, and once in a fresh
machine's test suite it left nothing at all on stderr. The watcher loads no engine (no DOLFINx,
no MPI), so nothing of the engines' can take it down; it

- forwards the stop signals (SIGINT, SIGTERM, SIGHUP, SIGABRT) to the child once each (the child
  runs in its own process group, so a terminal's Ctrl-C reaches it through here only, not twice);
- passes the child's stderr through and keeps its last lines;
- when the child has ended and summary.json still says 'running', records the run as 'crashed'
  with the exit status (or the signal) and those last lines, and says so in one paragraph;
- says in one paragraph any failed end that printed nothing itself.

It exits with the child's code (128 + N for a signal N). The child knows it is watched by
``COUPLER_SUPERVISED`` (the watcher's pid); it dies with the watcher (PR_SET_PDEATHSIG), so a
SIGKILL of the watcher is a SIGKILL of the run, as before (what --resume is for).
"""
from __future__ import annotations

import collections
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from .watched import ENV, status_of

FORWARDED = ("SIGINT", "SIGTERM", "SIGHUP", "SIGABRT")
TAIL_LINES = 30


def signal_name(code: int) -> str | None:
    """The signal a child's return code (negative: killed; 129-159: the shell's 128 + N) names."""
    n = -code if code < 0 else code - 128 if 128 < code < 160 else None
    if n is None:
        return None
    try:
        return signal.Signals(n).name
    except ValueError:
        return f"signal {n}"


def how_it_ended(code: int) -> str:
    return f"killed by {signal_name(code)}" if code < 0 else f"exit status {code}"


class _Tee(threading.Thread):
    """Copies the child's stderr to ours as it comes, keeping the last lines."""

    def __init__(self, stream):
        super().__init__(name="coupler-stderr", daemon=True)
        self.stream, self.tail, self.seen = stream, collections.deque(maxlen=TAIL_LINES), 0
        self._part = b""

    def run(self):
        out = getattr(sys.stderr, "buffer", None)
        fd = self.stream.fileno()
        while True:
            try:
                chunk = os.read(fd, 65536)
            except OSError:
                break
            if not chunk:
                break
            self.seen += len(chunk)
            if out is not None:
                try:
                    out.write(chunk)
                    out.flush()
                except (OSError, ValueError):  # our stderr is gone (a closed terminal): keep reading
                    out = None
            lines = (self._part + chunk).split(b"\n")
            self._part = lines.pop()
            self.tail.extend(ln.decode(errors="replace") for ln in lines)
        if self._part:
            self.tail.append(self._part.decode(errors="replace"))

    def last_words(self) -> str:
        return "\n".join(ln.rstrip() for ln in self.tail if ln.strip())


def supervise(argv: list[str], out: Path | None) -> int:
    """Run ``python -m coupler ARGV`` as a watched child; ``out``: its results folder (None when
    the arguments name none, e.g. a bad command line: the child says what is wrong)."""
    env = dict(os.environ, **{ENV: str(os.getpid())})
    t0 = time.monotonic()
    try:
        child = subprocess.Popen([sys.executable, "-m", "coupler", *argv], env=env, stderr=subprocess.PIPE,
                                 process_group=0)
    except OSError as exc:
        print(f"error: the coupler could not start its run process ({sys.executable}: {exc.strerror}).",
              file=sys.stderr)
        return 2
    tee = _Tee(child.stderr)
    tee.start()

    def forward(signum, frame):
        try:
            child.send_signal(signum)
        except OSError:
            pass

    previous = {}
    for name in FORWARDED:
        try:
            previous[name] = signal.signal(getattr(signal, name), forward)
        except (ValueError, OSError):  # not the main thread
            pass
    try:
        code = child.wait()
    finally:
        for name, handler in previous.items():
            signal.signal(getattr(signal, name), handler)
    tee.join(timeout=5.0)  # an orphaned grandchild may hold the pipe: do not wait for it
    said = _record(out, code, tee.last_words(), time.monotonic() - t0)
    if said:
        _say(said)
    elif code != 0 and tee.seen == 0:
        _say(f"error: the coupler's run process ended with {how_it_ended(code)} without a word"
             + (f"; its results folder is {out}" if out else "") + ".")
    return code if code >= 0 else 128 + (-code)


def _say(text: str) -> None:
    try:
        print(text, file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass


def _record(out: Path | None, code: int, last_words: str, seconds: float) -> str | None:
    """The run's record when the child left summary.json at 'running': written as 'crashed'."""
    if out is None or status_of(Path(out) / "summary.json") != "running":
        return None  # the run recorded its own end (or never started one)
    from .run_folder import record_dead_run  # only now: it loads numpy (0.1 s), which a run that ended well never needs

    how = how_it_ended(code)
    said = record_dead_run(out, how, last_words=last_words, watched=True)
    if said is None:
        return None
    words = f" Its last lines on stderr:\n{last_words}" if last_words else " It printed nothing on stderr."
    return (f"error: the run ended after {seconds:.0f} s without recording its end ({how}): it died below Python "
            f"(a C library's exit, a fatal signal, MPI_Abort, a kill). summary.json in {out} now says 'crashed'; "
            f"the results written before are kept there." + words)
