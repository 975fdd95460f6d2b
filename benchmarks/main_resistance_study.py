"""The main resistance against belt speed, idler pitch, tension and roll diameter on the seed scene.

Two kinds of row (docs/studies.md, "Main resistance"):

* FE only (tension, roll diameter, speed): one coupled run's DEM load (RESULTS/nodal_forces.csv, the
  last window's mean) on the rebuilt FE belt (coupler/scenes/conveyor/model.py, as coupler/calibrate.py does),
  re-solved per tension (ShellModel.update_tension); the roll diameter enters the indentation model
  only (the FE's rolls are lines); the speed enters the frequencies only (indentation V / 2a, belt
  flexure n V / L), since the case's E' and tan delta hold at every frequency (no master curve: docs/
  energy.md). The bulk flexure is a DEM output: held at the base run's value in these rows.
* DEM (pitch; with --dem-checks also two tensions and two speeds): one short coupled run per point,
  one at a time, each its own summary.json's main_resistance block. Pitch changes the load per
  station and the bed's fore/aft shape, so it is run, not scaled.

Every number rests on one bed's load per point: the between-bed scatter of the base scene is measured
apart (a dem.beds run, docs/energy.md) and printed beside the rows when --beds gives its folder.

    PYTHONPATH=. .venv/bin/python benchmarks/main_resistance_study.py --base RESULTS [--work /tmp/mrs] [--dem-checks]
        [--beds BEDS_RESULTS]

writes docs/studies/main_resistance_{tension,roll_diameter,speed,pitch}.csv, docs/img/main_resistance_study.png.
"""
from __future__ import annotations

import argparse
import csv
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from adapters.interfaces import G  # noqa: E402
from coupler.baselines import cema  # noqa: E402
from coupler.case.case import load_case  # noqa: E402
from coupler.scenes.conveyor import membrane as membrane_check  # noqa: E402
from coupler.scenes.conveyor import model as conveyor_model  # noqa: E402
from coupler.scenes.conveyor import energy as conveyor_energy  # noqa: E402

TENSIONS = (5e3, 7.5e3, 10e3, 15e3, 20e3, 25e3)  # N: the seed rig's 5-25 kN
DIAMETERS = (0.089, 0.108, 0.133, 0.159, 0.194)  # m: DIN 15207-1's series
SPEEDS = (1.0, 2.0, 3.0, 4.0, 5.0)  # m/s
PITCHES = (0.75, 1.25, 1.5)  # m, DEM runs (1.0 is the base)
DEM_TENSIONS = (5e3, 15e3, 25e3)  # 5 kN: refused by the membrane guard (said in the log)
DEM_SPEEDS = (1.0, 4.0)
COLUMNS = ("variable", "value", "kind", "indentation_N_per_m", "belt_flexure_N_per_m", "bulk_flexure_N_per_m",
           "sum_N_per_m", "sum_se_N_per_m", "f_equivalent", "indentation_frequency_centre_Hz",
           "belt_flexure_frequencies_Hz", "cema_carrying_N_per_m", "cema_total_N_per_m", "cema_f", "cema_note",
           "membrane")


def _row(var, val, kind, ind, bf, bulk, q_B, q_G, pitch, tension, D, se=None, f_ind=None, f_bf=None,
         membrane="tension"):
    s = ind + bf + bulk
    c = cema.classic(q_B, q_G, pitch, tension, D)
    return {"variable": var, "value": val, "kind": kind, "indentation_N_per_m": ind, "belt_flexure_N_per_m": bf,
            "bulk_flexure_N_per_m": bulk, "sum_N_per_m": s, "sum_se_N_per_m": se,
            "f_equivalent": s / (G * (2 * q_B + q_G)), "indentation_frequency_centre_Hz": f_ind,
            "belt_flexure_frequencies_Hz": None if f_bf is None else f"{f_bf[0]:.1f}-{f_bf[1]:.0f}",
            "cema_carrying_N_per_m": c.carrying_strand_N_per_m, "cema_total_N_per_m": c.total_N_per_m,
            "cema_f": c.f_equivalent, "cema_note": c.note, "membrane": membrane}


