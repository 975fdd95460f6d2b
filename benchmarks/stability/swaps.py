"""Mesh-swap map: the wall jump of one swap against what it does to the seed's bed (dem_bed).

A settled bed's plate is lifted by `jump` x r in ONE swap (LIGGGHTS re-imports the wall: the
bed's bottom contacts get the jump as extra overlap at once); for comparison a few lifts are
staged as the coupling loop does, and a few are drops (the plate moves away). Recorded:
  v_max          fastest particle in snapshots 1, 2, 4, 8, 16, 32 ms after the swap [m/s]
  peak_load      largest total wall force after the swap / bed weight
  airborne       time the wall carries less than half the bed's weight (the bed is in the air) [s]
  lost           particles behind the wall or out of the box after the record
  relax_time     time after the swap until the wall's total force, as a moving mean over SMOOTH
                 (the coupler averages loads over windows, never single samples), stays inside
                 the band weight +- max(2 sigma of the same mean before the swap, BAND x weight)
                 for the rest of the record [s]; None: not inside at the record's end
  relax_strict   the same with a band of max(2 sigma, 0.1 %)
The pre-swap sigma of a settled bed is ~5e-5 of its weight: a band of that width only ends
when the bed is fully at rest again, so BAND (the coupling's default load tolerance) sets it.
Times are also given in units of sqrt(r/g), the time scale of a bed falling back under gravity
after it was launched (the mechanism seen: the bed takes off, flies and lands).
"""
from __future__ import annotations

import math

import numpy as np

from meshes.facets import facets_from_mesh

from . import dem_bed

NAME = "swaps"
TITLE = "One mesh swap: wall jump against the bed's launch and relaxation"
JUMPS = (0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5, 1.0)  # particle radii
SEEDS = (15485863, 32452867)
STIFF = (5.0e7, (0.02, 0.1, 0.2))  # the full cases' modulus, a few jumps: does the time scale hold?
DT = 0.1  # x Rayleigh time: inside the time-step map's clean range
SETTLE, PRE, POST = 1.0, 0.1, 1.0  # s
SMOOTH = 0.01  # s: moving mean of the load (~7 Rayleigh times of the seed's bulk)
BAND = 0.01  # relative: coupling.tolerance_load's default
STRICT = 0.001
SNAPSHOTS = (0.001, 0.002, 0.004, 0.008, 0.016, 0.032)  # s after the swap
MARGIN = 0.5  # max_jump allowed = MARGIN x the smallest jump that loses particles
OTHER_KINDS = (0.2, 0.5)  # r: the same lift staged, and a drop of the plate (seed's bulk, one seed)
STAGE, STAGE_RELAX = 0.1, 0.025  # r per swap, s after it: the loop's default max_jump, relax_time / 4


def _smoothed(f: np.ndarray, every_s: float) -> np.ndarray:
    k = max(1, int(round(SMOOTH / every_s)))
    return np.convolve(f, np.ones(k) / k, mode="valid"), k


def _relax(t, f_post, f_pre, weight, every_s, floor):
    """Time of the last smoothed post-swap load outside the band (None: outside at the end)."""
    s_pre, _ = _smoothed(f_pre, every_s)
    s_post, k = _smoothed(f_post, every_s)
    band = max(2.0 * s_pre.std(), floor * weight)
    t_s = t[k - 1:]  # a moving mean is known at the end of its window
    out = np.abs(s_post - weight) > band
    if out[-1]:
        return None, band / weight
    return (float(t_s[np.nonzero(out)[0][-1]]) if out.any() else 0.0), band / weight


