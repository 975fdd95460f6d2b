"""study.toml: the base case, the keys that change, and how the runs are formed.

    [study]
    name = "tension_sweep"                 # default: the folder's name
    base = "../../cases/three_idlers_quick" # a case folder or case.toml, relative to this file;
                                           # or the base case inline as [base.case], [base.belt], ...
    zip = [["belt.tension", "belt.pitch"]] # optional: axes that change together (else: grid)
    unset = ["belt_section.preset"]        # optional: base keys to leave out (back to the default)
    [set]                                  # optional: the same change in every run
    "dem.average_time" = 0.1
    [axes]                                 # any case key by its dotted name
    "belt.tension" = [5e3, 10e3]           # a list, or {start, stop, step} (stop included)
    [[run]]                                # optional: runs listed one by one
    name = "stiff"
    "belt_section.cord_bending_factor" = 1.0
    [slurm]                                # optional, for --executor slurm (coupler/study/slurm.py)

Axes combine as a grid (every combination), except those named together in ``zip``, which
take their i-th values together. A key given unquoted (``belt.tension = ...``) is a nested
TOML table; it is flattened to the same dotted name.
"""
from __future__ import annotations

import itertools
import os
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import CaseError

STUDY_FILE = "study.toml"
SECTIONS = ("study", "base", "set", "axes", "run", "slurm")
STUDY_KEYS = ("name", "description", "base", "zip", "unset")
MAX_RUNS = 10_000  # a grid typo (a step of 1 N over 20 kN) should be refused, not written


@dataclass
class RunSpec:
    index: int  # position in the study: the Slurm array task id
    name: str  # folder name under runs/, made of the values
    values: dict  # dotted case key -> value for this run (axes and [[run]] entries)
    origin: dict  # dotted case key -> where in study.toml it comes from ('axes.belt.tension')


@dataclass
class Study:
    path: Path  # study.toml
    dir: Path
    name: str
    description: str
    base_data: dict  # the base case as TOML data (sections of keys), before the changes
    base_origin: str  # the base case file, or 'study.toml [base]'
    base_dir: Path  # the folder of the base case file (the study's for an inline base)
    base_file: bool  # the base is a case file (not inline in study.toml)
    fixed: dict  # [set]: dotted key -> value
    axes: dict  # dotted key -> list of values
    runs: list[RunSpec] = field(default_factory=list)
    slurm: dict = field(default_factory=dict)

    def run_dir(self, run: RunSpec) -> Path:
        return self.dir / "runs" / run.name


def load_study(study_dir) -> Study:
    study_dir = Path(study_dir)
    path = study_dir / STUDY_FILE
    try:
        path.is_file()  # a folder the user may not enter raises here
    except OSError as exc:
        raise CaseError(study_dir, "STUDY_DIR", str(study_dir), "a folder you may read and enter, holding "
                        "study.toml", f"no access ({exc.strerror})") from None
    if not study_dir.is_dir():
        raise CaseError(study_dir, "STUDY_DIR", str(study_dir), "a folder holding study.toml", "no such folder")
    if not path.is_file():
        raise CaseError(path, "study.toml", None, "a TOML file named study.toml in the study folder", "no such file")
    try:
        data = tomllib.loads(path.read_bytes().decode("utf-8"))
    except UnicodeDecodeError:
        raise CaseError(path, "(encoding)", None, "a UTF-8 text file") from None
    except OSError as exc:
        raise CaseError(path, "study.toml", None, "a readable file", f"no read access ({exc.strerror})") from None
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(path, "(syntax)", None, "valid TOML (https://toml.io)", f"a syntax error: {exc}") from None
    for sec in data:
        if sec not in SECTIONS:
            raise CaseError(path, sec, data[sec], "sections " + ", ".join(f"[{s}]" for s in SECTIONS),
                            "an unknown section")
    head = _table(path, data, "study")
    for k in head:
        if k not in STUDY_KEYS:
            raise CaseError(path, f"study.{k}", head[k], "keys " + ", ".join(STUDY_KEYS), "an unknown key")
    base = head.get("base", data.get("base"))
    if "base" in head and "base" in data:
        raise CaseError(path, "base", None, "study.base (a case folder) or a [base] table, not both", "both")
    base_data, origin, base_dir = _base(path, base)
    _unset(path, base_data, head.get("unset", []))
    fixed = _dotted(path, "set", _table(path, data, "set"))
    axes = {k: _axis_values(path, k, v) for k, v in _dotted(path, "axes", _table(path, data, "axes")).items()}
    study = Study(path, study_dir, _name(path, head), str(head.get("description", "")), base_data, origin,
                  base_dir, not isinstance(base, dict), fixed, axes, slurm=_table(path, data, "slurm"))
    study.runs = _runs(path, axes, _zip_groups(path, head.get("zip", []), axes), data.get("run", []))
    return study


