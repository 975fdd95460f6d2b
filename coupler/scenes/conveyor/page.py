"""The conveyor's part of the generic reports, through the hooks of its Scene (coupler/scenes/__init__.py):
its tables in report.html (the middle idler's bearing loads beside Table 1 and the baselines, the sag
against the string value, the main resistance), its chart (bearing_loads.png), the PNGs the page shows,
and what a run of independent beds combines of its summaries (coupler/reports/bed_report.py)."""
from __future__ import annotations

from ...reports.outputs import BarChart
from ...reports.report_html import _num
from .. import BedOutputs, ReportTable
from .report import ONE_BED, TABLE1_KEYS
from .resistance import report_rows

# (file, caption) of the PNGs report.html shows after the rendered scene
FIGURES = (("bearing_loads.png", "Middle-station bearing loads with ± 2 standard errors, beside Table 1 and the baseline"),
           ("deflection_longitudinal.png", "Centre-line deflection against the string value"),
           ("section_midspan.png", "Transverse section at mid-span"))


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


def sag_rows(s: dict) -> list[list[str]]:
    m = s.get("metrics", {})
    if "sag_mid_span_m" not in m:
        return []
    se = m.get("sag_mid_span_se_m")
    mm = lambda v: "–" if v is None else f"{1e3 * v:.2f}"  # noqa: E731
    n = (s.get("beds") or {}).get("combined", 1)
    which = f"mean of {n} beds ± 1 SE combined" if n >= 2 else f"± 1 SE, {ONE_BED}"
    return [[f"mid-span sag, coupled ({which})", mm(m["sag_mid_span_m"]) + (f" ± {mm(se)}" if se else ""), "mm"],
            ["string value q a²/(8T)", mm(m.get("sag_string_qa2_8T_m")), "mm"],
            ["sag / string value", _num(m.get("sag_over_string"), 3), ""],
            ["one-way (rigid belt) sag", mm(m.get("one_way_sag_mid_span_m")), "mm"],
            ["belt self-weight only", mm(m.get("sag_belt_only_m")), "mm"]]


def report_tables(s: dict) -> list[ReportTable]:
    """The conveyor's tables of report.html: bearing loads, sag, main resistance (those the run reached)."""
    out = []
    b = bearing_table(s)
    if b:
        out.append(ReportTable(
            "Bearing loads, middle station [N]", "bearing-loads", ("load", b["sim_label"], b["se_label"], *b["columns"]),
            [[r["key"], r["sim"], r["se"], *r["others"]] for r in b["rows"]], "lsr" + "r" * len(b["columns"]),
            b["note"] + " Table 1: Dratt et al. 2012. The Krause/Hettler-type model is a reconstruction "
            "(docs/analytic-baselines.md).", "error-bars"))
    sag = sag_rows(s)
    if sag:
        out.append(ReportTable("Sag against the string value", "sag", ("quantity", "value", "unit"), sag, "lrl"))
    mr = report_rows(s.get("main_resistance"))  # docs/energy.md
    if mr:
        out.append(ReportTable(
            "Main resistance, carrying strand [N/m of conveyor]", "main-resistance",
            ("part", "value ± 1 SE", "rubber data's range", "unit", "note"),
            [[r["what"], r["value"], r["range"], r["unit"], r["note"]] for r in mr], "lsrll",
            "SE: this bed's window only (every force sample through the same chain). The range is the rubber data's "
            "(E′ 5–15 MPa, tan δ 0.05–0.25, the carcass's loss assumed), stated apart: the rubber values are assumed "
            "presets, not measured (docs/energy.md). Not in the sum: the return strand and the idlers' bearings and "
            "seals."))
    return out


def charts(s: dict) -> list:
    """bearing_loads.png: grouped bars per Table 1 load, this run with ± 2 SE error bars beside the
    baseline and Table 1; none when the run has no bearing loads (it stopped before its report)."""
    sim = s.get("bearing_loads_middle_station_N")
    if not sim:
        return []
    se = s.get("bearing_loads_middle_station_se_N") or {}
    base = s.get("baselines", {})
    t1 = base.get("seed_table1_N", {}) if base.get("seed_table1_applies", True) else {}
    n = (s.get("beds") or {}).get("combined", 1)
    series = [(f"mean of {n} beds (± 2 SE)" if n >= 2 else "this run (± 2 SE, this bed's window only)", sim,
               {k: 2 * (v or 0.0) for k, v in se.items()} if se else None),
              ("Krause/Hettler type, our reconstruction", base.get("krause_hettler_reconstruction_N"), None),
              ("seed Table 1, Krause/Hettler", t1.get("krause_hettler"), None),
              ("seed Table 1, FEM–DEM", t1.get("fem_dem"), None)]
    return [BarChart("bearing_loads.png", list(TABLE1_KEYS), series,
                     "bearing load (Table 1 names: roll 1 left wing, 2 centre, 3 right wing; a outer, b inner)",
                     "load [N]", f"{s.get('case', '')}: middle-station bearing loads")]


def _standard_errors(summary: dict) -> dict:
    m = summary["metrics"]
    return {"bearing_loads_middle_N": summary.get("bearing_loads_middle_station_se_N"),
            "sag_mid_span_m": m.get("sag_mid_span_se_m"), "roll_load_total_N": m.get("roll_load_total_se_N")}


# The sections that are the answer, averaged over the beds; the ones that are the same in every bed
BED_OUTPUTS = BedOutputs(
    combined=("bearing_loads_middle_station_N", "bearing_loads_middle_station_se_N", "metrics", "flexure_resistance",
              "main_resistance", "bearing_loads_all_stations", "roll_support"),
    same_in_every_bed=("mode", "fe", "belt_section", "baselines", "bearing_convention"),
    least=(("metrics.membrane_forces", "min_principal.N_per_m"), ("load_carried", "fraction")),
    standard_errors=_standard_errors,
    dropped=("bed_scatter",))  # the one-bed note: N beds measure their scatter
