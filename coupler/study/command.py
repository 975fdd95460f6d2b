"""``coupler study``: the subcommand's arguments and what each form does.

    coupler study STUDY_DIR [--dry-run] [--executor local|slurm] [--cores N]
    coupler study STUDY_DIR --task ID      one run (a Slurm array task: ID = $SLURM_ARRAY_TASK_ID)
    coupler study collect STUDY_DIR        study.csv, charts, study.html

Every run's case is validated before anything starts; done runs are skipped, stopped
runs with a checkpoint of the same case resume, the others start from the beginning.
"""
from __future__ import annotations

import argparse
import signal
import sys

from ..errors import UserError
from ..run.launch import BUSY, DONE, state
from . import runs as R
from . import toml_out

USAGE = """\
  coupler study STUDY_DIR [--executor local|slurm] [--cores N]   run the runs that are not done
  coupler study STUDY_DIR --dry-run                              list the runs and their estimated cost
  coupler study STUDY_DIR --task ID                              run one run (a Slurm array task)
  coupler study collect STUDY_DIR                                gather the runs into study.csv, charts, study.html
"""


def _parser():
    p = argparse.ArgumentParser(prog="coupler study", usage=USAGE, add_help=True)
    p.add_argument("study_dir", metavar="STUDY_DIR")
    p.add_argument("rest", nargs="?", help=argparse.SUPPRESS)
    p.add_argument("--dry-run", action="store_true", help="list the runs and their estimated cost, run nothing")
    p.add_argument("--executor", choices=("local", "slurm"), default="local")
    p.add_argument("--cores", type=int, help="cores the local pool may fill (default: this machine's)")
    p.add_argument("--task", metavar="ID", help="run the run with this index (a Slurm array task id)")
    return p


def main(argv) -> int:
    from ..run.stop_signals import STOP_SIGNALS, Terminated
    from ..run.stop_signals import on_signal as _on_signal
    from .spec import load_study

    args = _parser().parse_args(argv)
    if args.study_dir == "collect":
        return _collect(args.rest)
    if args.rest:
        raise UserError(f"unexpected argument '{args.rest}'; see coupler study --help")
    study = load_study(args.study_dir)
    if args.task is not None:
        specs = [_task_spec(study, args.task)]
    else:
        specs = study.runs
    runs = R.prepare(study, write=not args.dry_run)  # every run validated, even for one task: a bad study fails everywhere alike
    runs = [r for r in runs if r.spec in specs]
    states = {r.name: state(r) for r in runs}
    if args.dry_run:
        return _dry_run(study, runs, states, args.cores)
    if args.executor == "slurm" and args.task is None:
        return _slurm(study, runs, states)
    previous = {n: signal.signal(getattr(signal, n), _on_signal) for n in STOP_SIGNALS}
    try:
        return _local(study, runs, states, args.cores, one=args.task is not None)
    except KeyboardInterrupt as exc:
        what = exc.args[0] if isinstance(exc, Terminated) and exc.args else "SIGINT"
        print(f"interrupted ({what}): the running runs were stopped (their summary.json says 'interrupted'); "
              f"run 'coupler study {study.dir}' again to continue: done runs are skipped, stopped ones resume "
              "from their last checkpoint.", file=sys.stderr)
        return 128 + getattr(signal, what).value
    finally:
        for n, h in previous.items():
            signal.signal(getattr(signal, n), h)


def _task_spec(study, task):
    if not task.isdigit() or int(task) >= len(study.runs):
        raise UserError(f"--task {task!r}: the study {study.path} has runs 0 to {len(study.runs) - 1} (a Slurm array "
                        "task id); is SLURM_ARRAY_TASK_ID set, and was the script written for this study?")
    return study.runs[int(task)]


