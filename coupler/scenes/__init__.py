"""Scenes as plug-ins: one package per ``case.kind``, its modules by role (schema, dem, model or
geometry, run, report, fidelity), what scenes share beside them (common.py, bed_keys.py,
bed_fidelity.py, poured_bed.py, belt_output.py).

Each scene package's ``__init__.py`` defines ``PLUGIN = Scene(...)``: its own case sections (schema), its
consistency checks, and ``run`` (build the coupled problem, hand it to the one loop in
``coupler/coupling/fixed_point.py``, write its report), and every fact of its kind the rest
of the coupler asks for (the pre-flight's bed pressure and sizes, its seed, its picture, its
report's tables, charts and figures, what its independent beds combine, its study's outputs).
Adding a scene is one package and one line in ``_MODULES`` (the package's name); nothing outside this folder
branches on a kind or names a scene's outputs (tests/test_structure.py).
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

_MODULES = ("plate", "conveyor", "rig", "pipe", "pouch")


@dataclass(frozen=True)
class Picture:
    """What coupler/reports/render.py draws of a finished run (SI units)."""
    xdmf: Path  # the deflected shell the run wrote
    label: str  # what the shell is called on the colour bar ("belt", "plate (quad9)")
    thickness: float  # m: the carrying surface is drawn half of it above the mid-surface
    length: float  # m: the length the displacements' exaggeration is chosen against
    supports: list  # [(end a (3,), end b (3,), radius m)]: cylinders drawn under the shell
    supports_word: str = "supports"  # what the title calls them ("rolls", "frames")
    note: str = ""  # appended to the title (what is drawn but not modelled)
    along_y: bool = False  # the second view looks along y (the plate's deflection line), else along x
    side_view: str = "view along the belt axis (x)"  # what the second view's title calls it


@dataclass(frozen=True)
class StudyOutput:
    """One headline number of a run, for a study's table, charts and page (coupler/study/): the
    column is '<name> [<unit>]' (SI), its standard error '<name>_se [<unit>]' beside it when the
    scene has one. ``chart``: the y label of the chart panel it is drawn in (None: the table only),
    drawn and shown times ``scale`` (e.g. 1e3 for mm); ``decimals``: shown on the study's page
    with so many decimals (None: not shown there)."""
    name: str
    unit: str
    value: float | None
    se: float | None = None
    has_se: bool = False
    chart: str | None = None
    scale: float = 1.0
    decimals: int | None = None
    dashed: bool = False  # a closed form drawn beside the coupled answer
    headline: bool = False  # in the study's one line per finished run (coupler/run/launch.py outcome)

    @property
    def shown_unit(self) -> str:
        """The unit the scaled value is shown in (m x 1e3 -> mm)."""
        named = {("m", 1e3): "mm", ("m", 1e6): "µm"}.get((self.unit, self.scale))
        return named or (self.unit if self.scale == 1.0 else f"{self.unit} x {self.scale:g}")


@dataclass(frozen=True)
class ReportTable:
    """One table of a run's report.html (coupler/reports/report_html.py), worded by the scene: a heading,
    the column heads and the rows' cells as text. ``align``: one letter per column, 'l' left, 'r' right,
    's' the run's own value (right, highlighted); ``note`` a line under the table (``note_id`` its id)."""
    title: str
    id: str  # the table's HTML id
    header: tuple
    rows: list  # [[cell, ...], ...], every cell a string
    align: str
    note: str = ""
    note_id: str = ""


@dataclass(frozen=True)
class BedOutputs:
    """What a run of independent beds (coupler/reports/bed_report.py) makes of the beds' summaries."""
    combined: tuple  # summary sections averaged over the beds, each '*_se*' entry the combined SE of its value
    same_in_every_bed: tuple = ()  # sections taken from the first bed (the FE model, the closed forms)
    # (dotted path of a block, dotted path of a number in it): the block is the one of the bed where that
    # number is least (positions cannot be averaged), with 'of_bed'
    least: tuple = ()
    # standard_errors(combined summary) -> summary['standard_errors'] of the combination (without 'meaning')
    standard_errors: Callable | None = None
    dropped: tuple = ()  # sections of a one-bed summary that a combination drops (a one-bed run's own note)


