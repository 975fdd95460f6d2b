"""``coupler study collect STUDY_DIR``: every run's metrics from its summary.json into
STUDY_DIR/study.csv (SI units in the column names, standard errors beside their values),
a chart per axis (charts.py) and STUDY_DIR/study.html (page.py).

Only study.toml and the runs' summaries are read: collect works after a Slurm array as
after a local study, and on a study whose runs are not all done (those rows carry their
status and no numbers). A run that died unrecorded ('running', its folder's lock free) gets
its 'crashed' written first (coupler/run/run_folder.py record_dead_run).
"""
from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

from ..run.run_folder import record_dead_run
from ..scenes import registry
from .columns import CSV_FILE, label, study_keys, units as _units
from .spec import Study, load_study

def outputs(s: dict, kind: str | None = None) -> list:
    """The scene's StudyOutputs of one summary.json (``kind``: the study's, for a run with none yet)."""
    scene = registry().get(s.get("kind") or kind)
    return list(scene.study_outputs(s)) if scene is not None and scene.study_outputs else []


def metrics(s: dict, kind: str | None = None) -> dict:
    """The study's numbers of one summary.json (None where the run has none): the scene's own
    headline numbers (Scene.study_outputs), then what every run has (times, iterations, particles)."""
    wt = s.get("wall_time_s") or {}
    out = {"status": s.get("status", "not run")}
    for o in outputs(s, kind):
        out[f"{o.name} [{o.unit}]"] = o.value
        if o.has_se:
            out[f"{o.name}_se [{o.unit}]"] = o.se
    out.update({"wall_time [s]": wt.get("total"), "dem_time [s]": wt.get("dem"), "fe_time [s]": wt.get("fe"),
                "iterations": s.get("iterations"), "converged": s.get("converged"), "ended_by": s.get("ended_by"),
                "particles": (s.get("dem") or {}).get("particles_inserted")})
    return out


def rows(study: Study) -> list[dict]:
    units = _units(study)
    out = []
    for spec in study.runs:
        results = study.run_dir(spec) / "results"
        said = record_dead_run(results)  # a run that died unrecorded is 'crashed', not 'running', in the table
        if said:
            print(f"{spec.name}: {said}", file=sys.stderr)
        try:
            s = json.loads((results / "summary.json").read_text())
        except (OSError, ValueError):
            s = {}
        row = {"run": spec.name}
        row.update({label(k, units.get(k, "")): spec.values.get(k) for k in study_keys(study)})
        row.update(metrics(s, study.base_data.get("case", {}).get("kind")))
        row["report"] = str((results / "report.html").relative_to(study.dir)) if (results / "report.html").exists() else ""
        out.append(row)
    return out


def columns(table: list[dict]) -> list[str]:
    """Every row's columns in first-seen order (a scene's outputs may depend on the run: the pipe's rolls)."""
    return list(dict.fromkeys(k for r in table for k in r))


def write_csv(path: Path, table: list[dict]) -> Path:
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=columns(table), restval="")
        w.writeheader()
        w.writerows({k: ("" if v is None else v) for k, v in r.items()} for r in table)
    return path


def _summary(study: Study, name: str) -> dict:
    spec = next(r for r in study.runs if r.name == name)
    try:
        return json.loads((study.run_dir(spec) / "results" / "summary.json").read_text())
    except (OSError, ValueError):
        return {}


def collect(study_dir) -> dict:
    """Write study.csv, the charts and study.html; returns their paths and the rows."""
    from .charts import plot_axes
    from .page import write_page

    study = load_study(study_dir)
    table = rows(study)
    csv_path = write_csv(study.dir / CSV_FILE, table)
    units = _units(study)
    kind = study.base_data.get("case", {}).get("kind")
    done = next((r for r in table if r["status"] == "done"), None)
    # the scene's outputs as its done runs have them (names of the pipe's rolls come with the run)
    shown = outputs(_summary(study, done["run"]) if done else {}, kind)
    charts = plot_axes(study.dir, study.name, table, [label(k, units.get(k, "")) for k in study_keys(study)], shown)
    page = write_page(study, table, charts, shown)
    return {"csv": csv_path, "charts": charts, "page": page, "rows": table}
