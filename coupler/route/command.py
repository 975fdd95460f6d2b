"""`coupler route ROUTE_DIR [--out DIR] [--design-only] [--executor local|slurm] [--cores N] [--cells DIR]`:
validate ROUTE_DIR/route.toml and write the design-code answer (route.csv, summary.json, route.png) to
ROUTE_DIR/results; with a [cells] base case also the coupled answer beside it (coupler/route/coupled.py:
the carrying cells run as a study, locally or as a Slurm array, resumable; route.html the page a designer
reads). `coupler route --keys` lists every key of route.toml."""
from __future__ import annotations

import argparse
import html
import time
from pathlib import Path

from ..case.schema import reference
from ..reports.outputs import Text
from ..reports.results import write, write_summary
from . import answer
from .design import design
from .load import load_route
from .schema import FLIGHT, FLIGHTS, SECTIONS


def main(argv) -> int:
    p = argparse.ArgumentParser(prog="coupler route", description="a conveyor's route: the tension profile, "
                                "drive force and power, take-up and sag along it by DIN 22101 (CEMA beside) and, "
                                "with [cells], from coupled cells at the route's tensions")
    p.add_argument("route_dir", metavar="ROUTE_DIR", nargs="?", help="folder holding route.toml")
    p.add_argument("--out", metavar="DIR", help="results folder (default ROUTE_DIR/results)")
    p.add_argument("--keys", action="store_true", help="list every key of route.toml and stop")
    p.add_argument("--design-only", action="store_true", help="the design-code answer only, no cells")
    p.add_argument("--executor", choices=("local", "slurm"), default="local", help="how the cells run (a study)")
    p.add_argument("--cores", type=int, help="cores the cells' local pool may fill (default: this machine's)")
    p.add_argument("--cells", metavar="DIR", help="the cells' study folder (default: ROUTE_DIR/cells.folder)")
    a = p.parse_args(argv)
    if a.keys:
        print(reference({**SECTIONS, f"[{FLIGHTS}]": FLIGHT}))
        return 0
    if not a.route_dir:
        p.error("ROUTE_DIR is required")
    t0 = time.monotonic()
    route = load_route(a.route_dir)
    d = design(route)
    out = Path(a.out) if a.out else Path(a.route_dir) / "results"
    out.mkdir(parents=True, exist_ok=True)
    s = answer.summary(d)
    din, ce = s["din22101"], s["cema"]
    print(f"{d.route.path}: {s['length_m']:g} m, lift {s['lift_m']:g} m, {s['capacity_t_per_h']:.0f} t/h")
    print(f"DIN 22101 (f = {din['f']:g}): F_H {din['F_H_N'] / 1e3:.2f} kN, F_N {din['F_N_N'] / 1e3:.2f} kN, "
          f"F_St {din['F_St_N'] / 1e3:.2f} kN, F_S {din['F_S_N'] / 1e3:.2f} kN: "
          f"F_U {din['peripheral_force_N'] / 1e3:.2f} kN, {din['power_at_drive_pulley_W'] / 1e3:.1f} kW at the drive pulley, take-up "
          f"{din['take_up_force_N'] / 1e3:.1f} kN ({din['take_up_governed_by']})")
    print(f"CEMA beside: F_U {ce['peripheral_force_N'] / 1e3:.2f} kN, {ce['power_at_drive_pulley_W'] / 1e3:.1f} kW"
          + ("" if ce["in_table"] else f" ({'; '.join(ce['notes'])})"))
    items = [answer.rows(d), answer.plot(d)]
    if route["cells"]["base"] is not None and not a.design_only:
        from .coupled import run

        c = run(route, Path(a.route_dir), d, a.executor, a.cores, Path(a.cells) if a.cells else None)
        if c.pending:
            print(c.pending)
            write_summary(out, {**s, "coupled": {"pending": c.pending}})
            write(out, items)
            return 0
        s["coupled"] = cs = answer.coupled_summary(d, c)
        cs["wall_time_s"] = time.monotonic() - t0
        items = [answer.coupled_rows(d, c), answer.coupled_plot(d, c), Text("route.html", page(s))]
        print(f"coupled cells ({len(c.cells)} cells, {len(c.passes)} pass(es); {c.why}): F_U "
              f"{cs['peripheral_force_N'] / 1e3:.2f} ± {cs['peripheral_force_se_N'] / 1e3:.2f} kN, "
              f"{cs['power_at_drive_pulley_W'] / 1e3:.1f} ± {cs['power_at_drive_pulley_se_W'] / 1e3:.2f} kW at the "
              f"drive pulley" + ("" if cs["power_rubber_range_W"] is None else " (the rubber data's range: "
                                 + " to ".join(f"{W / 1e3:.1f}" for W in cs["power_rubber_range_W"]) + " kW)")
              + f", take-up {cs['take_up_force_N'] / 1e3:.1f} kN")
        if cs["cells_not_converged_N"]:
            print("warning: cells not converged (coupling.max_iterations; their last iteration is used) at "
                  + ", ".join(f"{T / 1e3:g} kN" for T in cs["cells_not_converged_N"]))
    write_summary(out, s)
    write(out, items)
    print(f"results: {out}")
    return 0


