"""Time-step map: dt / Rayleigh time from 0.05 to 1.0 on the seed's bed (dem_bed).

Each run pours the bed, samples every wall contact during the pour (the impacts), lets it
settle in 0.1 s windows that record the bed's kinetic energy, then samples the settled bed:
  ke_T           mean translational kinetic energy of the window ending at T s [J]
  ke_floor       the quietest window of the last 0.5 s, per particle, in units of m g r: a bed
                 at rest has quiet windows between its rare rearrangements; an integration that
                 feeds energy into the contacts keeps every window loud
  ke_growth      mean energy of the last 0.5 s / mean of the 0.5 s before (informative: single
                 rearrangements of a resting bed make it jump both ways)
  pour_overlap   largest wall overlap during the pour / r (impacts: under-resolved contacts
                 overshoot); pour_overlap_change: against the best-resolved run of the seed
  max_overlap, mean_overlap   wall overlaps of the settled bed / r
  lost           particles inserted minus particles in the domain
  load_error     |mean wall load of the last 0.2 s / weight of the particles in the domain - 1|
The edge is the first ratio showing a symptom (thresholds in SYMPTOMS: the energy floor as the
median of the seeds, the others in any seed); the tool's limit is MARGIN times it.
"""
from __future__ import annotations

import numpy as np

from adapters.engine_error import EngineError

from . import dem_bed

NAME = "timestep"
TITLE = "DEM time step: where the seed's bed stops being stable"
RATIOS = (0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.5, 0.7, 1.0)
SEEDS = (15485863, 32452867, 49979693, 67867979, 86028157)  # primes > 10000 (LIGGGHTS)
POUR = 0.3  # s: every particle has landed (a fall of 0.16 m takes 0.18 s)
WINDOWS = np.round(np.arange(0.4, 1.51, 0.1), 2)  # s: ends of the 0.1 s settle windows
LAST = 5  # windows in "the last 0.5 s"
MARGIN = 0.5  # the tool's limit = MARGIN x the first ratio with a symptom

# What counts as a symptom:
SYMPTOMS = {
    "lost": 0,  # a closed box loses no particle
    # the bed never comes to rest: the seeds' median of the quietest window holds more than
    # 1e-5 m g r per particle (particles jitter at ~sqrt(2e-5 g r) = 2 mm/s), ten times the
    # median of the resolved runs (dt <= 0.3 t_R: 1e-7..1e-6). The median, as one seed of a
    # resolved run may still be rearranging at 1.5 s (one of the 35 runs at <= 0.35 reached 3.7e-5)
    "ke_floor": 1e-5,
    # the averaged load of a settled bed on frictionless side walls must be its weight: 1 %
    # is the coupling's default load tolerance (coupling.tolerance_load)
    "load_error": 0.01,
    # the impacts' peak overlap more than 10 % off the resolved run's (run-to-run scatter of
    # this extreme value among the resolved ratios <= 0.2 is about 5 %): contacts under-resolved
    "pour_overlap_change": 0.10,
}


def _run(work, ratio: float, seed: int) -> dict:
    sc = dem_bed.scene(dt_over_rayleigh=ratio, seed=seed)
    r = sc.material.radius
    row = {"dt_over_rayleigh": ratio, "seed": seed, "dt_s": sc.timestep}
    dem, _ = dem_bed.open_bed(work / f"dt{ratio:g}_s{seed}", sc)
    try:
        pour = dem.average_contacts(POUR, 5e-4, "pour")
        row["pour_overlap"] = float(pour.overlap.max(initial=0.0) / r)
        loads = []
        for t in WINDOWS:
            ff = dem.average_forces(0.1, 0.01, f"settle to {t:g} s")
            row[f"ke_{t:g}"] = float(ff.kinetic_energy[:, 1].mean())
            loads.append(-ff.totals[:, 2])
        c = dem.average_contacts(0.1, 0.01, "settled")
        row["max_overlap"] = float(c.overlap.max(initial=0.0) / r)
        row["mean_overlap"] = float(c.overlap.mean() / r) if len(c.overlap) else 0.0
        row["inserted"], row["atoms"] = dem.inserted, dem.atoms
        row["lost"] = dem.inserted - dem.atoms
        w = dem_bed.bed_weight(dem.atoms)
        row["load_error"] = float(abs(np.concatenate(loads[-2:]).mean() / w - 1.0)) if dem.atoms else 1.0
        ke = np.array([row[f"ke_{t:g}"] for t in WINDOWS])
        m_g_r = dem_bed.bed_weight(1) * r
        row["ke_floor"] = float(ke[-LAST:].min() / (max(dem.atoms, 1) * m_g_r))
        row["ke_growth"] = float(ke[-LAST:].mean() / ke[-2 * LAST:-LAST].mean())
        row["failed"] = ""
    except EngineError as exc:  # an exploding bed may leave nothing to sample
        row["failed"] = str(exc)[:200]
    finally:
        dem.close()
    dem_bed.report(f"dt = {ratio:g} t_R, seed {seed}", row, ("dt_over_rayleigh", "dt_s"))
    return row