def _table(path, data, name) -> dict:
    t = data.get(name, {})
    if not isinstance(t, dict):
        raise CaseError(path, name, t, f"a table [{name}]", "the wrong type")
    return t


def _name(path, head) -> str:
    name = head.get("name", Path(path).parent.resolve().name)
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9._-]*", name):
        raise CaseError(path, "study.name", name, "letters, digits, '.', '_' and '-' (it names files and jobs)")
    return name


def _base(path, base) -> tuple[dict, str, Path]:
    if isinstance(base, dict):
        return base, f"{path} [base]", Path(path).parent
    if not isinstance(base, str):
        raise CaseError(path, "study.base", base, "a case folder (or its case.toml) relative to study.toml, "
                        "or the base case inline as tables [base.case], [base.belt], ...", "no base case")
    where = (Path(path).parent / base)
    case = where if where.suffix == ".toml" else where / "case.toml"
    try:
        return tomllib.loads(case.read_bytes().decode("utf-8")), os.path.normpath(case), case.parent
    except OSError:
        raise CaseError(path, "study.base", base, "a case folder holding case.toml (relative to study.toml)",
                        f"no readable {case}") from None
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise CaseError(path, "study.base", base, "a valid case file", f"a case file that is not valid TOML "
                        f"({case}: {exc})") from None


def _unset(path, data, keys):
    """Leave base keys out (a preset whose keys the study gives itself, a thickness a
    construction derives): TOML has no null to say so in [set]."""
    if not isinstance(keys, list) or not all(isinstance(k, str) for k in keys):
        raise CaseError(path, "study.unset", keys, "a list of dotted case keys, e.g. [\"belt_section.preset\"]")
    for key in keys:
        sec, _, k = key.partition(".")
        if not isinstance(data.get(sec), dict) or k not in data[sec]:
            raise CaseError(path, "study.unset", key, "keys the base case gives", "a key the base case does not have")
        del data[sec][k]


def _dotted(path, where, table, prefix="") -> dict:
    """{'belt': {'tension': x}} and {'belt.tension': x} alike -> {'belt.tension': x}."""
    out = {}
    for k, v in table.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict) and not _is_range(v):
            out.update(_dotted(path, where, v, key + "."))
            continue
        parts = key.split(".")
        if len(parts) != 2 or not all(parts):
            raise CaseError(path, f"{where}.{key}", v, "a case key by its dotted name SECTION.KEY, e.g. "
                            "\"belt.tension\" (coupler keys lists them)", "a name that is not SECTION.KEY")
        out[key] = v
    return out


def _is_range(v) -> bool:
    return isinstance(v, dict) and set(v) >= {"start", "stop"} and set(v) <= {"start", "stop", "step", "num"}


def _axis_values(path, key, v) -> list:
    where = f"axes.{key}"
    if _is_range(v):
        start, stop = v["start"], v["stop"]
        if not all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
                   for x in (start, stop)):
            raise CaseError(path, where, v, "finite numbers start and stop")
        if "num" in v:
            n = v["num"]
            if not isinstance(n, int) or isinstance(n, bool) or not 1 <= n <= MAX_RUNS:
                raise CaseError(path, f"{where}.num", n, f"an integer from 1 to {MAX_RUNS}")
            vals = [start + (stop - start) * i / max(n - 1, 1) for i in range(n)]
        else:
            step = v.get("step")
            if not isinstance(step, (int, float)) or isinstance(step, bool) or not step > 0 or not math.isfinite(step):
                raise CaseError(path, f"{where}.step", step, "a number > 0 (or give num instead)")
            n = math.floor((stop - start) / step * (1 + 1e-12) + 1e-9) + 1  # stop included despite rounding
            if not 1 <= n <= MAX_RUNS:
                raise CaseError(path, where, v, f"start <= stop and at most {MAX_RUNS} values",
                                f"{n} values from start {start!r} to stop {stop!r}")
            vals = [start + i * step for i in range(n)]
        # integers stay integers (an int key refuses 3.0); float noise of the steps is rounded off
        ints = "num" not in v and all(isinstance(y, int) for y in (start, stop, v.get("step", 1)))
        return [int(x) if ints else float(f"{x:.12g}") for x in vals]
    if not isinstance(v, list) or not v:
        raise CaseError(path, where, v, "a non-empty list of values, or a table {start, stop, step}")
    return v


