"""Stability map "low_tension": below which pre-tension does the belt's membrane force turn
compressive?

FE only, the reduced seed conveyor's belt (cases/three_idlers_quick: ST2500 section, 30 deg
three-roll sets at 1 m pitch, two periodic spans) from coupler.scenes.conveyor.model.build_model,
under a fixed load, solved at pre-tensions from 0.2 to 30 kN (one model, re-factorised per
tension). Loads:
  dem       the bulk's load of a finished run (the nodal_forces.csv a 10 kN run of the case leaves
            in its results folder: its last window), used when it exists and belongs to the mesh
  uniform   the seed's cross-section 0.07 m^2 x 1400 kg/m^3 x g spread evenly over the belt
            (vertical, 1.2 kPa): always, and at troughing angles 20, 35 and 45 deg too
  uniform, station_mesh x 2   the same at 30 deg with elements half as long at the idlers
            (the compression peaks over the roll gap next to a station: how much the edge moves)
Self-weight in every solve. Per tension (coupler/scenes/conveyor/membrane.py): the smallest principal
membrane force along the belt and across it and where, the overall smallest principal
force, the mid-span sag, the check's verdict.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from case_runs import ROOT, pyplot

NAME = "low_tension"
TITLE = "Low tension: smallest membrane force along the belt against the pre-tension"

CASE = ROOT / "cases" / "three_idlers_quick"
TENSIONS = (200.0, 500.0, 1e3, 2e3, 3e3, 4e3, 5e3, 6e3, 7e3, 8e3, 9e3, 10e3, 12e3, 15e3, 20e3, 25e3, 30e3)  # N
ANGLES = (20.0, 35.0, 45.0)  # deg, besides the case's 30
G = 9.81
SEED = "dem 30deg"  # the series limit() reads first (the seed's scene under its own bulk)


def uniform_load(model, case) -> np.ndarray:
    """(N, 3) nodal forces: the seed's load cross-section's weight, evenly over the belt."""
    m = case["bulk"]
    developed_width = model.area / (case["belt"]["pitch"] * case["belt"]["spans"])
    return model.area_load((0.0, 0.0, -m["cross_section"] * m["bulk_density"] * G / developed_width))


def dem_load(mesh):
    """The finished run's nodal forces, or None when there is none for this mesh."""
    path = CASE / "results" / "nodal_forces.csv"
    if not path.is_file():
        return None
    rows = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    # the CSV holds 9 significant digits: compare to that
    if rows.shape != (len(mesh.nodes), 6) or np.abs(rows[:, :3] - mesh.nodes).max() > 1e-8 * np.ptp(mesh.nodes):
        return None
    return rows[:, 3:6]


def sweep(case, label, load, tensions=TENSIONS) -> list[dict]:
    from coupler.scenes.conveyor import membrane as membrane_check
    from coupler.scenes.conveyor import model as conveyor_model
    from coupler.scenes.conveyor.report import mid_sag

    bm, model = conveyor_model.build_model(case)
    F = load(model, bm.mesh)
    if F is None:
        return []
    rows = []
    for T in tensions:
        model.update_tension(T)
        b = {**case["belt"], "tension": T}
        sol = model.solve(F, self_weight=True)
        st = membrane_check.assess(model.membrane_forces(sol), b)
        row = {"series": label, "troughing_angle_deg": b["troughing_angle_deg"], "tension_N": T,
               "prestress_N_per_m": st["prestress_N_per_m"], "sag_mid_m": mid_sag(bm.mesh, sol.u, b["pitch"]),
               "verdict": st["verdict"]}
        for key in ("along_belt", "across_belt", "min_principal"):
            s = st[key]
            row.update({f"{key}_N_per_m": s["N_per_m"], f"{key}_x_m": s["x_m"], f"{key}_y_m": s["y_m"],
                        f"{key}_region": s["region"], f"{key}_station_distance_m": s["station_distance_m"]})
        rows.append(row)
        print(f"  {label} T = {T:7.0f} N: along {row['along_belt_N_per_m']:9.0f} N/m ({row['along_belt_region']}, "
              f"x = {row['along_belt_x_m']:.3f}), across {row['across_belt_N_per_m']:7.0f}, sag "
              f"{1e3 * row['sag_mid_m']:.2f} mm: {st['verdict']}", flush=True)
    return rows


def measure(work: Path) -> list[dict]:
    from coupler.case.case import load_case

    case = load_case(CASE)
    rows = sweep(case, SEED, lambda model, mesh: dem_load(mesh))
    rows += sweep(case, "uniform 30deg", lambda model, mesh: uniform_load(model, case))
    fine = case.replace(belt={"idler_layer": case["belt"]["idler_layer"] / 2})  # the layer's elements are layer / 4 long: half as long, layer half as deep
    rows += sweep(fine, "uniform 30deg, station mesh x 2", lambda model, mesh: uniform_load(model, fine),
                  tuple(t for t in TENSIONS if 5e3 <= t <= 12e3))
    for lam in ANGLES:
        c = case.replace(belt={"troughing_angle_deg": lam})
        rows += sweep(c, f"uniform {lam:g}deg", lambda model, mesh, c=c: uniform_load(model, c))
    return rows