def fe_only(base: Path):
    """Rows of the FE-only sweeps from one run's results folder."""
    case = load_case(base)
    b = case["belt"]
    summary = json.loads((base / "summary.json").read_text())
    mr = summary["main_resistance"]
    q_B, q_G, bulk = mr["q_B_belt_kg_per_m"], mr["q_G_bulk_kg_per_m"], mr["bulk_flexure"]["per_metre_N_per_m"]
    bm, model = conveyor_model.build_model(case)
    rows_csv = np.loadtxt(base / "nodal_forces.csv", delimiter=",", skiprows=1)
    if rows_csv.shape[0] != len(bm.mesh.nodes) or np.abs(rows_csv[:, :3] - bm.mesh.nodes).max() > 1e-6:
        raise SystemExit(f"{base}/nodal_forces.csv does not belong to this case's belt mesh")
    F = rows_csv[:, 3:6]
    energy = conveyor_energy.MainResistance(case, bm, model)
    T0, D0, V0, a = b["tension"], b["roll_diameter"], b["speed"], b["pitch"]
    rows = {"tension": [], "roll_diameter": [], "speed": []}
    for T in TENSIONS:
        model.update_tension(T)
        sol = model.solve(F, self_weight=True)
        p = energy.fe_parts(sol)
        # the coupled run's guard on the same solution: below ~8.9 kN the membrane force along the belt
        # turns strongly compressive and the linear shell no longer holds (docs/stability/low_tension.md)
        mem = membrane_check.assess(model.membrane_forces(sol), {**b, "tension": T})["verdict"]
        rows["tension"].append(_row("tension_N", T, "FE only", p["indentation_N_per_m"], p["belt_flexure_N_per_m"],
                                    bulk, q_B, q_G, a, T, D0, f_ind=p["indentation_frequency_Hz"][1],
                                    f_bf=p["belt_flexure_frequency_Hz"], membrane=mem))
    model.update_tension(T0)
    sol = model.solve(F, self_weight=True)
    for D in DIAMETERS:
        p = energy.fe_parts(sol, roll_diameter=D)
        rows["roll_diameter"].append(_row("roll_diameter_m", D, "FE only", p["indentation_N_per_m"],
                                          p["belt_flexure_N_per_m"], bulk, q_B, q_G, a, T0, D,
                                          f_ind=p["indentation_frequency_Hz"][1], f_bf=p["belt_flexure_frequency_Hz"]))
    for V in SPEEDS:
        p = energy.fe_parts(sol, speed=V)
        rows["speed"].append(_row("speed_m_per_s", V, "FE only (bulk flexure of 2 m/s)", p["indentation_N_per_m"],
                                  p["belt_flexure_N_per_m"], bulk, q_B, q_G, a, T0, D0,
                                  f_ind=p["indentation_frequency_Hz"][1], f_bf=p["belt_flexure_frequency_Hz"]))
    base_row = _row("base", 0, "DEM", mr["indentation"]["per_metre_N_per_m"], mr["belt_flexure"]["per_metre_N_per_m"],
                    bulk, q_B, q_G, a, T0, D0, se=mr.get("sum_se_N_per_m"))
    return case, rows, base_row


def run_variant(case_dir: Path, work: Path, name: str, changes: dict) -> dict:
    """One coupled run of the case with [belt] keys changed; its summary's main_resistance block."""
    out = work / name
    res = out / "results" / "summary.json"
    if not res.is_file():
        shutil.rmtree(out, ignore_errors=True)
        out.mkdir(parents=True)
        text = (case_dir / "case.toml").read_text()
        for k, v in changes.items():
            text, n = re.subn(rf"^{k}\s*=.*$", f"{k} = {v!r}", text, count=1, flags=re.M)
            if n != 1:
                raise SystemExit(f"{case_dir}/case.toml has no line '{k} = ...'")
        (out / "case.toml").write_text(text)
        print(f"running {name} ...", flush=True)
        subprocess.run([sys.executable, "-m", "coupler", str(out), "--quiet"], check=False)
    s = json.loads(res.read_text()) if res.is_file() else {}
    if s.get("status") != "done" or not s.get("main_resistance"):  # refused or failed: said, not fatal
        print(f"  {name}: status {s.get('status')}, no main resistance: {str(s.get('error'))[:300]}")
        return None
    return {**s["main_resistance"], "membrane": ((s.get("metrics") or {}).get("membrane_forces") or {}).get("verdict")}


