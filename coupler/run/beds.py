"""Independent beds (dem.beds = N): the case run N times, each bed with its own
insertion seed, and one combined answer.

Why separate runs: the coupler is one MPI singleton per process (DOLFINx), so a bed is a
complete ``python -m coupler`` run of its own (the launcher a study uses too, launch.py),
in RESULTS/beds/bed_K/ as an ordinary run folder (its case in RESULTS/beds/cases/bed_K/,
with its log). The beds run in parallel up to the cores this process may use, one DEM rank
each unless the cores hold N x dem.ranks. Bed 0 uses the case's seed unchanged; bed k > 0
a prime drawn from (seed, k) far from the others (``bed_seeds``, coupler/case/seeds.py). A
failed bed is reported and the others still count; the combination (coupler/reports/bed_report.py,
the formulas in coupler/statistics/bed_statistics.py) needs two beds done, one is reported as a
one-bed run.

API for what builds on it (fidelity 'auto' choosing N, the coverage benchmark):
``run_more_beds(case, out, indices)`` runs beds by index (any index: seeds do not depend on
N) and ``combine_beds(case, out, summary)`` combines every bed found done in RESULTS/beds/.
"""
from __future__ import annotations

import contextlib
import math
import os
import re
import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from ..case.seeds import bed_seeds, seed_key
from ..errors import UserError
from . import launch
from .local import machine_cores, run_pool
from .summary_start import WARNING, engine_versions, previous_summary

BEDS_DIR, CASES_DIR = "beds", "cases"


def available_cores() -> int:
    """The cores this process may use: its affinity (a cgroup or taskset may limit it), under
    Slurm at most the job's SLURM_CPUS_PER_TASK x SLURM_NTASKS."""
    cores = machine_cores()
    per_task = os.environ.get("SLURM_CPUS_PER_TASK", "")
    if per_task.isdigit():
        tasks = os.environ.get("SLURM_NTASKS", "1")
        cores = min(cores, int(per_task) * (int(tasks) if tasks.isdigit() else 1))
    return max(1, cores)


