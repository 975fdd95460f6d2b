"""The conveyor's main resistance (summary['main_resistance'], built by
coupler/scenes/conveyor/energy.py; docs/energy.md) as a person reads it: the rows of report.html's
table (page.py) and the lines appended to bearing_loads.txt (report.py), a module
of its own so that neither of those imports energy.py."""
from __future__ import annotations

import math


def _pm(v, se, d=2):
    if v is None:
        return "–"
    return f"{v:.{d}f}" + (f" ± {se:.{d}f}" if se is not None and math.isfinite(se) else "")


def _rng(r, d=2):
    return "–" if not r else f"{r[0]:.{d}f} … {r[1]:.{d}f}"


def report_rows(block) -> list[dict]:
    """The main-resistance table's rows: part, N/m ± SE, rubber data's range."""
    if not block:
        return []
    rows = []
    for key, name in (("indentation", "indentation rolling resistance (bottom cover, carrying rolls)"),
                      ("belt_flexure", "belt flexure (cyclic strains of the belt)"),
                      ("bulk_flexure", "bulk flexure (DEM)")):
        p = block.get(key) or {}
        rows.append({"what": name, "value": _pm(p.get("per_metre_N_per_m"), p.get("per_metre_se_N_per_m")),
                     "range": _rng(p.get("rubber_range_N_per_m")) if key != "bulk_flexure" else "(no rubber data)",
                     "unit": "N/m", "note": p.get("why_not", "")})
    rows.append({"what": "sum, carrying strand", "value": _pm(block["sum_N_per_m"], block.get("sum_se_N_per_m")),
                 "range": _rng(block.get("sum_rubber_range_N_per_m")), "unit": "N/m", "note": ""})
    rows.append({"what": "equivalent f = sum / (g (2 q_B + q_G))",
                 "value": _pm(block["f_equivalent"], block.get("f_equivalent_se"), 4),
                 "range": _rng(block.get("f_equivalent_rubber_range"), 4), "unit": "",
                 "note": f"DIN 22101 f = {block['f_din']:g}: {block['din_main_resistance_N_per_m']:.1f} N/m"})
    c = block.get("cema")
    if c:
        rows.append({"what": "CEMA classic, carrying strand K_y (W_b + W_m)", "value": f"{c['carrying_strand_N_per_m']:.2f}",
                     "range": "(no error: a design factor)", "unit": "N/m",
                     "note": f"K_y = {c['K_y']:.4f}; with idlers K_x and return strand {c['total_N_per_m']:.1f} N/m, "
                             f"f = {c['f_equivalent']:.4f}" + (f" ({c['note']})" if c.get("note") else "")})
    return rows


def bearing_text(block, beds: int = 1) -> str:
    """The main-resistance lines appended to bearing_loads.txt ('' when the block is absent);
    ``beds``: how many independent beds the ± combines."""
    if not block:
        return ""
    err = "this bed's window only" if beds < 2 else f"SE of the mean of {beds} independent beds"
    lines = ["", f"main resistance per metre of conveyor, carrying strand (± 1 sigma, {err}; "
             "[...] the rubber data's range, assumed values: docs/energy.md):"]
    for r in report_rows(block):
        lines.append(f"  {r['what']}: {r['value']} {r['unit']}".rstrip() + f"  [{r['range']}]"
                     + (f"  {r['note']}" if r["note"] else ""))
    lines.append("  not in the sum: return strand, idler bearings and seals (DIN's q_RO, q_RU); DIN 22101 f = 0.02 "
                 f"gives {block['din_main_resistance_N_per_m']:.1f} N/m for both strands, "
                 f"{block['din_carrying_side_N_per_m']:.1f} N/m for the carrying side's g (q_B + q_G)")
    return "\n".join(lines)
