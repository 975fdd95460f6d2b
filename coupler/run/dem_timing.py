"""The DEM's cost as the engine itself measured it: summary["dem"]["timing"].

The engine reports a time breakdown per run (:class:`adapters.interfaces.DemRunTiming`,
labelled with the verb that ran it); this groups the runs by what the coupler was doing —
settling the bed, starting the belt, topping up the pour, averaging windows, relaxing after shape updates and
staged swaps — and gives each group and the whole run its loop seconds, the shares of the
engine's parts (pair forces, neighbour lists, communication, output, other: fixes such as
the mesh wall, integration, computes) and its throughput in particle-steps per second per
rank. A run continued from a checkpoint holds the runs of this process only.
"""
from __future__ import annotations

PHASES = ("settle", "start-up", "top-ups", "windows", "relax+swaps", "re-mix", "snapshots")
PART_ORDER = ("pair", "neigh", "comm", "output", "modify", "bond", "kspace", "other")


def phase_of(label: str) -> str:
    """The phase of a run from the label of the verb that ran it (scenes and the loop)."""
    if label == "settle":
        return "settle"
    if label in ("belt start", "startup"):  # the rigid start-up's run; the coupled start-up's chunks
        return "start-up"
    if label in ("average", "contacts"):
        return "windows"
    if label == "relax" or label.endswith("swap"):  # "swap", "belt start" excluded above, "quad9 swap"
        return "relax+swaps"
    if label == "top up":  # the pour topped up over the running belt (coupler/scenes/conveyor/load.py): DEM time
        return "top-ups"
    if label == "re-mix":  # a bed from the bed library made another seed's (coupler/scenes/conveyor/beds.py)
        return "re-mix"
    return "snapshots"  # `run 0` of a particle snapshot (check, final, settled) and anything else


def _group(runs) -> dict:
    loop = sum(r.loop_s for r in runs)
    seconds: dict[str, float] = {}
    for r in runs:
        for k, v in r.seconds.items():
            seconds[k] = seconds.get(k, 0.0) + v
    ranks = max((r.ranks for r in runs), default=1)
    work = sum(r.atoms * r.steps for r in runs)
    parts = [k for k in PART_ORDER if k in seconds] + sorted(set(seconds) - set(PART_ORDER))
    return {"runs": len(runs), "steps": sum(r.steps for r in runs), "atoms": max((r.atoms for r in runs), default=0),
            "ranks": ranks, "loop_s": round(loop, 4),
            "share_pct": {k: round(100 * seconds[k] / loop, 3) if loop > 0 else None for k in parts},
            "particle_steps_per_s_per_rank": round(work / (loop * ranks), 1) if loop > 0 else None}


def _iteration_of(step_after: int, ends: list[int]) -> int | None:
    """The coupling iteration whose window a run belongs to: the first whose end (history
    sim_time_s, in steps) is not before the run's end."""
    return next((k + 1 for k, e in enumerate(ends) if step_after <= e), None)


def summarise(runs, timestep: float | None = None, history=None, engine_wall_s: float | None = None) -> dict:
    """summary["dem"]["timing"]: per phase and in total; the windows per coupling iteration
    where ``history`` (with ``sim_time_s``) and ``timestep`` are given; every run."""
    runs = list(runs)
    ends = ([int(round(h["sim_time_s"] / timestep)) for h in history if h.get("sim_time_s") is not None]
            if history and timestep else [])
    by_phase: dict[str, list] = {}
    rows = []
    for r in runs:
        ph = phase_of(r.label)
        by_phase.setdefault(ph, []).append(r)
        row = {"label": r.label, "phase": ph, "steps": r.steps, "atoms": r.atoms, "loop_s": round(r.loop_s, 4),
               "seconds": {k: round(v, 4) for k, v in r.seconds.items()}}
        if ph == "windows" and ends:
            row["iteration"] = _iteration_of(r.step_after, ends)
        rows.append(row)
    out = {"phases": {ph: _group(by_phase[ph]) for ph in PHASES if ph in by_phase},
           "total": _group(runs), "runs": rows}
    if ends:
        per_it: dict[int, float] = {}
        for row in rows:
            if row.get("iteration"):
                per_it[row["iteration"]] = per_it.get(row["iteration"], 0.0) + row["loop_s"]
        out["windows_loop_s_per_iteration"] = [{"iteration": k, "loop_s": round(v, 4)}
                                               for k, v in sorted(per_it.items())]
    if engine_wall_s is not None:
        # Beyond the loops: each run's set-up (neighbour lists, the wall's first contacts),
        # mesh imports of the swaps, restarts and snapshots written, and the pipe's waits.
        out["total"]["engine_wall_s"] = round(engine_wall_s, 3)
        out["total"]["outside_loops_s"] = round(engine_wall_s - out["total"]["loop_s"], 3)
    return out


def line(timing: dict) -> str | None:
    """One progress line: 'DEM: 52 s loop, pair 45 %, other 38 %, 1.3e6 particle-steps/s/rank'."""
    t = timing.get("total") if timing else None
    if not t or not t["runs"] or not t["loop_s"]:
        return None
    sh = t["share_pct"]
    parts = ", ".join(f"{k} {sh[k]:.0f} %" for k in ("pair", "neigh", "other") if sh.get(k) is not None)
    more = f" (+{t['outside_loops_s']:.0f} s outside the loops)" if t.get("outside_loops_s") is not None else ""
    return (f"DEM: {t['loop_s']:.0f} s loop{more}, {parts}, "
            f"{_sci(t['particle_steps_per_s_per_rank'])} particle-steps/s/rank over {t['runs']} runs")


def _sci(x: float) -> str:
    """1.3e6, not 1.3e+06."""
    m, e = f"{x:.1e}".split("e")
    return f"{m}e{int(e)}"


def record(dem, summary: dict, progress=None) -> None:
    """summary["dem"]["timing"] from the engine's runs (nothing for an engine reporting none),
    and its line in the progress output."""
    runs = getattr(dem, "timing", None)
    if not runs:
        return
    timing = summarise(runs, getattr(getattr(dem, "scene", None), "timestep", None), summary.get("history"),
                       getattr(dem, "wall_time", None))
    summary.setdefault("dem", {})["timing"] = timing
    said = line(timing)
    if progress is not None and said:
        progress.say(said)
