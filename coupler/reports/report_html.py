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

from .main_resistance import report_rows
from .results import case_file_as_run

TABLE1_KEYS = ("Fr1a", "Fr1b", "Fa1", "Fr2a", "Fr2b", "Fr3a", "Fr3b", "Fa3")
# Pictures in the order they are shown, with their captions; missing files are skipped.
PICTURES = (
    ("scene_oblique.png", "Rendered scene, oblique view"),
    ("scene_axial.png", "Rendered scene, view along the axis"),
    ("bearing_loads.png", "Middle-station bearing loads with ± 2 standard errors, beside Table 1 and the baseline"),
    ("deflection_longitudinal.png", "Centre-line deflection against the string value"),
    ("section_midspan.png", "Transverse section at mid-span"),
    ("convergence.png", "Coupling convergence"),
    ("deflection_triangle6.png", "Deflection line, triangle6 elements"),
    ("deflection_quad9.png", "Deflection line, quad9 elements"),
)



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


ONE_BED = "this bed's window only"


def bearing_table(s: dict) -> dict | None:
    """Middle-station bearing loads ± SE beside the one-way answer, the baseline and Table 1
    (the seed's scene only); labelled by how many beds the numbers are of."""
    sim = s.get("bearing_loads_middle_station_N")
    if not sim:
        return None
    se = s.get("bearing_loads_middle_station_se_N") or {}
    base = s.get("baselines", {})
    t1 = base.get("seed_table1_N", {}) if base.get("seed_table1_applies", True) else {}
    beds = s.get("beds") or {}
    n = beds.get("combined", 1)
    if n >= 2:
        out = beds.get("outputs") or {}
        stat = lambda k: out.get(f"bearing_loads_middle_station_N.{k}") or {}  # noqa: E731
        iv = lambda v: "–" if not v else f"{v[0]:.1f} … {v[1]:.1f}"  # noqa: E731
        cols = [("between-bed sd", {k: stat(k).get("between_bed_sd") for k in TABLE1_KEYS}, ".2f"),
                ("window SE (rms)", {k: stat(k).get("within_window_se") for k in TABLE1_KEYS}, ".2f"),
                ("95 % interval", {k: iv(stat(k).get("interval_95")) for k in TABLE1_KEYS}, "")]
        head = (f"mean of {n} beds", f"± 1 SE, {n} beds combined")
        note = (f"Every value is the mean over {n} independent beds (insertion seeds "
                f"{', '.join(str(beds['seeds'][i]) for i in beds.get('done', []))}); SE = between-bed sd / √N, at "
                "least the windows' √(mean se²/N); the 95 % interval uses Student t with N − 1 degrees of freedom.")
    else:
        scatter = (s.get("bed_scatter") or {}).get("typical_sd") or {}
        cols = [("typical bed-to-bed sd (measured)", {k: scatter.get(k) for k in TABLE1_KEYS}, ".2f")]
        head = ("this run", f"± 1 SE, {ONE_BED}")
        note = (f"SE: {ONE_BED} — 1 σ of its last window's mean from the force samples, autocorrelation accounted "
                "for; it does not contain the scatter between particle beds. The typical bed-to-bed sd was measured "
                f"on {'; '.join((s.get('bed_scatter') or {}).get('source') or ['another run'])}; set dem.beds = 2 "
                "or more for error bars that contain it.")
    cols += [("one-way (iteration 1)", s.get("metrics", {}).get("one_way_bearing_loads_middle_N") or {}, ".1f"),
             ("Krause/Hettler type (our reconstruction)", base.get("krause_hettler_reconstruction_N") or {}, ".1f")]
    if t1:
        cols += [("seed Table 1, Krause/Hettler", t1.get("krause_hettler") or {}, ".1f"),
                 ("seed Table 1, FEM–DEM", t1.get("fem_dem") or {}, ".1f")]
    rows = []
    for k in TABLE1_KEYS:
        rows.append({"key": k, "sim": f"{sim[k]:.1f}", "se": f"{se[k]:.2f}" if se.get(k) is not None else "–",
                     "others": [("–" if c.get(k) is None else f"{c[k]:{f}}") for _, c, f in cols]})
    if base.get("seed_table1_note"):
        note += " " + base["seed_table1_note"][0].upper() + base["seed_table1_note"][1:] + "."
    return {"columns": [c for c, _, _ in cols], "rows": rows, "sim_label": head[0], "se_label": head[1],
            "note": note}


def beds_rows(s: dict) -> list[dict]:
    """A multi-bed run's beds: seed, status, and where each one's own report is."""
    beds = s.get("beds") or {}
    return [{"bed": r["bed"], "seed": r["seed"], "status": r["status"], "error": r.get("error") or "",
             "report": f"{r['folder']}/report.html", "time": _num(r.get("wall_time_s"), 3)}
            for r in beds.get("runs") or []] if beds.get("combined", 1) >= 2 else []


