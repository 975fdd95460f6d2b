"""Stability map "overload": how much load before material spills over the belt's edges?

The conveyor scene refuses a bulk.cross_section above the DIN 22101 capacity of its trough
with a 30 deg surcharge (coupler/scenes/conveyor/schema.py). Swept: the load cross-section of the
reduced seed conveyor (cases/three_idlers_quick, one-way) as a fraction of that capacity,
up to 1.0 through the CLI as a user would; above it the pre-run refusal is bypassed here
only, by running a case validated at the capacity whose cross-section is raised after
validation. Per load: the particles that left the belt during the start-up (the skirts
drop, the bed slumps: inserted - on the belt when the loop starts), the particles beyond the
belt's edges and those that left the domain in the loop's window (coupler/coupling/lost.py),
and the load the idlers carry against the load asked for. Measured with the run's guards
opened (dem.lost_fraction_limit and dem.spill_fraction_limit at their maximum), so every
load is measured instead of stopped.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from case_runs import ROOT, pyplot, run_variant, set_keys

NAME = "overload"
TITLE = "Overload: material spilled over the belt's edges against the load / DIN capacity"

CASE = ROOT / "cases" / "three_idlers_quick"
RATIOS = (0.6, 0.8, 0.9, 1.0, 1.1, 1.25, 1.5)  # bulk.cross_section / DIN 22101 capacity (30 deg surcharge)
SPILL_ONSET = 0.001  # fraction of the inserted particles off the belt that counts as spilling (6 of ~6000)
# dem.spill_fraction_limit's default (coupler/case/sections.py): a spill of 1 % takes 1 % off the carried load,
# the size of the loads' scatter from one bed to the next (stiffness map: 0.6-1.1 %)
GUARD_DEFAULT = 0.01


def capacity(case: dict) -> float:
    from coupler.baselines import analytic

    b = case["belt"]
    return analytic.din_cross_section(b["width"], b["centre_roll"], b["troughing_angle_deg"], 30.0).A


def _text(cross_section: float) -> str:
    text = set_keys((CASE / "case.toml").read_text(), {"cross_section": f"{cross_section:.6g}",
                                                       "mode": '"one-way"'})
    # guards opened: the map measures what they would stop
    text = text.replace("\n[dem]\n", "\n[dem]\nlost_fraction_limit = 0.5\nspill_fraction_limit = 1.0\n", 1)
    return text + "\n[output]\nvtk = false\nplots = false\n"


def run_past_capacity(folder: Path, cross_section: float, cap: float):
    """A run the conveyor's check would refuse: the case is validated at the capacity and its
    cross-section raised afterwards (benchmark only; no user-facing way round the check)."""
    import time

    from coupler.run import runner
    from coupler.case.case import load_case
    from coupler.errors import UserError
    from coupler.run.run_folder import RunFolder

    folder.mkdir(parents=True, exist_ok=True)
    (folder / "case.toml").write_text(_text(cap))
    case = load_case(folder).replace(bulk={"cross_section": cross_section})
    out = folder / "results"
    t0 = time.perf_counter()
    try:
        with RunFolder(out):
            runner._run(case, runner.preflight(case), out, quiet=True)
    except UserError as exc:
        print(str(exc)[-2000:])
    wall = time.perf_counter() - t0
    try:
        return json.loads((out / "summary.json").read_text()), wall
    except (OSError, ValueError):
        return None, wall


def row_of(ratio: float, cs: float, summary: dict | None, wall: float) -> dict:
    row = {"load_ratio": ratio, "cross_section_m2": cs, "wall_s": round(wall, 1)}
    if summary is None:
        return {**row, "status": "failed"}
    d, h = summary.get("dem", {}), (summary.get("history") or [{}])[-1]
    inserted, on_belt = d.get("particles_inserted"), d.get("particles_on_belt_at_start")
    row.update(status=summary["status"], particles_requested=d.get("particles_requested"), inserted=inserted,
               on_belt_at_start=on_belt, spilled_at_start=d.get("spilled_while_pouring"),
               outside_width=h.get("outside_width"), left_domain=h.get("left_domain"),
               lost_fraction_loop=h.get("lost_fraction"))
    # what dem.spill_fraction_limit is held to (coupler/coupling/lost.py): gone at the start + falling now
    row["spill_fraction_guard"] = (None if not inserted else
                                   ((inserted - on_belt) + (h.get("outside_width") or 0)) / inserted)
    if inserted:
        # everything that went over the edges: off the belt before the loop, beyond the edges or
        # out of the domain in it (one-way: nothing is behind a wall that never moves)
        off = (inserted - on_belt) + (h.get("outside_width") or 0) + (h.get("left_domain") or 0)
        row["spilled_total"] = off
        row["spilled_fraction"] = off / inserted
    on = (summary.get("metrics") or {}).get("load_cross_section_on_belt_m2")
    row["carried_over_asked"] = None if on is None else on / cs
    row["error"] = (summary.get("error") or "")[:200]
    return row


def measure(work: Path) -> list[dict]:
    from coupler.case.case import load_case

    cap = capacity(load_case(CASE))
    rows = []
    for ratio in RATIOS:
        cs = ratio * cap
        folder = work / f"load{ratio:.2f}"
        if ratio <= 1.0:
            summary, wall = run_variant(folder, _text(cs))
        else:
            summary, wall = run_past_capacity(folder, cs, cap)
        row = row_of(ratio, cs, summary, wall)
        print(json.dumps(row), flush=True)
        rows.append(row)
    return rows


def limit(rows: list[dict]) -> dict:
    """The load ratio where spill begins (the first of more than SPILL_ONSET of the particles
    going over the edges, with every higher load spilling too), and where the pre-run refusal
    (load ratio 1.0) sits against it."""
    ok = sorted((r for r in rows if r.get("spilled_fraction") is not None), key=lambda r: r["load_ratio"])
    onset = None
    for k, r in enumerate(ok):
        if all(x["spilled_fraction"] > SPILL_ONSET for x in ok[k:]):
            onset = r
            break
    below = [r for r in ok if onset is None or r["load_ratio"] < onset["load_ratio"]]
    last_clean = below[-1] if below else None
    guard = {r["load_ratio"]: r["spill_fraction_guard"] for r in ok}
    stopped = [x for x, g in guard.items() if g > GUARD_DEFAULT]
    return {"spill_onset_load_ratio": onset and onset["load_ratio"],
            "spill_fraction_at_onset": onset and onset["spilled_fraction"],
            "last_load_ratio_below_onset": last_clean and last_clean["load_ratio"],
            "spilled_fraction_below_onset": last_clean and last_clean["spilled_fraction"],
            "refusal_load_ratio": 1.0,
            "refusal_at_or_below_onset": onset is None or onset["load_ratio"] >= 1.0,
            "spill_fraction_guard_by_load_ratio": guard,
            "spill_fraction_limit_default": GUARD_DEFAULT,
            "smallest_load_ratio_the_guard_stops": min(stopped) if stopped else None,
            "criterion": f"more than {100 * SPILL_ONSET:g} % of the inserted particles over the belt's edges, "
                         "at this load and every larger one"}


def plot(png: Path, rows: list[dict]) -> None:
    plt = pyplot()
    ok = [r for r in rows if r.get("spilled_fraction") is not None]
    x = np.array([r["load_ratio"] for r in ok])
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10.5, 4.2), dpi=120)
    tiny = 0.5 / max(r["inserted"] for r in ok)  # half a particle: zero on the log axis
    a1.semilogy(x, [max(100 * r["spilled_fraction"], 100 * tiny) for r in ok], "ko-", label="all off the belt")
    a1.semilogy(x, [max(100 * (r["spilled_at_start"] or 0) / r["inserted"], 100 * tiny) for r in ok], "s--",
                color="tab:orange", label="off at the start-up (skirts dropped)")
    a1.semilogy(x, [max(100 * (r["outside_width"] or 0) / r["inserted"], 100 * tiny) for r in ok], "^--",
                color="tab:blue", label="beyond the edges in the window")
    a1.axhline(100 * SPILL_ONSET, color="r", ls="--", lw=1, label=f"onset {100 * SPILL_ONSET:g} %")
    a1.axhline(100 * GUARD_DEFAULT, color="r", ls="-.", lw=1,
               label=f"dem.spill_fraction_limit {100 * GUARD_DEFAULT:g} % (run stops)")
    a1.text(x[0], 100 * tiny * 1.15, "none (drawn at half a particle)", fontsize=7, color="0.3")
    a1.axvline(1.0, color="0.4", ls=":", lw=1)
    a1.text(1.0, 0.012, " refused from here\n (DIN, 30 deg)", fontsize=7, color="0.3")
    a1.set_xlabel("bulk.cross_section / DIN 22101 capacity (30 deg surcharge)")
    a1.set_ylabel("particles (% of inserted)")
    a1.legend(fontsize=7, loc="upper left")
    a1.set_title("spill", fontsize=10)
    a2.plot(x, [r["carried_over_asked"] for r in ok], "ko-")
    a2.axhline(1.0, color="0.6", lw=1)
    a2.axvline(1.0, color="0.4", ls=":", lw=1)
    a2.set_xlabel("bulk.cross_section / DIN 22101 capacity (30 deg surcharge)")
    a2.set_ylabel("load on the idlers / load asked for")
    a2.set_title("load carried", fontsize=10)
    fig.tight_layout()
    fig.savefig(png)
    plt.close(fig)