def dem_rows(case, case_dir: Path, work: Path, checks: bool) -> dict:
    b = case["belt"]
    plan = [("pitch", "pitch_m", p, {"pitch": p}) for p in PITCHES]
    if checks:
        plan += [("tension", "tension_N", t, {"tension": t}) for t in DEM_TENSIONS]
        plan += [("speed", "speed_m_per_s", v, {"speed": v}) for v in DEM_SPEEDS]
    rows = {"pitch": [], "tension": [], "speed": []}
    for axis, var, val, ch in plan:
        mr = run_variant(case_dir, work, f"{axis}_{val:g}", ch)
        if mr is None:
            continue
        pitch, T, V = ch.get("pitch", b["pitch"]), ch.get("tension", b["tension"]), ch.get("speed", b["speed"])
        ind = mr["indentation"]
        rows[axis].append(_row(var, val, "DEM", ind["per_metre_N_per_m"], mr["belt_flexure"]["per_metre_N_per_m"],
                               mr["bulk_flexure"]["per_metre_N_per_m"], mr["q_B_belt_kg_per_m"],
                               mr["q_G_bulk_kg_per_m"], pitch, T, b["roll_diameter"], se=mr.get("sum_se_N_per_m"),
                               f_ind=ind["rolls"]["roll2"]["frequency_Hz"] if "rolls" in ind and "roll2" in ind["rolls"]
                               else None, membrane=mr["membrane"]))
    return rows


def slope(x, y):
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])


def write(rows: dict, docs: Path):
    for axis, rs in rows.items():
        with open(docs / "studies" / f"main_resistance_{axis}.csv", "w", newline="") as fh:
            w = csv.DictWriter(fh, COLUMNS)
            w.writeheader()
            for r in rs:
                w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else ("" if v is None else v)) for k, v in r.items()})