def _run(work, jump: float, seed: int, youngs: float, kind: str = "lift") -> dict:
    """kind: 'lift' (one swap up into the bed), 'drop' (one swap down, away from it) or
    'staged' (the lift in swaps of STAGE r, STAGE_RELAX s apart, as the coupling loop does)."""
    mat = dem_bed.softened(youngs)
    sc = dem_bed.scene(mat, dt_over_rayleigh=DT, seed=seed)
    r, dt = mat.radius, sc.timestep
    every = 4  # steps between load samples (0.56 ms for the seed's bulk)
    dem, mesh = dem_bed.open_bed(work / f"{kind}_E{youngs:g}_j{jump:g}_s{seed}", sc)
    try:
        dem.advance(SETTLE, "settle")
        f_pre = -dem.average_forces(PRE, every * dt, "before the swap").totals[:, 2]
        u = np.zeros_like(mesh.nodes)
        n = max(1, math.ceil(jump / STAGE - 1e-9)) if kind == "staged" else 1
        for k in range(1, n + 1):  # the plate moves up into the bed (down for 'drop')
            u[:, 2] = (-1.0 if kind == "drop" else 1.0) * jump * r * k / n
            dem.set_wall(facets_from_mesh(mesh.displaced(u)), relax=STAGE_RELAX if k < n else 0.0, label="the swap")
        t_swap = dem.step * dt
        loads, v_max = [], 0.0
        done = 0.0
        for t_snap in SNAPSHOTS:
            loads.append(-dem.average_forces(t_snap - done, every * dt, "after the swap").totals[:, 2])
            done = t_snap
            v_max = max(v_max, float(np.linalg.norm(dem.particles().velocity, axis=1).max(initial=0.0)))
        loads.append(-dem.average_forces(POST - done, every * dt, "after the swap").totals[:, 2])
        t_end = dem.step * dt - t_swap
        f = np.concatenate(loads)
        t = t_end * np.arange(1, len(f) + 1) / len(f)  # samples every `every` steps from the swap on
        weight = dem_bed.bed_weight(dem.atoms, mat)
        relax, band = _relax(t, f, f_pre, weight, every * dt, BAND)
        strict, _ = _relax(t, f, f_pre, weight, every * dt, STRICT)
        g_time = math.sqrt(r / 9.81)
        row = {"kind": kind, "youngs_modulus": youngs, "jump_r": jump, "seed": seed, "rayleigh_time_s": dt / DT,
               "v_max": v_max, "peak_load": float(f.max() / weight),
               "airborne_s": float((f < 0.5 * weight).sum() * t_end / len(f)),
               "lost": dem.inserted - dem.atoms, "inserted": dem.inserted,
               "pre_sigma": float(f_pre.std() / dem_bed.bed_weight(dem.inserted, mat)), "band": band,
               "relax_time_s": relax, "relax_strict_s": strict, "record_s": t_end,
               "relax_over_sqrt_r_g": None if relax is None else relax / g_time,
               "relax_over_rayleigh": None if relax is None else relax / (dt / DT)}
    finally:
        dem.close()
    dem_bed.report(f"{kind}, E = {youngs:g} Pa, jump {jump:g} r, seed {seed}", row, ("youngs_modulus", "jump_r"))
    return row


def measure(work):
    rows = [_run(work, j, s, dem_bed.SEED_BULK.youngs_modulus) for s in SEEDS for j in JUMPS]
    rows += [_run(work, j, SEEDS[0], STIFF[0]) for j in STIFF[1]]
    rows += [_run(work, j, SEEDS[0], dem_bed.SEED_BULK.youngs_modulus, kind) for kind in ("drop", "staged")
             for j in OTHER_KINDS]
    return rows


def _seed_bulk(rows, kind="lift"):
    return [r for r in rows if r["youngs_modulus"] == dem_bed.SEED_BULK.youngs_modulus and r["kind"] == kind]


def relax_table(rows, key="relax_time_s") -> list[list]:
    """[[jump / r, longest `key` over the seeds], ...] of the seed's bulk, made non-decreasing in
    the jump (a larger kick never relaxes sooner); None from the first jump where a seed was
    still outside the band at the end of the record."""
    out, top, open_end = [], 0.0, False
    for j in sorted({r["jump_r"] for r in _seed_bulk(rows)}):
        v = [r[key] for r in _seed_bulk(rows) if r["jump_r"] == j]
        open_end = open_end or any(x is None for x in v)
        top = top if open_end else max(top, max(v))
        out.append([j, None if open_end else round(top, 4)])
    return out


def equivalent_jump(jump: float, youngs: float, density: float) -> float:
    """The jump of the seed's bulk that stores the same elastic energy per particle mass: a
    Hertzian overlap d stores ~ E sqrt(r) d^(5/2), so the launch speed goes as
    sqrt(E / rho) (jump)^(5/4), independent of r, and equal speeds need
    jump_seed = jump ((E / rho) / (E_seed / rho_seed))^(2/5)."""
    m = dem_bed.SEED_BULK
    return jump * ((youngs / density) / (m.youngs_modulus / m.density)) ** 0.4


def limit(rows):
    jumps = sorted({r["jump_r"] for r in _seed_bulk(rows)})
    losing = [j for j in jumps if any(r["lost"] > 0 for r in _seed_bulk(rows) if r["jump_r"] == j)]
    first = losing[0] if losing else jumps[-1]
    return {"first_jump_losing_particles_r": first, "last_jump_without_loss_r": max(j for j in jumps if j < first),
            "safety_margin": MARGIN, "max_jump": round(MARGIN * first, 4), "band": BAND, "smooth_s": SMOOTH,
            "record_s": POST, "seed_bulk": {"radius_m": dem_bed.SEED_BULK.radius,
                                            "youngs_modulus_Pa": dem_bed.SEED_BULK.youngs_modulus,
                                            "density_kg_m3": dem_bed.SEED_BULK.density},
            "relax_s": relax_table(rows), "relax_over_sqrt_r_g": [
                [j, None if t is None else round(t / math.sqrt(dem_bed.SEED_BULK.radius / 9.81), 3)]
                for j, t in relax_table(rows)]}