def _series(rows):
    out = {}
    for r in rows:
        out.setdefault(r["series"], []).append(r)
    return {k: sorted(v, key=lambda r: r["tension_N"]) for k, v in out.items()}


def crossing(rs, level=lambda r: 0.0) -> float | None:
    """Tension [N] where the smallest force along the belt crosses ``level(row)`` going up in
    tension (linear between the bracketing rows); None if it never does in the sweep."""
    d = [r["along_belt_N_per_m"] - level(r) for r in rs]
    for (r0, d0), (r1, d1) in zip(zip(rs, d), zip(rs[1:], d[1:])):
        if d0 < 0.0 <= d1:
            return r0["tension_N"] + (r1["tension_N"] - r0["tension_N"]) * (-d0) / (d1 - d0)
    return None


def limit(rows) -> dict:
    from coupler.scenes.conveyor import membrane as mc

    series = _series(rows)
    seed = SEED if SEED in series else "uniform 30deg"
    out = {"series": seed}
    warn = crossing(series[seed], lambda r: -mc.FLOOR_FRACTION * r["prestress_N_per_m"])
    err = crossing(series[seed], lambda r: -mc.ERROR_FRACTION * r["prestress_N_per_m"])
    out["compression_below_tension_N"] = round(crossing(series[seed]) or math.nan, 0)
    out["warning_below_tension_N"] = round(warn or math.nan, 0)
    out["stability_error_below_tension_N"] = round(err or math.nan, 0)
    below = [r for r in series[seed] if r["along_belt_N_per_m"] < 0]
    if below:
        out["where_at_onset"] = f"{below[-1]['along_belt_region']}, {below[-1]['along_belt_station_distance_m']:.3f} m " \
                                f"from a station"
    for k, rs in series.items():
        if k != seed:
            out[f"compression_below_tension_N ({k})"] = round(crossing(rs) or math.nan, 0)
    out["rule"] = (f"coupler/scenes/conveyor/membrane.py: warning when the smallest principal membrane force along the belt is "
                   f"below -{mc.FLOOR_FRACTION:g} x N0 (N0 = tension / width), StabilityError below "
                   f"-{mc.ERROR_FRACTION:g} x N0; across-belt compression (the wing rolls' inward push at the "
                   "stations) is recorded, not judged")
    return out


def plot(png: Path, rows) -> None:
    from coupler.scenes.conveyor import membrane as mc

    plt = pyplot()
    series = _series(rows)
    fig, ax = plt.subplots(figsize=(8.5, 5.2))
    styles = {SEED: ("k", "o", 2.0), "uniform 30deg": ("C0", "s", 1.5), "uniform 30deg, station mesh x 2": ("C0", "x", 1.0)}
    for i, (k, rs) in enumerate(series.items()):
        col, mk, lw = styles.get(k, (f"C{i + 1}", ".", 1.0))
        T = np.array([r["tension_N"] for r in rs]) / 1e3
        ax.plot(T, [r["along_belt_N_per_m"] / 1e3 for r in rs], color=col, marker=mk, lw=lw, ms=4,
                label=f"{k}: along the belt")
        t0 = crossing(rs)
        if t0:
            ax.plot([t0 / 1e3], [0.0], marker="v", color=col, ms=9, zorder=5)
            if k in (SEED, "uniform 30deg"):
                ax.annotate(f"{t0 / 1e3:.1f} kN ({k})", (t0 / 1e3, 0.0), textcoords="offset points",
                            xytext=(10, 10 if k == SEED else -18), color=col, fontsize=9)
    seed = series.get(SEED) or series["uniform 30deg"]
    T = np.array([r["tension_N"] for r in seed]) / 1e3
    ax.plot(T, [r["across_belt_N_per_m"] / 1e3 for r in seed], color="0.5", ls=":", marker=".",
            label=f"{seed[0]['series']}: across the belt (at the stations)")
    ax.plot(T, [-mc.ERROR_FRACTION * r["prestress_N_per_m"] / 1e3 for r in seed], color="r", ls="--", lw=1,
            label=f"-{mc.ERROR_FRACTION:g} x N0 (N0 = T / B): StabilityError below")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xscale("log")
    ax.set_xlim(0.15, 35)
    ax.set_xticks([0.2, 0.5, 1, 2, 5, 10, 20, 30])
    ax.set_xticklabels(["0.2", "0.5", "1", "2", "5", "10", "20", "30"])
    lo = min(r["along_belt_N_per_m"] for r in rows) / 1e3
    ax.set_ylim(max(lo * 1.05, -40.0), None)
    ax.set_xlabel("pre-tension T [kN] (seed: 10 kN)")
    ax.set_ylabel("smallest principal membrane force [kN/m]")
    ax.set_title(TITLE, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(png, dpi=130)
    plt.close(fig)