def chart(rows: dict, path: Path, base_row: dict):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(2, 2, figsize=(10, 7.5), sharey=True)
    parts = (("indentation_N_per_m", "indentation", "C0"), ("belt_flexure_N_per_m", "belt flexure", "C1"),
             ("bulk_flexure_N_per_m", "bulk flexure (DEM)", "C2"), ("sum_N_per_m", "sum", "k"),
             ("cema_carrying_N_per_m", "CEMA $K_y(W_b+W_m)$", "C3"))
    titles = {"tension": ("belt tension [kN]", 1e-3), "roll_diameter": ("roll diameter [mm]", 1e3),
              "speed": ("belt speed [m/s]", 1.0), "pitch": ("idler pitch [m]", 1.0)}
    for ax, axis in zip(axs.ravel(), ("tension", "roll_diameter", "speed", "pitch")):
        lab, sc = titles[axis]
        fe = [r for r in rows[axis] if r["kind"] != "DEM"]
        dem = [r for r in rows[axis] if r["kind"] == "DEM"]
        if axis == "pitch":  # the base run is the pitch-1 m point
            dem = sorted(dem + [{**base_row, "value": 1.0}], key=lambda r: r["value"])
        for key, name, col in parts:
            ls = "--" if key.startswith("cema") else "-"
            if fe:
                ax.plot([r["value"] * sc for r in fe], [r[key] for r in fe], ls, color=col, marker=".", label=name)
            if dem:
                ax.plot([r["value"] * sc for r in dem], [r[key] for r in dem], "o" if fe else ls + "o",
                        color=col, mfc="none" if fe else col, label=None if fe else name)
        bad = [r["value"] * sc for r in fe if r["membrane"] == "strongly compressive"]
        if bad:  # where the coupled run's membrane guard refuses the linear shell
            ax.axvspan(min(bad) - 0.3, max(bad) + 0.3, color="0.85", zorder=0)
            ax.text(min(bad), ax.get_ylim()[1] * 0.93, "membrane\ncompressive:\nrefused", fontsize=7)
        ax.set_xlabel(lab + ("  (lines FE only, circles DEM runs)" if fe and dem else
                             "  (DEM runs)" if dem else "  (FE only)"))
        ax.grid(alpha=0.3)
    axs[0, 0].set_ylabel("N per metre of conveyor")
    axs[1, 0].set_ylabel("N per metre of conveyor")
    axs[0, 0].legend(fontsize=8)
    fig.suptitle("Main resistance, carrying strand (three_idlers_quick, one bed's load per point)", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def beds_scatter(beds: Path) -> dict:
    """Between-bed standard deviation of each part from a dem.beds run's beds.csv."""
    with open(beds / "beds.csv") as fh:
        rs = [r for r in csv.DictReader(fh) if r["status"] == "done"]
    out = {}
    for k in ("main_resistance.indentation.per_metre_N_per_m", "main_resistance.belt_flexure.per_metre_N_per_m",
              "main_resistance.bulk_flexure.per_metre_N_per_m", "main_resistance.sum_N_per_m",
              "main_resistance.f_equivalent"):
        if k in rs[0]:
            v = np.array([float(r[k]) for r in rs])
            w = np.array([float(r[k + " (window se)"]) for r in rs]) if k + " (window se)" in rs[0] else None
            out[k.split(".", 1)[1]] = {"mean": v.mean(), "sd": v.std(ddof=1), "beds": len(v),
                                       "window_se_rms": None if w is None else float(np.sqrt(np.mean(w ** 2)))}
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", type=Path, required=True, help="a finished conveyor run's results folder")
    ap.add_argument("--case", type=Path, default=ROOT / "cases" / "three_idlers_quick")
    ap.add_argument("--work", type=Path, default=Path("/tmp/main_resistance_study"))
    ap.add_argument("--dem-checks", action="store_true", help="also DEM runs at 2 tensions and 2 speeds")
    ap.add_argument("--beds", type=Path, help="a dem.beds run's results folder: the between-bed scatter")
    ap.add_argument("--docs", type=Path, default=ROOT / "docs")
    args = ap.parse_args()
    case, rows, base_row = fe_only(args.base)
    for axis, rs in dem_rows(case, args.case, args.work, args.dem_checks).items():
        rows[axis] = rows.get(axis, []) + rs
    write(rows, args.docs)
    chart(rows, args.docs / "img" / "main_resistance_study.png", base_row)
    for axis, rs in rows.items():
        print(f"\n{axis}:")
        print("  value      kind    indent  beltflex  bulk    sum     f       CEMA carrying  CEMA total")
        for r in rs:
            se = f" ± {r['sum_se_N_per_m']:.2f}" if r["sum_se_N_per_m"] is not None else ""
            print(f"  {r['value']:<9g} {r['kind'][:7]:<7} {r['indentation_N_per_m']:6.2f} {r['belt_flexure_N_per_m']:8.2f}"
                  f" {r['bulk_flexure_N_per_m']:6.2f} {r['sum_N_per_m']:6.2f}{se} {r['f_equivalent']:.4f}"
                  f" {r['cema_carrying_N_per_m']:8.2f} {r['cema_total_N_per_m']:10.2f}"
                  + ("" if r["membrane"] == "tension" else f"  [membrane {r['membrane']}]") + f" {r['cema_note']}")
    fd = [r for r in rows["roll_diameter"]]
    ft = [r for r in rows["tension"] if r["kind"] != "DEM" and r["membrane"] != "strongly compressive"]
    print(f"\nindentation vs roll diameter: log-log slope {slope([r['value'] for r in fd], [r['indentation_N_per_m'] for r in fd]):.4f}"
          " (model: -2/3)")
    print(f"belt flexure vs tension (FE only): log-log slope {slope([r['value'] for r in ft], [r['belt_flexure_N_per_m'] for r in ft]):.3f}"
          " over the rows the linear shell holds (tensioned beam: -> -1 for k a >> 1)")
    if args.beds:
        for k, v in beds_scatter(args.beds).items():
            print(f"between beds, {k}: mean {v['mean']:.4g}, sd {v['sd']:.3g} over {v['beds']} beds"
                  + (f"; one window's se (rms) {v['window_se_rms']:.3g}" if v["window_se_rms"] is not None else ""))


if __name__ == "__main__":
    main()