def measure(work):
    rows = [_run(work, ratio, seed) for seed in SEEDS for ratio in RATIOS]
    for row in rows:  # symptoms against the best-resolved run of the same seed
        ref = next(q for q in rows if q["seed"] == row["seed"] and q["dt_over_rayleigh"] == RATIOS[0])
        row["pour_overlap_change"] = (abs(row["pour_overlap"] / ref["pour_overlap"] - 1.0)
                                      if row.get("pour_overlap") is not None else None)
    return rows


MEDIAN_OF_SEEDS = ("ke_floor",)  # the other symptoms count in any seed


def symptoms(rows: list[dict], ratio: float) -> list[str]:
    """The symptoms the runs at `ratio` show (names of SYMPTOMS, or 'failed')."""
    sel = [r for r in rows if r["dt_over_rayleigh"] == ratio]
    out = ["failed"] if any(r.get("failed") for r in sel) else []
    for key, lim in SYMPTOMS.items():
        v = [r[key] for r in sel if r.get(key) is not None]
        if v and (np.median(v) if key in MEDIAN_OF_SEEDS else max(v)) > lim:
            out.append(key)
    return out


def limit(rows):
    ratios = sorted({r["dt_over_rayleigh"] for r in rows})
    bad = [x for x in ratios if symptoms(rows, x)]
    first = bad[0] if bad else ratios[-1]
    good = [x for x in ratios if x < first]
    return {"first_symptom_dt_over_rayleigh": first, "symptoms_there": symptoms(rows, first),
            "last_clean_dt_over_rayleigh": good[-1] if good else None,
            "safety_margin": MARGIN, "rayleigh_limit": round(MARGIN * first, 4)}


def plot(png, rows):
    from case_runs import pyplot

    plt = pyplot()
    ratios = sorted({r["dt_over_rayleigh"] for r in rows})
    edge = limit(rows)
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    ax = axes[0]
    cmap = plt.get_cmap("viridis")
    for i, x in enumerate(ratios):
        sel = [r for r in rows if r["dt_over_rayleigh"] == x and not r.get("failed")]
        if not sel:
            continue
        ke = np.array([[r[f"ke_{t:g}"] for t in WINDOWS] for r in sel])
        ax.semilogy(WINDOWS - 0.05, np.median(ke, axis=0), "o-", color=cmap(i / max(len(ratios) - 1, 1)),
                    label=f"{x:g}", ms=3)
    ax.set_xlabel("time after the pour started [s]")
    ax.set_ylabel("kinetic energy of the bed [J] (median of the seeds)")
    ax.set_title("settling: energy per 0.1 s window")
    ax.legend(title="dt / t_R", fontsize=7, ncol=2)

    def by_ratio(key):
        """(mean, min, max, median) over the seeds; a bed that was lost has no settled values."""
        settled = key in ("max_overlap", "mean_overlap", "load_error")
        out = []
        for x in ratios:
            v = [r[key] for r in rows if r["dt_over_rayleigh"] == x and r.get(key) is not None and not r.get("failed")
                 and not (settled and r["lost"])]
            out.append((np.mean(v), np.min(v), np.max(v), np.median(v)) if v else (np.nan,) * 4)
        return np.array(out)

    ax = axes[1]
    for key, label in (("pour_overlap", "peak during the pour"), ("max_overlap", "settled, max"),
                       ("mean_overlap", "settled, mean")):
        v = by_ratio(key)
        ax.errorbar(ratios, v[:, 0], yerr=[v[:, 0] - v[:, 1], v[:, 2] - v[:, 0]], marker="o", ms=4,
                    capsize=3, label=label)
    ax.set_xlabel("dt / Rayleigh time")
    ax.set_ylabel("wall overlap / particle radius")
    ax.set_yscale("log")
    ax.set_title("wall overlaps (mean, min-max over the seeds)")
    ax.legend(fontsize=8)

    ax = axes[2]
    for key, label in (("ke_floor", "energy floor"), ("load_error", "load error"),
                       ("pour_overlap_change", "pour overlap change")):
        v = by_ratio(key)
        worst = v[:, 3] if key in MEDIAN_OF_SEEDS else v[:, 2]
        how = "median" if key in MEDIAN_OF_SEEDS else "worst"
        ax.semilogy(ratios, np.maximum(worst / SYMPTOMS[key], 1e-3), "o-", ms=4, label=f"{label} / {SYMPTOMS[key]:g} ({how} seed)")
    ax.axhline(1.0, color="k", lw=0.8)
    lost = by_ratio("lost")
    ax2 = ax.twinx()
    ax2.bar(ratios, lost[:, 2], width=0.03, color="0.6", alpha=0.5, label="particles lost")
    ax2.set_ylabel("particles lost (of ~220), worst seed")
    ax.axvline(edge["first_symptom_dt_over_rayleigh"], color="r", ls="--", lw=1)
    ax.axvline(edge["rayleigh_limit"], color="g", ls="-", lw=1.5)
    ax.set_ylim(1e-3, 1e4)
    ax.text(edge["rayleigh_limit"], 3e3, f" limit {edge['rayleigh_limit']:g}", color="g", va="top", fontsize=8)
    ax.set_xlabel("dt / Rayleigh time")
    ax.set_ylabel("symptom / its threshold (> 1: failed)")
    ax.set_title("symptoms (red: first, green: the tool's limit)")
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, fontsize=7, loc="lower right")
    fig.suptitle(TITLE + f" (r = 16 mm, E = 10 MPa, {len(rows) // len(ratios)} seeds per step)")
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)
