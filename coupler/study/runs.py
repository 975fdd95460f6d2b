"""Each run of a study as a case folder STUDY_DIR/runs/NAME/ (case.toml; results/ as for
any case), validated before anything starts (the state each run is in: coupler/run/launch.py).

A run's case is the base case with the study's [set] and the run's values put in. Every
run is validated with the loader and pre-flight every case goes through (coupler.case.case,
coupler.run.runner), in a scratch folder first, so that a bad value stops the study before
any run folder is touched; an error names the study file and the key it came from.
A case.toml is rewritten only when its text changes: an unchanged file keeps its runs
"done" and its checkpoints resumable (they carry the case file's fingerprint).
"""
from __future__ import annotations

import copy
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

from ..preflight.budget import Estimate
from ..errors import CaseError, UserError
from . import toml_out
from .spec import RunSpec, Study


@dataclass
class Run:
    spec: RunSpec
    dir: Path  # the case folder
    text: str  # its case.toml
    case: dict  # validated
    estimate: Estimate | None
    checks: list[str]

    @property
    def name(self):
        return self.spec.name

    @property
    def index(self):
        return self.spec.index

    @property
    def ranks(self) -> int:
        return int(self.case["dem"]["ranks"])

    @property
    def cpus(self) -> int:
        """Cores the run asks for: dem.ranks for each of its dem.beds independent beds."""
        return self.ranks * int(self.case["dem"].get("beds", 1))

    @property
    def results(self) -> Path:
        return self.dir / "results"

    @property
    def estimate_s(self) -> float:
        """The budget's DEM estimate: an upper bound, used as each run's weight in the ETA."""
        return 3600.0 * self.estimate.dem_wall_hours if self.estimate else 60.0


def case_data(study: Study, spec: RunSpec) -> dict:
    data = copy.deepcopy(study.base_data)
    for key, v in {**study.fixed, **spec.values}.items():
        sec, k = key.split(".")
        if not isinstance(data.setdefault(sec, {}), dict):
            raise CaseError(study.path, key, v, f"a key of the table [{sec}]", f"a base case whose '{sec}' is not a table")
        data[sec][k] = v
    data.setdefault("case", {})["name"] = f"{study.name}-{spec.name}"
    return data


def case_text(study: Study, spec: RunSpec) -> str:
    changes = ", ".join(f"{k} = {toml_out.value(v)}" for k, v in spec.values.items())
    here = study.run_dir(spec)  # paths relative to the run's folder: the study moves as a whole
    base = os.path.relpath(study.base_origin, here) if study.base_file else \
        f"{os.path.relpath(study.path, here)} [base]"
    header = (f"Run '{spec.name}' of the study {os.path.relpath(study.path, here)} (written by coupler study: "
              f"edit the study, not this file).\nBase case: {base}; this run: {changes or 'the base case'}"
              + (f"; in every run: {', '.join(f'{k} = {toml_out.value(v)}' for k, v in study.fixed.items())}"
                 if study.fixed else ""))
    return toml_out.dumps(case_data(study, spec), header)


def prepare(study: Study, specs=None, write: bool = True) -> list[Run]:
    """Validate every run's case (before any is written), then write the case folders
    (``write``; a dry run writes nothing)."""
    from ..case.case import load_case
    from ..run.runner import preflight

    specs = study.runs if specs is None else specs
    runs = []
    with tempfile.TemporaryDirectory(prefix="coupler-study-") as scratch:
        for spec in specs:
            text = case_text(study, spec)
            where = Path(scratch) / spec.name
            where.mkdir()
            (where / "case.toml").write_text(text, encoding="utf-8")
            try:
                case = load_case(where)
                checks = preflight(case)
            except CaseError as exc:
                raise _blame(study, spec, exc) from None
            runs.append(Run(spec, study.run_dir(spec), text, case, _estimate(case), checks))
    for run in runs if write else []:
        write_case(run)
    return runs


def _estimate(case):
    from ..scenes import registry

    scene = registry()[case["case"]["kind"]]
    return scene.budget(case) if scene.budget else None


def _blame(study: Study, spec: RunSpec, exc: CaseError) -> UserError:
    """The run's error, said of the study line that caused it."""
    origin = {**{k: f"set.{k}" for k in study.fixed}, **spec.origin}
    hit = next((k for k in origin if exc.key in (k, k.split(".")[0])), None)
    if hit:
        value = {**study.fixed, **spec.values}[hit]
        return CaseError(study.path, origin[hit], value, exc.allowed,
                         f"the value {value!r} in run '{spec.name}'" + (f" ({_why(exc)})" if _why(exc) else ""))
    text = str(exc).split(": ", 1)[-1]  # the scratch file's name means nothing to the user
    changed = ", ".join(f"{k} = {v!r}" for k, v in spec.values.items())
    return UserError(f"{study.path}: run '{spec.name}' ({changed or 'the base case'}, base {study.base_origin}) "
                     f"is not a valid case: {text}")


def _why(exc: CaseError) -> str:
    """What the case loader said was wrong (the 'has ...' part of its message), if anything."""
    rest = str(exc)[len(f"{exc.path}: key '{exc.key}' "):]
    return rest[4:].split(". Allowed:")[0] if rest.startswith("has ") else ""


def write_case(run: Run) -> None:
    path = run.dir / "case.toml"
    try:
        if path.read_text(encoding="utf-8") == run.text:
            return
    except OSError:
        pass
    run.dir.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".toml.tmp")
    tmp.write_text(run.text, encoding="utf-8")
    tmp.replace(path)  # array tasks may write at once: never a half-written case file