def _zip_groups(path, zipped, axes) -> list[list[str]]:
    """Each grid dimension: a group of zipped axes, or one axis alone."""
    if not isinstance(zipped, list) or not all(isinstance(g, list) and all(isinstance(k, str) for k in g)
                                               for g in zipped):
        raise CaseError(path, "study.zip", zipped, "a list of lists of axis names, e.g. "
                        "[[\"belt.tension\", \"belt.speed\"]]")
    seen = set()
    for g in zipped:
        for k in g:
            if k not in axes:
                raise CaseError(path, "study.zip", k, "names of keys in [axes]: " + ", ".join(axes), "an axis that "
                                "is not in [axes]")
            if k in seen:
                raise CaseError(path, "study.zip", k, "each axis in one group at most", "an axis named twice")
            seen.add(k)
        lengths = {len(axes[k]) for k in g}
        if len(lengths) > 1:
            raise CaseError(path, "study.zip", g, "zipped axes with the same number of values",
                            "axes of " + " / ".join(f"{len(axes[k])}" for k in g) + " values")
    groups = [g for g in zipped if g] + [[k] for k in axes if k not in seen]
    order = list(axes)
    return sorted(groups, key=lambda g: min(order.index(k) for k in g))  # the grid runs in [axes] order


def _runs(path, axes, groups, listed) -> list[RunSpec]:
    runs = []
    if groups:
        n = math.prod(len(axes[g[0]]) for g in groups)
        if n > MAX_RUNS:
            raise CaseError(path, "axes", None, f"at most {MAX_RUNS} runs", f"{n} runs in the grid")
        for combo in itertools.product(*[range(len(axes[g[0]])) for g in groups]):
            values = {k: axes[k][i] for g, i in zip(groups, combo) for k in g}
            runs.append(RunSpec(len(runs), "", values, {k: f"axes.{k}" for k in values}))
    if not isinstance(listed, list) or not all(isinstance(r, dict) for r in listed):
        raise CaseError(path, "run", listed, "tables [[run]], one per run")
    for i, r in enumerate(listed):
        name = r.get("name")
        values = _dotted(path, f"run[{i}]", {k: v for k, v in r.items() if k != "name"})
        if name is not None and (not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9._=+-]*", name)):
            raise CaseError(path, f"run[{i}].name", name, "letters, digits and . _ = + - (it names the run's folder)")
        runs.append(RunSpec(len(runs), name or "", values, {k: f"run[{i}].{k}" for k in values}))
    if not runs:
        raise CaseError(path, "axes", None, "at least one axis in [axes] or one [[run]]", "no runs")
    _name_runs(path, runs)
    return runs


def _fmt(v) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def _short_keys(keys) -> dict:
    """The key's own name where it is unique among the varied keys, else section-key."""
    last = [k.split(".")[1] for k in keys]
    return {k: (k.split(".")[1] if last.count(k.split(".")[1]) == 1 else k.replace(".", "-")) for k in keys}


def run_name(values: dict, short: dict, fmt=_fmt) -> str:
    text = "__".join(f"{short[k]}_{fmt(v)}" for k, v in values.items()) or "base"
    return re.sub(r"[^A-Za-z0-9._=+-]", "-", text)


def _name_runs(path, runs):
    short = _short_keys(list(dict.fromkeys(k for r in runs for k in r.values)))
    auto = [r for r in runs if not r.name]
    for fmt in (_fmt, repr):  # %g first; full precision only where %g would name two runs alike
        for r in auto:
            r.name = run_name(r.values, short, fmt)
        names = [r.name for r in runs]
        if len(set(names)) == len(names):
            return
    dup = next(n for n in names if names.count(n) > 1)
    raise CaseError(path, "run", dup, "runs that differ in at least one value, each with its own name",
                    f"two runs named '{dup}'")
