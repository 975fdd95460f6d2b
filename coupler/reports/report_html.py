"""report.html of one run: what summary.json, case.toml and the PNGs of a results folder
hold, through the Jinja2 template coupler/reports/templates/report.html.j2, into one
self-contained file (pictures embedded as base64, styles inline: it opens offline and
can be mailed as it is).

Works for any status: a failed, interrupted or crashed run shows what it had written and
why it stopped; sections whose data the run never reached are left out.
"""
from __future__ import annotations

import base64
import html
import json
import math
import tomllib
from pathlib import Path

from .results import case_file_as_run

# Pictures in the order they are shown, with their captions, the scene's own (Scene.figures) between
# the rendered scene and the loop's convergence; missing files are skipped.
RENDERED = (("scene_oblique.png", "Rendered scene, oblique view"),
            ("scene_axial.png", "Rendered scene, view along the axis"))
CONVERGENCE = (("convergence.png", "Coupling convergence"),)


def _data_uri(path: Path) -> str:
    return "data:image/png;base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def _num(v, digits=4):
    """A number as a person reads it: 4 significant digits, no float noise."""
    if v is None:
        return "–"
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return str(v)
    if isinstance(v, float) and not math.isfinite(v):
        return "–"
    if v == 0 or 1e-3 <= abs(v) < 1e6:
        return f"{v:.{digits}g}" if isinstance(v, float) else str(v)
    return f"{v:.{digits - 1}e}"


def _pct(v):
    return "–" if v is None else f"{100 * v:.2f} %"


def case_parameters(case: dict, kind: str) -> list[dict]:
    """Every key of the case, per section, with its unit from the scene's schema."""
    from ..scenes import registry

    scene = registry().get(kind)
    sections = []
    for name, values in case.items():
        if not isinstance(values, dict):
            continue
        keys = scene.sections[name].keys if scene and name in scene.sections else {}
        rows = [{"key": k, "value": ", ".join(map(str, v)) if isinstance(v, list) else _num(v),
                 "unit": getattr(keys.get(k), "unit", ""), "doc": getattr(keys.get(k), "doc", "")}
                for k, v in values.items() if not isinstance(v, dict)]
        sections.append({"name": name, "rows": rows})
    return sections


def beds_rows(s: dict) -> list[dict]:
    """A multi-bed run's beds: seed, status, and where each one's own report is."""
    beds = s.get("beds") or {}
    return [{"bed": r["bed"], "seed": r["seed"], "status": r["status"], "error": r.get("error") or "",
             "report": f"{r['folder']}/report.html", "time": _num(r.get("wall_time_s"), 3)}
            for r in beds.get("runs") or []] if beds.get("combined", 1) >= 2 else []


def history_rows(history: list[dict], sag_key: str | None) -> list[dict]:
    """The convergence table's rows; ``sag_key``: the history entry of the scene's sag (Scene.sag_history_key)."""
    rows = []
    for h in history or []:
        b = h.get("bounds") or {}
        sag = h.get(sag_key) if sag_key else None
        rows.append({"it": h.get("iteration"), "res_u": _pct(h.get("residual_displacement")),
                     "bound_u": _pct(b.get("displacement")) + (" (noise)" if b.get("displacement_by") == "noise" else ""),
                     "res_f": _pct(h.get("residual_load")),
                     "bound_f": _pct(b.get("load")) + (" (noise)" if b.get("load_by") == "noise" else ""),
                     "w_max": "–" if h.get("w_max_m") is None else f"{1e3 * h['w_max_m']:.3f}",
                     "sag": "–" if sag is None else f"{1e3 * sag:.2f}",
                     "omega": _num(h.get("relaxation_factor"), 3), "t": _num(h.get("sim_time_s"), 4),
                     "steady": {True: "yes", False: "no"}.get((h.get("steady") or {}).get("steady"), "–"),
                     "held": "yes" if h.get("wall_held") else ""})
    return rows


_CELL = {"l": ("l", "l"), "s": ("", "sim"), "r": ("", "")}  # align letter -> (class of its head, of its cells)