def sag_rows(s: dict) -> list[dict]:
    m = s.get("metrics", {})
    if "sag_mid_span_m" not in m:
        return []
    se = m.get("sag_mid_span_se_m")
    mm = lambda v: "–" if v is None else f"{1e3 * v:.2f}"  # noqa: E731
    n = (s.get("beds") or {}).get("combined", 1)
    which = f"mean of {n} beds ± 1 SE combined" if n >= 2 else f"± 1 SE, {ONE_BED}"
    return [{"what": f"mid-span sag, coupled ({which})", "value": mm(m["sag_mid_span_m"]) + (f" ± {mm(se)}" if se else ""),
             "unit": "mm"},
            {"what": "string value q a²/(8T)", "value": mm(m.get("sag_string_qa2_8T_m")), "unit": "mm"},
            {"what": "sag / string value", "value": _num(m.get("sag_over_string"), 3), "unit": ""},
            {"what": "one-way (rigid belt) sag", "value": mm(m.get("one_way_sag_mid_span_m")), "unit": "mm"},
            {"what": "belt self-weight only", "value": mm(m.get("sag_belt_only_m")), "unit": "mm"}]


def _main_resistance_rows(s: dict) -> list[dict]:
    return report_rows(s.get("main_resistance"))  # the conveyor's table (docs/energy.md)


def history_rows(history: list[dict]) -> list[dict]:
    def sag(h):  # the conveyor's history names its mid-span sag, the rig's its maximum (mid-length)
        return h.get("sag_mid_m", h.get("sag_max_m"))

    rows = []
    for h in history or []:
        b = h.get("bounds") or {}
        rows.append({"it": h.get("iteration"), "res_u": _pct(h.get("residual_displacement")),
                     "bound_u": _pct(b.get("displacement")) + (" (noise)" if b.get("displacement_by") == "noise" else ""),
                     "res_f": _pct(h.get("residual_load")),
                     "bound_f": _pct(b.get("load")) + (" (noise)" if b.get("load_by") == "noise" else ""),
                     "w_max": "–" if h.get("w_max_m") is None else f"{1e3 * h['w_max_m']:.3f}",
                     "sag": "–" if sag(h) is None else f"{1e3 * sag(h):.2f}",
                     "omega": _num(h.get("relaxation_factor"), 3), "t": _num(h.get("sim_time_s"), 4),
                     "steady": {True: "yes", False: "no"}.get((h.get("steady") or {}).get("steady"), "–"),
                     "held": "yes" if h.get("wall_held") else ""})
    return rows


def plate_rows(s: dict) -> list[dict]:
    """Per element type of the plate validation: deflections and errors."""
    rows = []
    for ct, e in (s.get("element_types") or {}).items():
        if "w_max_dem_m" not in e:
            continue
        rows.append({"ct": ct, "dem": f"{1e3 * e['w_max_dem_m']:.4f}", "uni": f"{1e3 * e['w_max_uniform_m']:.4f}",
                     "cf": f"{1e3 * e['w_max_closed_form_m']:.4f}", "err": _pct(e.get("error_max_deflection")),
                     "err_cf": _pct(e.get("error_vs_closed_form")), "it": e.get("iterations"),
                     "ended": e.get("ended_by")})
    return rows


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
    out = Path(out)
    s = json.loads((out / "summary.json").read_text())
    try:
        case = tomllib.loads(case_file_as_run(out).read_text())
    except (OSError, tomllib.TOMLDecodeError):
        case = {}
    kind = s.get("kind", "")
    history = s.get("history")
    if history is None and s.get("element_types"):  # the plate: one loop per element type
        history = next(iter(s["element_types"].values())).get("history")
    timings = [{"phase": k, "value": (f"{v:.1f} s" if k != "overhead_fraction" else _pct(v))}
               for k, v in (s.get("wall_time_s") or {}).items()]
    pictures = [{"src": _data_uri(out / f), "caption": c, "file": f} for f, c in PICTURES if (out / f).exists()]
    return {"name": s.get("case", out.name), "kind": kind, "status": s.get("status", "unknown"),
            "started": s.get("started", ""), "error": s.get("error"),
            "description": case.get("case", {}).get("description", ""),
            "parameters": case_parameters(case, kind), "bearing": bearing_table(s), "sag": sag_rows(s),
            "main_resistance": _main_resistance_rows(s),
            "beds": beds_rows(s),
            "plate": plate_rows(s), "history": history_rows(history),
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