def plot(png, rows):
    from case_runs import pyplot

    plt = pyplot()
    edge = limit(rows)
    seed = _seed_bulk(rows)
    stiff = [r for r in rows if r["youngs_modulus"] != dem_bed.SEED_BULK.youngs_modulus]
    jumps = sorted({r["jump_r"] for r in seed})

    def stat(sel, key):
        v = [[r[key] for r in sel if r["jump_r"] == j and r[key] is not None] for j in jumps]
        return np.array([(np.mean(x), min(x), max(x)) if x else (np.nan,) * 3 for x in v])

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    ax = axes[0]
    v = stat(seed, "v_max")
    ax.errorbar(jumps, v[:, 0], yerr=[v[:, 0] - v[:, 1], v[:, 2] - v[:, 0]], marker="o", capsize=3,
                label="E = 10 MPa (2 seeds)")
    ax.loglog([r["jump_r"] for r in stiff], [r["v_max"] for r in stiff], "s", label="E = 50 MPa")
    ax.loglog([equivalent_jump(r["jump_r"], r["youngs_modulus"], dem_bed.SEED_BULK.density) for r in stiff],
              [r["v_max"] for r in stiff], "s", mfc="none", color="C1", label="E = 50 MPa at its equivalent jump")
    ax.set_xlabel("wall jump of one swap / particle radius")
    ax.set_ylabel("fastest particle after the swap [m/s]")
    ax.set_title("launch speed")
    ax.legend(fontsize=8)
    ax2 = ax.twinx()
    lost = stat(seed, "lost")
    ax2.bar(jumps, lost[:, 2], width=np.array(jumps) * 0.25, color="0.6", alpha=0.5)
    ax2.set_ylabel("particles lost (of ~220), worst seed (bars)")

    ax = axes[1]
    for key, label in (("relax_time_s", f"relax: +-{100 * BAND:g} % band"),
                       ("relax_strict_s", f"relax: +-{100 * STRICT:g} % band"), ("airborne_s", "bed airborne")):
        v = stat(seed, key)
        ax.errorbar(jumps, v[:, 0], yerr=[v[:, 0] - v[:, 1], v[:, 2] - v[:, 0]], marker="o", capsize=3,
                    label=label + " (E = 10 MPa)")
    ax.plot([r["jump_r"] for r in stiff], [r["relax_time_s"] for r in stiff], "s", label="relax, E = 50 MPa")
    for kind, mark in (("staged", "^"), ("drop", "v")):
        sel = _seed_bulk(rows, kind)
        ax.plot([r["jump_r"] for r in sel], [r["relax_time_s"] or POST for r in sel], mark, ms=8, mfc="none",
                label=f"relax, {kind}" + (f" ({STAGE:g} r per swap, {1e3 * STAGE_RELAX:g} ms apart)"
                                          if kind == "staged" else " (plate lowered)"))
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_ylim(1e-3, 2.0)
    ax.axhline(POST, color="k", lw=0.8, ls=":")
    ax.text(jumps[0], POST, "end of record", fontsize=7, va="bottom")
    ax.set_xlabel("wall jump of one swap / particle radius")
    ax.set_ylabel("time after the swap [s]")
    ax.set_title(f"relaxation (load's {1e3 * SMOOTH:g} ms mean back in the band)")
    ax.legend(fontsize=7)

    ax = axes[2]
    for sel, mark, label in ((seed, "o-", "E = 10 MPa"), (stiff, "s", "E = 50 MPa")):
        js = sorted({r["jump_r"] for r in sel})
        pk = [max(r["peak_load"] for r in sel if r["jump_r"] == j) for j in js]
        ax.loglog(js, pk, mark, label=label)
    ax.axvline(edge["first_jump_losing_particles_r"], color="r", ls="--", lw=1, label="first jump losing particles")
    ax.axvline(edge["max_jump"], color="g", lw=1.5, label=f"max_jump allowed: {edge['max_jump']:g} r")
    ax.set_xlabel("wall jump of one swap / particle radius")
    ax.set_ylabel("peak wall force after the swap / bed weight")
    ax.set_title("the kick")
    ax.legend(fontsize=7)
    fig.suptitle(TITLE + " (r = 16 mm, settled bed of ~220 particles, plate lifted in one swap)")
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)