def ranks_each(case: dict, beds: int, cores: int, fill: bool = False) -> int:
    """dem.ranks per bed: the case's when the cores hold every bed at once with them, else as
    many as an even share of the cores allows (at least 1). ``fill`` (a growing run's round of fewer
    beds than cores): an even share of the cores however few dem.ranks are, so no core idles."""
    share = max(1, cores // beds)
    return share if fill else max(1, min(case["dem"]["ranks"], share))


@dataclass
class Bed:
    """One bed as the pool and the launcher see a run (launch.Job: name, dir, results, text, ranks)."""
    index: int
    seed: int
    dir: Path  # its case folder (case.toml, run.log)
    results: Path  # its run folder
    text: str  # its case.toml
    ranks: int
    estimate_s: float = 60.0  # equal weights: every bed is the same work

    @property
    def name(self) -> str:
        return f"bed_{self.index}"


def bed_folder(out, index: int) -> Path:
    return Path(out) / BEDS_DIR / f"bed_{index}"


def bed_case_text(case: dict, index: int, seed: int, ranks: int, out, side_by_side: bool = False) -> str:
    """The case of one bed: every key as the run uses it (fidelity 'fixed'), its seed, one bed.
    ``side_by_side``: other beds run at the same time, so an mpirun of several ranks must not bind
    them (Open MPI binds 2 ranks to cores 0 and 1 in every mpirun: two beds would share them)."""
    from ..case.case import used_case_text

    c = case.to_dict()
    sec, key = seed_key(case)
    c[sec][key] = seed
    c["dem"]["beds"], c["dem"]["ranks"] = 1, ranks
    c["dem"]["max_beds"] = None  # a bed is one run: the growing is the multi-bed run's
    args = c["dem"]["launcher_args"]
    if side_by_side and ranks > 1 and c["dem"]["launcher"] == "mpirun" and not any(a.startswith("--bind") for a in args):
        c["dem"]["launcher_args"] = [*args, "--bind-to", "none"]
    c["case"]["name"] = f"{case['case']['name']}-bed{index}"
    derived = case.derived  # the thickness and executable as the run uses them, for the bed's case file
    c["dem"]["executable"] = derived.executable
    if derived.belt_thickness is not None:
        c["belt"]["thickness"] = derived.belt_thickness
    return (f"# Bed {index} of the multi-bed run in {Path(out)} (written by the coupler: edit {case.source.path}).\n"
            + used_case_text(c, case.source.path))


_RANKS_LINE = re.compile(r"^ranks = \d+$", re.M)
_CORE_LINES = re.compile(r"^(ranks|launcher_args) = .*$", re.M)  # what the cores decide


def plan(case: dict, out, indices, cores: int | None = None, write: bool = True, fill: bool = False) -> list[Bed]:
    """The beds of ``indices``, their case files written (``write``). A bed whose case folder
    holds its case with other dem.ranks keeps that file (a resumed run keeps its checkpoints).
    ``fill``: ranks_each's, for a growing run's round."""
    indices = list(indices)
    cores = cores or available_cores()
    ranks = ranks_each(case, len(indices), cores, fill)
    sec, key = seed_key(case)
    seeds = bed_seeds(case[sec][key], max(indices) + 1)
    beds = []
    for i in indices:
        where = Path(out) / BEDS_DIR / CASES_DIR / f"bed_{i}"
        text = bed_case_text(case, i, seeds[i], ranks, out, side_by_side=min(len(indices), cores // ranks) > 1)
        path = where / "case.toml"
        try:
            old = path.read_text(encoding="utf-8")
        except OSError:
            old = None
        r = ranks
        if old is not None and old != text and _CORE_LINES.sub("", old) == _CORE_LINES.sub("", text):
            text, r = old, int(_RANKS_LINE.search(old).group().split("=")[1])
        if old != text and write:
            where.mkdir(parents=True, exist_ok=True)
            path.write_text(text, encoding="utf-8")
        beds.append(Bed(i, seeds[i], where, bed_folder(out, i), text, r))
    return beds


def run_more_beds(case: dict, out, indices, quiet: bool = False, cores: int | None = None,
                  resume: bool = True, fill: bool = False) -> dict[int, str]:
    """Run the beds of ``indices`` (done ones are kept; ``resume``: one stopped with a checkpoint
    continues) in parallel; returns {index: status from its summary.json}. Ctrl-C / SIGTERM
    stops them (each records 'interrupted') and is raised again. ``fill``: plan's."""
    cores = cores or available_cores()
    beds = plan(case, out, indices, cores, fill=fill)
    jobs = []
    for bed in beds:
        st = launch.state(bed)
        if st == launch.BUSY:
            raise UserError(f"bed {bed.index} of {out} is being run by another process ({bed.results}); wait for it.")
        if st != launch.DONE:
            jobs.append((bed, launch.RESUME if (resume and st == launch.RESUME) else launch.PENDING))
    if jobs:
        stream = open(os.devnull, "w") if quiet else sys.stderr
        try:
            run_pool(jobs, cores, out=stream, label="beds")
        finally:
            if quiet:
                stream.close()
    return {bed.index: launch.summary(bed).get("status", "not run") for bed in beds}


def bed_summaries(out) -> dict[int, dict]:
    """{index: summary} of every bed folder in RESULTS/beds/ (any status)."""
    import json

    found = {}
    for p in sorted((Path(out) / BEDS_DIR).glob("bed_*/summary.json")):
        try:
            found[int(p.parent.name.split("_")[1])] = json.loads(p.read_text())
        except (OSError, ValueError, IndexError):
            continue
    return dict(sorted(found.items()))


def combine_beds(case: dict, out, summary: dict, indices=None) -> dict:
    """Combine the beds of ``indices`` (default: every bed folder there) into ``summary`` and
    write the top-level files of RESULTS (coupler/reports/bed_report.py); returns ``summary``."""
    from ..reports.bed_report import write_combined

    found = bed_summaries(out)
    if indices is not None:
        found = {i: s for i, s in found.items() if i in set(indices)}
    return write_combined(case, Path(out), summary, found)


def run_beds(case: dict, checks: list, out, quiet: bool = False, resume: bool = False, fresh: bool = False) -> dict:
    """The runner's path for dem.beds > 1: the results folder locked, the beds run, combined,
    reported (summary.json of every status, report.html)."""
    from ..reports import run_report
    from ..case.case import used_case_text
    from ..reports.results import write_summary
    from .run_folder import RunFolder

    out = Path(out)
    if not (resume or fresh):
        _refuse_to_discard(case, out)
    n = case["dem"]["beds"]
    with RunFolder(out, resume=resume):
        summary = {"case": case["case"]["name"], "kind": case["case"]["kind"], "status": "running",
                   "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "engines": engine_versions(case),
                   "checks": checks, "fidelity": case.fidelity, "_out": str(out),
                   "beds": {"requested": n}}
        shutil.copy(case.source.path, out / "case.toml")
        (out / "case_used.toml").write_text(used_case_text(case), encoding="utf-8")
        warned = [c[len(WARNING):] for c in checks if c.startswith(WARNING)]
        if warned and not quiet:
            print("\n".join(WARNING + w for w in warned), flush=True)
        write_summary(out, summary)
        t0 = time.perf_counter()
        try:
            cores = available_cores()
            r = ranks_each(case, n, cores)
            at_once = max(1, min(n, cores // r))
            said = (f"{n} independent beds, {at_once} at a time on {cores} core{'s' * (cores > 1)}, {r} DEM "
                    f"rank{'s' * (r > 1)} each: about {-(-n // at_once)} x one bed's wall time; their runs in "
                    f"{out / BEDS_DIR}")
            summary["checks"] = [*checks, said]
            if not quiet:
                print(f"{case['case']['name']}: {said}", file=sys.stderr, flush=True)
            with _render_once(out) as claim:
                run_more_beds(case, out, range(n), quiet=quiet, cores=cores, resume=resume)
                combine_beds(case, out, summary, range(n))
                if case["dem"].get("max_beds"):
                    n = _grow(case, out, summary, n, cores, quiet, t0)
                _pictures_of_one_bed(out, summary, claim)
            summary["wall_time_s"] = {**(summary.get("wall_time_s") or {}), "total": time.perf_counter() - t0}
            write_summary(out, summary)
        except KeyboardInterrupt as exc:
            summary["status"], summary["error"] = "interrupted", f"interrupted by {exc.args[0] if exc.args else 'SIGINT'}"
            write_summary(out, summary)
            exc.results = str(out)
            raise
        except UserError as exc:
            summary["status"], summary["error"] = "failed", str(exc)
            write_summary(out, summary)
            raise
        except Exception as exc:  # a bug: keep the beds and the traceback
            import traceback

            summary["status"], summary["error"] = "crashed", "".join(traceback.format_exception(exc))
            write_summary(out, summary)
            raise
        finally:
            run_report.finish(out, summary, quiet=quiet)
    return summary


def bed_pictures(bed: dict) -> list[str]:
    """One bed's pictures for the combined report, the shape of one bed: the rendered scene, the scene's
    figures (Scene.figures) and the loop's convergence, not the scene's charts (Scene.charts: made again
    from the mean's numbers)."""
    from ..reports.report_html import CONVERGENCE, RENDERED
    from ..scenes import registry

    scene = registry().get(bed.get("kind"))
    figures = scene.figures if scene else ()
    charted = {c.file for c in (scene.charts(bed) if scene and scene.charts else [])}
    return [f for f, _ in (*RENDERED, *figures, *CONVERGENCE) if f not in charted]


@contextlib.contextmanager
def _render_once(out: Path):
    """Only the first bed done renders its scene (coupler/reports/run_report.py claim_render): the
    claim file, named for this process, is passed to the beds in the environment and removed after."""
    from ..reports.run_report import RENDER_CLAIM_ENV

    claim = Path(out) / BEDS_DIR / f".render-claim-{os.getpid()}"
    before = os.environ.get(RENDER_CLAIM_ENV)
    os.environ[RENDER_CLAIM_ENV] = str(claim)
    try:
        yield claim
    finally:
        if before is None:
            os.environ.pop(RENDER_CLAIM_ENV, None)
        else:
            os.environ[RENDER_CLAIM_ENV] = before
        claim.unlink(missing_ok=True)


def _pictures_of_one_bed(out: Path, summary: dict, claim: Path | None = None) -> None:
    """Copy the pictures of one bed done to the top of RESULTS — the bed that rendered its scene
    (it took ``claim``), else the first done —, and say whose they are."""
    found = bed_summaries(out)
    done = [i for i, s in found.items() if s.get("status") == "done"]
    if not done:
        return
    try:
        rendered = Path(claim.read_text(encoding="utf-8").strip()) if claim else None
    except OSError:
        rendered = None
    pick = next((i for i in done if rendered is not None and bed_folder(out, i).resolve() == rendered.resolve()),
                done[0])
    src = bed_folder(out, pick)
    copied = [name for name in bed_pictures(found[pick]) if (src / name).is_file()]
    for name in copied:
        shutil.copy(src / name, out / name)
    if copied:
        summary["beds"]["pictures_from"] = f"bed_{pick}"




STOPPED = {"max_beds": "dem.max_beds", "max_wall_hours": "case.max_wall_hours"}


def _scene_regex(kind: str, hook: str, default: str | None):
    """The scene plug-in's regex ``hook`` (Scene.target_outputs, .target_groups) compiled, else ``default``'s."""
    from ..scenes import registry

    scene = registry().get(kind)
    pattern = getattr(scene, hook) if scene is not None else None
    pattern = pattern or default
    return re.compile(pattern) if pattern else None


def target_outputs(kind: str):
    """The scene's outputs a growing run must know to dem.target_error (its plug-in's regex)."""
    return _scene_regex(kind, "target_outputs", r"^$")


def target_groups(kind: str):
    """The scene's groups of like outputs (its plug-in's regex, group 1 naming the group), or None."""
    return _scene_regex(kind, "target_groups", None)


# An output of a group (a station's rolls, an idler's bearings) smaller than this share of the group's
# largest is judged against that share of the largest: a roll that carries 1 % of a station is no design
# quantity on its own (a bearing is chosen by the set's largest load, the station's total goes to the
# main resistance), and its relative error alone would grow a run to dem.max_beds while every other
# output met its target (a pipe's 150 deg roll, 20 N of 2.2 kN: 2 -> 8 beds). A tenth keeps the seed
# scene's outer wing bearings (16 % of the centre roll's) on their own target.
GROUP_FLOOR = 0.1


def relative_errors(summary: dict, kind: str | None = None) -> dict[str, float]:
    """{output: its combined standard error / its scale} over the scene's target outputs; the scale is
    |mean|, at least GROUP_FLOOR x the largest |mean| of its group (Scene.target_groups)."""
    kind = kind or summary.get("kind")
    judged, groups = target_outputs(kind), target_groups(kind)
    outputs = (summary.get("beds") or {}).get("outputs", {})
    largest: dict[str, float] = {}
    member = {}
    for path, o in outputs.items():
        g = groups.match(path) if groups is not None else None
        if g and o.get("mean") is not None:
            member[path] = g.group(1)
            largest[g.group(1)] = max(largest.get(g.group(1), 0.0), abs(o["mean"]))
    rel = {}
    for path, o in outputs.items():
        mean, se = o.get("mean"), o.get("se")
        # an output consistent with zero has no relative error to meet (the flexure resistance of a
        # one-way run is 0 up to round-off: it grew such a run to dem.max_beds)
        if not judged.match(path) or mean is None or se is None or abs(mean) <= 2 * se:
            continue
        scale = max(abs(mean), GROUP_FLOOR * largest.get(member.get(path), 0.0))
        rel[path] = abs(se) / scale
    return rel


def worst_relative_error(summary: dict, kind: str | None = None) -> tuple[str | None, float]:
    """(output, its relative error) of the output known worst (relative_errors)."""
    return max(relative_errors(summary, kind).items(), key=lambda kv: kv[1], default=(None, 0.0))


def beds_needed(summary: dict, kind: str | None, n: int, target: float) -> int:
    """Beds the outputs need to meet ``target``, by the standard error's 1/sqrt(N): for each output
    missing it, N x (error / target)^2, the largest of them (at least N + 1 when one misses). The
    scatter of N beds is itself an estimate (from 2 beds, of one degree of freedom): the next round
    judges again on all the beds it has, so an estimate that fell short is followed by another round."""
    need = n
    for rel in relative_errors(summary, kind).values():
        if rel > target:
            need = max(need, n + 1, math.ceil(n * (rel / target) ** 2 - 1e-9))
    return need


def _grow(case, out, summary, n, cores, quiet, t0) -> int:
    """Add rounds of beds while an output misses dem.target_error, each round the beds the measured
    scatter says are missing (beds_needed), up to dem.max_beds and case.max_wall_hours; each round and
    why the growing stopped go into summary['beds']['rounds'] / ['grown_by']. Returns the number of beds
    run. A round of fewer beds than cores gives each an even share of the cores as DEM ranks
    (ranks_each's ``fill``): one bed on 2 ranks took 0.58 x the wall time of two beds side by side on
    one rank each (docs/beds_vs_ranks.csv), so a grown 3-bed run costs about 1.6 x a 2-bed one, not 2 x."""
    from ..reports.results import write_summary

    kind = case["case"]["kind"]
    target, most = case["dem"]["target_error"], case["dem"]["max_beds"]
    budget = 3600.0 * case["case"]["max_wall_hours"]
    rounds = [{"beds": n, "worst": worst_relative_error(summary, kind), "wall_s": time.perf_counter() - t0}]
    why = None
    while why is None:
        name, rel = rounds[-1]["worst"]
        per_round = rounds[-1]["wall_s"] / len(rounds)
        if target is None or rel <= target:
            why = "target_error"
        elif n >= most:
            why = "max_beds"
        elif time.perf_counter() - t0 + per_round > budget:
            why = "max_wall_hours"
        else:
            more = list(range(n, min(most, beds_needed(summary, kind, n, target))))
            if not quiet:
                print(f"{case['case']['name']}: {name} known to {100 * rel:.2f} % with {n} beds (target "
                      f"{100 * target:g} %): {len(more)} more", file=sys.stderr, flush=True)
            run_more_beds(case, out, more, quiet=quiet, cores=cores, fill=True)
            n = more[-1] + 1
            combine_beds(case, out, summary, range(n))
            rounds.append({"beds": n, "worst": worst_relative_error(summary, kind), "wall_s": time.perf_counter() - t0})
            write_summary(out, summary)
    summary["beds"]["rounds"] = [{"beds": r["beds"], "worst_output": r["worst"][0],
                                  "worst_relative_error": r["worst"][1], "wall_s": r["wall_s"]} for r in rounds]
    summary["beds"]["grown_by"] = why
    summary["beds"]["group_floor"] = GROUP_FLOOR
    if why != "target_error" and not quiet:
        name, rel = rounds[-1]["worst"]
        print(f"NOTE: {name} is known to {100 * rel:.2f} % with {n} beds, short of dem.target_error "
              f"({100 * target:g} %): the run stopped growing at {STOPPED[why]}", file=sys.stderr, flush=True)
    return n


def _refuse_to_discard(case: dict, out: Path) -> None:
    """A stopped multi-bed run whose beds could continue is not wiped without being asked."""
    if previous_summary(out).get("status") in (None, "done") or not (out / BEDS_DIR).is_dir():
        return
    stopped = [b.index for b in plan(case, out, range(case["dem"]["beds"]), write=False) if launch.state(b) == launch.RESUME]
    if stopped:
        raise UserError(f"the multi-bed run in {out} stopped with bed(s) {', '.join(map(str, stopped))} able to "
                        f"continue (summary.json says '{previous_summary(out).get('status')}'): add --resume to "
                        "continue them (finished beds are kept), or --fresh to discard every bed and start again.")
