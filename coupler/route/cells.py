"""The route's cells: the carrying strand's coupled cells as one study (coupler/study/: the local pool or
a Slurm job array, resumable), the return strand's FE belt alone, and what is read instead of rerun.

A cell's identity is its case's content and its tension: every key of the [cells] base case (belt,
its section and shell model, idlers, bulk, speed, the DEM and coupling settings, seeds; not its
name, description or comments) with belt.tension set. The cells' folder holds one study per base
content, FOLDER/cell-<first 12 hex digits of its SHA-256>/, with a copy of the base case in base/
(conveyor cases name no file relative to themselves), so the run texts the study writes do not
depend on where the route or its cell case live. The study calls a run done only when its results
were made from that very text (coupler/run/launch.py state): a cell already run at the same tension
for the same content is read, not rerun, by this route or any other that names the same folder; a
changed key gives another study folder (nothing is overwritten). A wanted tension within SNAP of a
cell the study already holds is served by that cell: on a fit of a + b/T a point 1 % away says the
same, and a rerun would cost minutes. Tensions are rounded to three significant figures, so that
the names of the runs (tension_15300) stay stable from one route's pass to the next. The return
strand (FE only, seconds per tension) is kept in that folder's return_strand.json by its pitch and
tension.
"""
from __future__ import annotations

import hashlib
import json
import math
import sys
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import CaseError, UserError

TENSION_KEY = "belt.tension"
SNAP = 0.02  # relative: a wanted tension so near a cell the folder holds is served by that cell
STUDY_NAME = "route_cells"
RETURN_FILE = "return_strand.json"


def round3(T: float) -> float:
    """T to three significant figures (15 346 N -> 15 300 N)."""
    e = math.floor(math.log10(abs(T))) - 2
    return float(round(T / 10 ** e) * 10 ** e)


def log_spaced(lo: float, hi: float, k: int) -> list[float]:
    """``k`` tensions log-spaced from ``lo`` to ``hi`` [N], each to three figures."""
    if hi <= lo * (1 + 1e-9):
        hi = lo * 1.1  # one tension only: a range of 10 % so that the fit has a slope to find
    return [round3(T) for T in np.geomspace(lo, hi, k)]


def snapped(wanted, held) -> list[float]:
    """Each wanted tension, or the held cell's within SNAP of it; no tension twice."""
    out = []
    for T in wanted:
        near = [h for h in held if abs(h / T - 1) <= SNAP]
        T = min(near, key=lambda h: abs(h / T - 1)) if near else T
        if T not in out:
            out.append(T)
    return sorted(out)


def identity(case_dir: Path) -> str:
    """'cell-' and 12 hex digits of the SHA-256 of the base case's keys (not its name, description or
    comments): the folder of its study."""
    data = tomllib.loads((Path(case_dir) / "case.toml").read_text(encoding="utf-8"))
    data.get("case", {}).pop("name", None)
    data.get("case", {}).pop("description", None)
    return "cell-" + hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:12]


@dataclass
class Cells:
    """The cells' folder ``root`` (route.toml's cells.folder) and the carrying cell's base case (``base``, a
    case folder); ``folder`` is the study of that base's content in it."""
    root: Path
    base: Path
    route_path: str
    slurm: dict | None = None  # the study's [slurm] table (coupler/study/slurm.py KEYS)
    folder: Path = field(init=False)

    def __post_init__(self):
        self.folder = Path(self.root) / identity(self.base)

    @property
    def study_toml(self) -> Path:
        return self.folder / "study.toml"

    def held(self) -> list[float]:
        """Tensions the study already lists (done or not: a listed run resumes, it is not dropped)."""
        from ..study.spec import load_study

        if not self.study_toml.is_file():
            return []
        return sorted(float(r.values[TENSION_KEY]) for r in load_study(self.folder).runs if TENSION_KEY in r.values)

    def write(self, tensions) -> None:
        """study.toml with every tension held and wanted (a run once listed stays: its folder is its record)."""
        all_T = sorted(set(self.held()) | set(map(float, tensions)))
        copy = self.folder / "base" / "case.toml"
        if not copy.is_file():  # the first writer's text: the same keys, whatever its comments say
            copy.parent.mkdir(parents=True, exist_ok=True)
            copy.write_text((self.base / "case.toml").read_text(encoding="utf-8"), encoding="utf-8")
        text = (f"# The carrying strand's cells of the base case {self.base} (written by coupler route for "
                f"{self.route_path}; edit the route, not this file)\n[study]\nname = \"{STUDY_NAME}\"\n"
                f"base = \"base\"\n"
                f"description = \"coupled cells at the route's tensions\"\n[axes]\n"
                f"\"{TENSION_KEY}\" = [{', '.join(repr(T) for T in all_T)}]\n")
        if self.slurm:
            text += "[slurm]\n" + "".join(f"{k} = {json.dumps(v)}\n" for k, v in self.slurm.items())
        if not self.study_toml.is_file() or self.study_toml.read_text() != text:
            self.study_toml.write_text(text)

    def run(self, tensions, executor: str = "local", cores: int | None = None) -> int:
        """Run the cells at ``tensions`` that are not done (the study command: skipped, resumed or run)."""
        from ..study import command

        self.write(tensions)
        argv = [str(self.folder), "--executor", executor] + ([] if cores is None else ["--cores", str(cores)])
        return command.main(argv)

    def summaries(self, tensions) -> dict:
        """{T: summary.json} of the cells at ``tensions``; a cell not done is refused by the caller."""
        from ..study.spec import load_study

        study = load_study(self.folder)
        out = {}
        for spec in study.runs:
            T = float(spec.values.get(TENSION_KEY, math.nan))
            if T in tensions:
                try:
                    out[T] = json.loads((study.run_dir(spec) / "results" / "summary.json").read_text())
                except (OSError, ValueError):
                    out[T] = {"status": "not run", "_dir": str(study.run_dir(spec))}
                out[T].setdefault("_dir", str(study.run_dir(spec)))
        return out