def _local(study, runs, states, cores, one=False) -> int:
    from ..run.local import machine_cores, run_pool

    for r in runs:
        if states[r.name] in (DONE, BUSY):
            print(f"{r.name}: " + ("done, skipped" if states[r.name] == DONE else
                                   "another process is running it, skipped"), file=sys.stderr)
    jobs = [(r, states[r.name]) for r in runs if states[r.name] not in (DONE, BUSY)]
    if not jobs:
        print(f"study {study.name}: nothing to run" + ("" if one else f"; collect with: coupler study collect "
                                                                       f"{study.dir}"), file=sys.stderr)
        return 0
    if cores is not None and cores < 1:
        raise UserError(f"--cores {cores}: give at least 1")
    # an array task owns its allocation: its run takes exactly the task's slots
    codes = run_pool(jobs, max(r.cpus for r, _ in jobs) if one else (cores or machine_cores()))
    bad = {n: c for n, c in codes.items() if c != 0}
    print(f"study {study.name}: {len(codes) - len(bad)} of {len(codes)} runs done"
          + (f", not done: {', '.join(bad)} (see each run's run.log)" if bad else "")
          + ("" if one else f"; collect with: coupler study collect {study.dir}"), file=sys.stderr)
    return 1 if bad else 0


def _dry_run(study, runs, states, cores) -> int:
    from .collect import label, study_keys, _units
    from ..run.local import clock, machine_cores

    units = _units(study)
    keys = study_keys(study)
    print(f"study {study.name} ({study.path}): {len(runs)} runs, base case {study.base_origin}")
    if study.fixed:
        print("in every run: " + ", ".join(f"{k} = {toml_out.value(v)}" for k, v in study.fixed.items()))
    head = ["#", "run", *[label(k, units.get(k, "")) for k in keys], "state", "ranks", "particles", "dofs",
            "DEM steps", "DEM est."]
    body = [[str(r.index), r.name, *[f"{r.spec.values[k]:g}" if isinstance(r.spec.values.get(k), float)
                                     else str(r.spec.values.get(k, "")) for k in keys],
             states[r.name], str(r.ranks), str(r.estimate.particles if r.estimate else "?"),
             str(r.estimate.dofs if r.estimate else "?"), str(r.estimate.steps if r.estimate else "?"),
             "≤ " + clock(r.estimate_s)] for r in runs]
    width = [max(len(x) for x in col) for col in zip(head, *body)]
    for line in [head, *body]:
        print("  ".join(x.ljust(w) for x, w in zip(line, width)).rstrip())
    todo = [r for r in runs if states[r.name] not in (DONE, BUSY)]
    core_s = sum(r.estimate_s * r.cpus for r in todo)  # a run of N beds is N runs' DEM
    n = cores or machine_cores()
    print(f"to run: {len(todo)} of {len(runs)}; DEM at most about {core_s / 3600:.2f} core-hours "
          f"(the budget's upper bound, coupler/preflight/budget.py), about {clock(core_s / n)} on {n} cores")
    return 0


def _slurm(study, runs, states) -> int:
    from . import slurm

    todo = [r for r in runs if states[r.name] not in (DONE, BUSY)]
    if not todo:
        print(f"study {study.name}: every run is done or running; nothing to submit", file=sys.stderr)
        return 0
    paths = slurm.write_scripts(study, todo)
    ids = slurm.submit(paths)
    for p, jid in zip(paths, ids or [None] * len(paths)):
        print(f"{p}: " + (f"submitted as job {jid} (squeue -j {jid}; sacct -j {jid})" if jid else
                          "written; sbatch is not on PATH here: submit it with 'sbatch " + str(p) + "' on the cluster"))
    print(f"afterwards: coupler study collect {study.dir}")
    return 0


def _collect(study_dir) -> int:
    from .collect import collect

    if not study_dir:
        raise UserError("usage: coupler study collect STUDY_DIR")
    got = collect(study_dir)
    done = sum(r["status"] == "done" for r in got["rows"])
    print(f"{got['csv']}: {len(got['rows'])} runs ({done} done)")
    for p in got["charts"]:
        print(p)
    print(got["page"])
    return 0