@dataclass(frozen=True)
class RouteCell:
    """What a conveyor's route (coupler/route/) reads of a scene's cells, in the route's words: the
    quantities ``names`` (per metre of strand, a ratio, a roll's load) with their SE from a done run's
    summary, the FE belt alone on the return strand, and whether a cell's case is the route's conveyor."""
    names: tuple  # the quantities, e.g. ('resistance', 'sag_ratio', 'centre_roll', 'wing_roll')
    carrying: Callable  # carrying(summary, pitch) -> {name: (value, se)}
    load_per_metre: Callable  # load_per_metre(summary) -> the bulk the run carried [kg/m] or None
    mismatches: Callable  # mismatches(case, want: dict) -> [phrase]: where the cell's case is not the route's
    return_strand: Callable  # return_strand(case, pitch, tensions, workdir) -> [{name: (value, se)}], no DEM


@dataclass(frozen=True)
class Scene:
    kind: str
    doc: str
    sections: dict  # section name -> schema.Section (without [case], added by the loader)
    run: Callable  # run(case, out, summary, quiet) -> None
    check: Callable | None = None  # check(path, case) -> None, raises CaseError
    particles: Callable = field(default=lambda case: case["bulk"])  # the bulk section (for pre-flight)
    budget: Callable | None = None  # budget(case) -> coupler.preflight.budget.Estimate, before anything is allocated
    resumable: bool = False  # run(..., resume=checkpoint) continues a killed run (coupler/run/checkpoint.py)
    structure: Callable | None = None  # structure(case) -> (mesh, structure model): the FE side alone
    choose: Callable | None = None  # choose(path, case, fidelity.Choices): the keys case.fidelity = 'auto' picks
    precheck: Callable | None = None  # precheck(path, case): the rules on given keys, run before choose
    # bed_pressure(case) -> (section of the particles' keys, pressure at the bed's bottom [Pa], how it
    # was got): the soft-particle overlap pre-flight (coupler/preflight/overlap.py); None: not known before the run
    bed_pressure: Callable | None = None
    # (section of the particle size, its key 'radius' or 'diameters', section of element_size): the
    # particle-element pre-flight (coupler/preflight/transfer_resolution.py); None: no such check
    transfer_keys: tuple | None = None
    seed_key: tuple | None = None  # (section, key) of the insertion seed: independent beds (coupler/case/seeds.py)
    # regex of the combined outputs (dotted summary paths) a growing multi-bed run must know to dem.target_error
    target_outputs: str | None = None
    # regex of the target outputs that form groups of like outputs (a station's rolls), its group 1 naming
    # the group: a member under a tenth of its group's largest is judged against that tenth (run/beds.py)
    target_groups: str | None = None
    picture: Callable | None = None  # picture(case, summary, out) -> Picture: the rendered scene
    # bed_files(case, summary) -> [coupler.reports.outputs objects]: the scene's tables made again from the
    # combined summary of independent beds (coupler/reports/bed_report.py); None: the beds' CSVs only
    bed_files: Callable | None = None
    # old section name -> its name now: a case that still uses the old one is told where it moved
    moved_sections: dict = field(default_factory=dict)
    # study_outputs(summary) -> [StudyOutput]: a run's headline numbers for a study (coupler/study/), the
    # same names for any summary (None values where a run has none); None: the study shows times only
    study_outputs: Callable | None = None
    # report_tables(summary) -> [ReportTable]: the scene's tables in report.html, in order (coupler/reports/report_html.py)
    report_tables: Callable | None = None
    # charts(summary) -> [coupler.reports.outputs objects]: the charts made from summary.json at the end of every
    # run, whatever its status (coupler/reports/run_report.py); [] where the run has not got their numbers
    charts: Callable | None = None
    # (file, caption) of the scene's PNGs report.html shows, in order, after the rendered scene, before convergence.png
    figures: tuple = ()
    sag_history_key: str | None = None  # the history entry (m) report.html's convergence table shows as the sag
    # history_of(summary) -> the coupling history report.html shows (None: summary['history'])
    history_of: Callable | None = None
    bed_outputs: BedOutputs | None = None  # what a multi-bed run combines (None: the 'dem' counts only)
    # what the loop's spill guard advises (coupler/coupling/fixed_point.py), and the key of a load too large
    spill_advice: str = "Make the load smaller or pour it narrower."
    load_key: str | None = None
    route_cell: RouteCell | None = None  # a route's cell of this scene (coupler/route/); None: no route's cell


def deferred(module: str, name: str) -> Callable:
    """A plug-in's hook ``name`` of its ``module`` (dotted, absolute), imported when it is first called: a
    plug-in's run, FE model, report and picture need the engines' side, which listing the scenes does not."""
    def hook(*args, **kwargs):
        return getattr(importlib.import_module(module), name)(*args, **kwargs)
    hook.__name__ = name
    return hook


def registry() -> dict[str, Scene]:
    out = {}
    for name in _MODULES:
        plugin = importlib.import_module(f"{__name__}.{name}").PLUGIN
        out[plugin.kind] = plugin
    return out