def base_case(route, route_dir: Path):
    """The [cells] base case, loaded and validated like any case, and its scene's RouteCell."""
    from ..case.case import load_case
    from ..scenes import registry

    c = route["cells"]
    folder = (route_dir / c["base"]).resolve()
    if not (folder / "case.toml").is_file():
        raise CaseError(route.path, "cells.base", c["base"], "a case folder (holding case.toml) relative to "
                        "route.toml, the carrying cell", f"no case.toml in {folder}")
    case = load_case(folder)  # a wrong cell case is its own one-paragraph error, naming its own file and key
    hook = registry()[case["case"]["kind"]].route_cell
    if hook is None:
        raise CaseError(route.path, "cells.base", c["base"], "a case of a kind that can be a route's cell (kinds: "
                        + ", ".join(k for k, s in registry().items() if s.route_cell) + ")",
                        f"a case of kind '{case['case']['kind']}'")
    return folder, case, hook


def check_same_conveyor(route, case, hook, masses) -> None:
    """The cell is the route's conveyor: belt, idlers, bulk and speed as route.toml has them."""
    r = route
    want = {"width": r["belt"]["width"], "carry_pitch": r["idlers"]["carry_pitch"],
            "troughing_angle_deg": r["idlers"]["troughing_angle_deg"], "centre_roll": r["idlers"]["centre_roll"],
            "roll_diameter": r["idlers"]["roll_diameter"], "belt_mass_per_length": masses.q_B,
            "speed": r["belt"]["speed"], "bulk_density": r["bulk"]["bulk_density"],
            "load_cross_section": masses.volume_flow / r["belt"]["speed"]}
    if r["idlers"]["return_form"] != "flat":  # the return strand's FE belt lies on flat rolls (scene's RouteCell)
        raise CaseError(route.path, "idlers.return_form", r["idlers"]["return_form"], "'flat' with [cells] base (the "
                        "return strand's FE belt lies on flat rolls; V return sets are not modelled there)")
    bad = hook.mismatches(case, want)
    if bad:
        raise CaseError(route.path, "cells.base", r["cells"]["base"], "a case of the route's conveyor (its belt, "
                        "idlers, bulk and speed as in route.toml)", "another conveyor: " + "; ".join(bad))


def return_strand(folder: Path, case, hook, pitch: float, tensions) -> dict:
    """{T: {name: (value, se)}} of the FE belt alone on the return idlers, read from return_strand.json of
    the base content's ``folder`` where the same pitch and tension were solved before, else solved and
    kept there."""
    path = folder / RETURN_FILE
    try:
        kept = json.loads(path.read_text())
    except (OSError, ValueError):
        kept = {}

    def key(T):
        return f"pitch={pitch!r} tension={T!r}"
    todo = [T for T in tensions if key(T) not in kept]
    if todo:
        print(f"return strand: the FE belt alone at {', '.join(f'{T / 1e3:g}' for T in todo)} kN "
              f"(pitch {pitch:g} m)", file=sys.stderr)
        for T, got in zip(todo, hook.return_strand(case, pitch, todo, None)):
            kept[key(T)] = {"tension_N": T, "pitch_m": pitch, "values": {k: list(v) for k, v in got.items()}}
        folder.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps(kept, indent=1))
        tmp.replace(path)
    return {T: {k: tuple(v) for k, v in kept[key(T)]["values"].items()} for T in tensions}


def not_done(route, summaries: dict, where) -> None:
    """Refuse the cells that are not done, each by its tension and where along the route it stands."""
    bad = {T: s for T, s in summaries.items() if s.get("status") != "done"}
    if bad:
        said = "; ".join(f"{T / 1e3:g} kN ({where(T)}): {s.get('status', 'not run')}, see {s['_dir']}/run.log"
                         for T, s in sorted(bad.items()))
        raise UserError(f"{route.path}: the route needs its cells at every tension sampled, and {len(bad)} of them "
                        f"did not finish: {said}. The route stops there, at the limit of what its cell can answer; "
                        "run 'coupler route' again to resume them (done cells are read), or change [cells] base.")
