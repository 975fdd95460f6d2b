"""The local executor of a study's runs (coupler/study/) and of one run's independent beds
(beds.py): a pool that keeps the machine's cores busy with runs (launch.py), counting
each run's dem.ranks (LIGGGHTS' MPI ranks; the coupler process itself waits while
LIGGGHTS runs, and LIGGGHTS waits while the FE solves), never more than the cores.

Progress: a line when a run starts and ends, and every ``every`` seconds one line with
each running run's share done and the study's, and an ETA. The runs' weights are the
budget's DEM estimates (coupler/preflight/budget.py), so a long run counts for more than a short.
"""
from __future__ import annotations

import os
import signal
import sys
import time

from ..errors import UserError
from ..progress import Progress
from .run_folder import record_dead_run
from .launch import Launched, log_tail, outcome

clock = Progress._clock


def _signal_name(n: int) -> str:
    try:
        return signal.Signals(n).name
    except ValueError:
        return f"signal {n}"


def machine_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))  # what this process may use (a cgroup or taskset may limit it)
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def run_pool(jobs, cores: int, start=Launched, out=None, poll: float = 0.5, every: float = 10.0,
             now=time.monotonic, sleep=time.sleep, label: str = "study") -> dict:
    """Run ``jobs`` [(Run, how)] with at most ``cores`` DEM ranks at once (a run of N beds
    counts its N x dem.ranks, at most all the cores: its beds share what it gets); returns
    {run name: exit code}. Ctrl-C / SIGTERM stops the running runs (each records
    'interrupted' and keeps its checkpoint) and is raised again. ``label`` heads the lines."""
    out = out or sys.stderr
    big = [r for r, _ in jobs if r.ranks > cores]
    if big:
        raise UserError(f"run '{big[0].name}' needs dem.ranks = {big[0].ranks} cores and this executor has {cores} "
                        f"(--cores); lower dem.ranks in the study, or run it with --executor slurm.")
    def need(run):
        return max(run.ranks, min(getattr(run, "cpus", run.ranks), cores))

    queue, running, codes = list(jobs), [], {}
    weight = {r.name: max(r.estimate_s, 1.0) for r, _ in jobs}
    total, done_w = sum(weight.values()) or 1.0, 0.0
    t0, last = now(), now()

    def say(text):
        print(f"[{label} {clock(now() - t0)}] {text}", file=out, flush=True)

    try:
        while queue or running:
            free = cores - sum(need(j.run) for j in running)
            for run, how in list(queue):  # in order; a smaller run may fill cores a larger one cannot
                if need(run) <= free:
                    queue.remove((run, how))
                    running.append(start(run, how))
                    free -= need(run)
                    say(f"{run.name}: started ({'resumed from its checkpoint' if how == 'resume' else 'from the start'}, "
                        f"{need(run)} core{'s' * (need(run) > 1)}; {len(codes) + len(running)}/{len(jobs)})")
            for job in list(running):
                rc = job.poll()
                if rc is None:
                    continue
                running.remove(job)
                codes[job.run.name] = rc
                done_w += weight[job.run.name]
                # a run killed outright (SIGKILL, out of memory, a crash below Python) wrote no record: its exit does
                record_dead_run(job.run.results, f"exit code {rc}" if rc >= 0 else f"killed by {_signal_name(-rc)}")
                say(f"{job.run.name}: {outcome(job.run)}")
                if rc not in (0, 2):  # a crash: show its last lines here, not only in the log
                    print(log_tail(job.log), file=out)
            if running and now() - last >= every:
                last = now()
                part = sum(weight[j.run.name] * j.fraction() for j in running)
                frac = (done_w + part) / total
                el = now() - t0
                eta = el * (1 - frac) / frac if frac > 0.01 else float("nan")
                each = ", ".join(f"{j.run.name} {100 * j.fraction():.0f} %" for j in running)
                say(f"{len(codes)}/{len(jobs)} finished, running: {each}; {label} {100 * frac:.0f} % done, "
                    f"ETA {clock(eta)}")
            if queue or running:
                sleep(poll)
    except KeyboardInterrupt:
        if running:
            say(f"stopping {len(running)} running run(s): " + ", ".join(j.run.name for j in running))
        for job in running:
            codes[job.run.name] = job.stop()
        raise
    return codes
