"""The child's side of the run's watcher (coupler/run/supervisor.py): whether this process is
watched, the pid the user knows the run by, and dying with the watcher."""
from __future__ import annotations

import json
import os
import signal
from pathlib import Path

ENV = "COUPLER_SUPERVISED"  # set by the watcher to its pid in the child's environment


def supervised() -> bool:
    """This process is the watched child of a watcher."""
    return bool(os.environ.get(ENV))


def watcher_pid() -> int:
    """The pid a user knows the run by: the watcher's when watched, else this process's."""
    v = os.environ.get(ENV, "")
    return int(v) if v.isdigit() else os.getpid()


def die_with_watcher() -> None:
    """Called first thing in the child: the kernel SIGKILLs it when the watcher dies (Linux's
    PR_SET_PDEATHSIG), so killing the watcher kills the run, as killing the coupler always did."""
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)
    except (OSError, AttributeError):
        return
    if os.getppid() != watcher_pid():  # the watcher died before prctl took effect (or ENV was set by
        return  # hand): the run goes on unwatched, as every run did before


def status_of(path: Path):
    """The 'status' a summary.json holds, or None (no file, not JSON): plain JSON, no numpy, so the
    watcher can ask it as cheaply as run_folder does."""
    try:
        return json.loads(Path(path).read_text()).get("status")
    except (OSError, ValueError, AttributeError):
        return None