def page(s: dict) -> str:
    """route.html: the drive force and power of the three answers, the sag and roll limits, the fits, the
    cells, and route.png (tension and sag along the route, its elevation)."""
    c, din, ce = s["coupled"], s["din22101"], s["cema"]
    e = html.escape

    def kw(W):
        return f"{W / 1e3:.1f}"
    rows = [("coupled cells", f"{c['peripheral_force_N'] / 1e3:.2f} ± {c['peripheral_force_se_N'] / 1e3:.2f}",
             f"{kw(c['power_at_drive_pulley_W'])} ± {c['power_at_drive_pulley_se_W'] / 1e3:.2f}"
             + ("" if c["power_rubber_range_W"] is None else
                f" (rubber data's range {kw(c['power_rubber_range_W'][0])} to {kw(c['power_rubber_range_W'][1])})"),
             f"{c['take_up_force_N'] / 1e3:.1f}"),
            (f"DIN 22101, f = {din['f']:g}", f"{din['peripheral_force_N'] / 1e3:.2f}",
             kw(din["power_at_drive_pulley_W"]), f"{din['take_up_force_N'] / 1e3:.1f}"),
            ("CEMA (classic K_x, K_y)", f"{ce['peripheral_force_N'] / 1e3:.2f}", kw(ce["power_at_drive_pulley_W"]),
             f"{ce['take_up_force_N'] / 1e3:.1f}")]
    table = "".join(f"<tr><td>{e(a)}</td><td>{b}</td><td>{p}</td><td>{t}</td></tr>" for a, b, p, t in rows)
    fits = ""
    for strand, fs in c["fits"].items():
        for n, f in fs.items():
            res = ", ".join(f"{r:.3g}" for r in f["residuals"])
            fits += (f"<tr><td>{strand}</td><td>{e(n)} [{e(f['unit'])}]</td><td>{f['a']:.5g} + {f['b_N']:.5g}/(T + {f['T0_N']:.4g})</td>"
                     f"<td>{res}</td><td>{'' if f['chi2_per_dof'] is None else format(f['chi2_per_dof'], '.3g')}</td></tr>")
    cells = "".join(f"<tr><td>{x['tension_N'] / 1e3:g}</td><td>{x['load_kg_per_m'] or 0:.1f}</td>"
                    f"<td>{'yes' if x['converged'] else 'NO'}</td><td>{e(str(x['folder']))}</td></tr>" for x in c["cells"])
    passed = "; ".join(f"{p['strand']} {p['from_m']:g}-{p['to_m']:g} m (up to {100 * p['largest_sag_ratio']:.2f} % "
                       f"against {100 * p['limit']:g} %)" for p in c["sag_limit_passed"]) or "nowhere"
    roll = c["roll_load_N"]
    return f"""<!doctype html><html><head><meta charset="utf-8"><title>{e(s['route'])}</title>
<style>body{{font-family:sans-serif;max-width:1100px;margin:2em auto}}td,th{{padding:2px 10px;border-bottom:1px solid #ddd}}</style>
</head><body><h1>{e(s['route'])}</h1><p>{e(s['description'])}</p>
<p>{s['length_m']:g} m along the belt, lift {s['lift_m']:g} m, {s['capacity_t_per_h']:.0f} t/h at {s['speed_m_per_s']:g} m/s.</p>
<h2>Drive</h2><table><tr><th>answer</th><th>F_U [kN]</th><th>power at the drive pulley [kW]</th><th>take-up force [kN]</th></tr>{table}</table>
<p>± one standard error, from the cells' error bars through the fits and the integration. {e(c['stopped_because'])}.</p>
<h2>Limits</h2><p>Sag limit passed (coupled): {e(passed)}. Largest roll load {roll['largest']:.0f} N
{'' if roll['rating'] is None else f"against a rating of {roll['rating']:.0f} N" + (' (exceeded)' if roll['rating_exceeded'] else '')}.</p>
<img src="route.png" style="max-width:100%">
<h2>Fits against the tension T [N]</h2><table><tr><th>strand</th><th>quantity</th><th>fit</th><th>residuals at the cells</th><th>chi² / dof</th></tr>{fits}</table>
<p>Idlers' bearings and seals (not in the cells): CEMA's K_x, {c['idler_bearings_N_per_m']['carrying']:.2f} N/m carrying,
{c['idler_bearings_N_per_m']['return']:.2f} N/m return.</p>
<h2>Cells</h2><table><tr><th>tension [kN]</th><th>bulk carried [kg/m]</th><th>converged</th><th>run folder</th></tr>{cells}</table><p>{e(c['cell_identity'])}.</p>
</body></html>
"""