def scene_tables(scene, s: dict) -> list[dict]:
    """The scene's own tables (Scene.report_tables) as the template shows them: each head and cell with its class."""
    out = []
    for t in (scene.report_tables(s) if scene and scene.report_tables else []):
        cls = [_CELL[a] for a in t.align]
        out.append({"title": t.title, "id": t.id, "note": t.note, "note_id": t.note_id,
                    "heads": [{"text": h, "cls": c[0]} for h, c in zip(t.header, cls)],
                    "rows": [[{"text": v, "cls": c[1]} for v, c in zip(r, cls)] for r in t.rows]})
    return out


def dem_timing_rows(s: dict) -> dict | None:
    """LIGGGHTS' own breakdown per phase and in total (summary["dem"]["timing"], coupler/run/dem_timing.py)."""
    t = (s.get("dem") or {}).get("timing")
    if not t:
        return None
    groups = [(name, g) for name, g in t.get("phases", {}).items()] + [("total", t["total"])]
    parts = [k for k in t["total"]["share_pct"]]
    rows = [{"phase": name, "runs": g["runs"], "steps": g["steps"], "loop": f"{g['loop_s']:.1f}",
             "shares": [_num(g["share_pct"].get(k), 3) for k in parts],
             "rate": _num(g["particle_steps_per_s_per_rank"], 2)} for name, g in groups]
    outside = t["total"].get("outside_loops_s")
    return {"parts": parts, "rows": rows, "outside": None if outside is None else f"{outside:.1f}"}


def context(out: Path) -> dict:
    """Everything the template shows, from the files of the results folder."""
    from ..scenes import registry

    out = Path(out)
    s = json.loads((out / "summary.json").read_text())
    try:
        case = tomllib.loads(case_file_as_run(out).read_text())
    except (OSError, tomllib.TOMLDecodeError):
        case = {}
    kind = s.get("kind", "")
    scene = registry().get(kind)
    history = scene.history_of(s) if scene and scene.history_of else s.get("history")
    timings = [{"phase": k, "value": (f"{v:.1f} s" if k != "overhead_fraction" else _pct(v))}
               for k, v in (s.get("wall_time_s") or {}).items()]
    shown = (*RENDERED, *(scene.figures if scene else ()), *CONVERGENCE)
    pictures = [{"src": _data_uri(out / f), "caption": c, "file": f} for f, c in shown if (out / f).exists()]
    return {"name": s.get("case", out.name), "kind": kind, "status": s.get("status", "unknown"),
            "started": s.get("started", ""), "error": s.get("error"),
            "description": case.get("case", {}).get("description", ""),
            "parameters": case_parameters(case, kind), "tables": scene_tables(scene, s),
            "beds": beds_rows(s), "history": history_rows(history, scene.sag_history_key if scene else None),
            "converged": s.get("converged"), "ended_by": s.get("ended_by"), "timings": timings,
            "dem_timing": dem_timing_rows(s),
            "engines": s.get("engines") or {}, "warnings": s.get("warnings") or [], "checks": s.get("checks") or [],
            "pictures": pictures, "folder": str(out)}


def write_report(out: Path) -> Path:
    """Render report.html into ``out`` from what the folder holds."""
    import jinja2

    env = jinja2.Environment(loader=jinja2.PackageLoader("coupler.reports", "templates"),
                             autoescape=jinja2.select_autoescape(["html", "j2"]),
                             undefined=jinja2.StrictUndefined)  # a template typo fails the test, not silently
    text = env.get_template("report.html.j2").render(**context(out))
    path = Path(out) / "report.html"
    tmp = path.with_suffix(".html.tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)
    return path


def failure_page(out: Path, why: str) -> Path:
    """A minimal report.html when the real one cannot be built: says where the results are."""
    path = Path(out) / "report.html"
    path.write_text("<!doctype html><meta charset='utf-8'><title>report not built</title>"
                    f"<p>The report of this run could not be built: {html.escape(why)}. "
                    "summary.json and the other files of this folder hold the results.</p>\n", encoding="utf-8")
    return path
