"""study.html: the study's table (every run with its values, status, the scene's headline
numbers ± SE (Scene.study_outputs with decimals), wall time, a link to the run's own report.html) and its
charts, through coupler/reports/templates/study.html.j2 in the run report's style. The charts
are embedded (data URIs); the runs' reports are linked by relative paths, so the study
folder can be moved or copied as a whole."""
from __future__ import annotations

from pathlib import Path

from ..reports.report_html import _data_uri, _num
from . import toml_out

def _pm(r, col, se_col, scale=1.0, decimals=1):
    """'value ± SE' at a fixed number of decimals (a column reads as one scale)."""
    v, se = r.get(col), r.get(se_col) if se_col else None
    if v is None:
        return "–"
    return f"{v * scale:.{decimals}f}" + (f" ± {se * scale:.{decimals}f}" if se is not None else "")


def _value(v):
    return f"{v:.6g}" if isinstance(v, float) else _num(v)


def headers(shown) -> list[str]:
    return [f"{o.name} [{o.shown_unit}]" for o in shown if o.decimals is not None]


def page_rows(table, axes, shown=()):
    cols = [o for o in shown if o.decimals is not None]
    out = []
    for r in table:
        out.append({"run": r["run"], "status": r["status"], "report": r["report"],
                    "axis_values": [_value(r[a]) for a in axes],
                    "cells": [_pm(r, f"{o.name} [{o.unit}]", f"{o.name}_se [{o.unit}]" if o.has_se else None,
                                   o.scale, o.decimals) for o in cols],
                    "wall": _num(r["wall_time [s]"], 3), "iterations": _num(r["iterations"])})
    return out


def write_page(study, table, charts, shown=()) -> Path:
    import jinja2

    from .columns import CSV_FILE, label, study_keys
    from .columns import units as _units

    units = _units(study)
    axes = [label(k, units.get(k, "")) for k in study_keys(study)]
    env = jinja2.Environment(loader=jinja2.PackageLoader("coupler.reports", "templates"),
                             autoescape=jinja2.select_autoescape(["html", "j2"]), undefined=jinja2.StrictUndefined)
    done = sum(r["status"] == "done" for r in table)
    text = env.get_template("study.html.j2").render(
        name=study.name, description=study.description, base=study.base_origin, axes=axes,
        fixed=[f"{k} = {toml_out.value(v)}" for k, v in study.fixed.items()], headers=headers(shown),
        rows=page_rows(table, axes, shown),
        done=done, total=len(table), csv=CSV_FILE,
        charts=[{"src": _data_uri(p), "file": p.name} for p in charts])
    path = study.dir / "study.html"
    tmp = path.with_suffix(".html.tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)
    return path
