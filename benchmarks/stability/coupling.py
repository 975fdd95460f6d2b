"""Map 4, the two-way coupling iteration: over pre-tension and belt speed, on the reduced
seed conveyor (cases/three_idlers_quick), once with constant relaxation of factor 1 (the
FE answer taken whole every time) and once with Aitken (the cases' default, first factor
0.8). Each run is a CLI run of the case with the keys changed; a run the tool stops
(divergence guard, the linear shell's sag range, the membrane-compression check) still
leaves its summary.json.

What a row records: the outcome, the iterations, the residual history (absolute:
residual_displacement x u_scale_m, and its noise), and the fixed-point map's gain J
estimated from the signed sag residual d_k = w_fe - w_wall (max downward displacement of
the FE answer minus that of the wall): with the update u_k+1 = u_k + w_k r_k and a linear
map of gain J, d_k+1 = (1 - w_k (1 - J)) d_k, so J = 1 - (1 - d_k+1 / d_k) / w_k. The
first update takes the FE answer whole (w_1 = 1): J = d_2 / d_1, resolved to about
2 x noise_2 / d_1. Constant relaxation with factor w converges for |1 - w (1 - J)| < 1:
for J < 0 (the map overshoots) only below w = 2 / (1 - J); for 0 < J < 1 (it undershoots)
any w <= 1 converges, slowly as J -> 1; for J >= 1 no under-relaxation converges.

Physics behind the sign (docs/stability/coupling.md): a bed carried at speed v over the sagging
belt presses on it with the extra line load m' v^2 x curvature, which acts like a negative
tension; a string's gain from it alone is J = +m' v^2 / T (m' the bulk's mass per metre:
98 kg/m here, so m' v^2 = 3.5 kN at 6 m/s). At rest the bed's own stiffness gives a
small negative gain.
"""
from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
import time
from pathlib import Path

from case_runs import ROOT, pyplot, set_keys

from coupler.baselines.shell_validity import sag_ratio_limit

NAME = "coupling"
TITLE = "Two-way coupling: outcome and fixed-point gain over pre-tension and belt speed"
CASE = ROOT / "cases" / "three_idlers_quick" / "case.toml"
TENSIONS = (2.0e3, 5.0e3, 10.0e3, 30.0e3)  # N
SPEEDS = (0.0, 2.0, 6.0)  # m/s
SCHEMES = (("constant", 1.0), ("aitken", 0.8))  # (coupling.relaxation, relaxation_factor)
MAX_ITERATIONS = 6
BULK_LINE_MASS = 0.07 * 1400.0  # kg/m: the case's bulk.cross_section x bulk.bulk_density
PITCH = 1.0  # m, the case's belt.pitch
LINEAR_SAG_RATIO = sag_ratio_limit(0.01, "idler")  # the conveyor's linear-range stop (coupler/scenes/conveyor/model.py)
# The low-tension map's stop (coupler/scenes/conveyor/membrane.py, docs/stability/low_tension_limit.json): below it
# the tool ends a run of this case in iteration 1. It landed while this map ran; the rows below
# it that iterated were measured before and keep what the coupling itself did there.
MEMBRANE_STOP_BELOW_N = 5377.0
NOTE_BEFORE_MEMBRANE_STOP = "run before the membrane-compression stop existed; the tool now ends it in iteration 1"
# No pictures, no 3D files: they cost time and say nothing about the iteration.
OUTPUT = "\n[output]\nvtk = false\nplots = false\n"


def case_text(tension: float, speed: float, scheme: str, factor: float, max_iterations: int = MAX_ITERATIONS) -> str:
    text = set_keys(CASE.read_text(), {"tension": f"{tension:.1f}", "speed": f"{speed:.1f}",
                                       "relaxation": f'"{scheme}"', "relaxation_factor": f"{factor:g}",
                                       "max_iterations": str(max_iterations)})
    return text + OUTPUT


def run_case(folder: Path, text: str) -> tuple[dict, float, str]:
    """Run the case through the CLI from a clean results folder: (summary, wall s, stderr tail).
    A run the tool stops exits non-zero but still writes summary.json with its status. A folder
    that already holds a finished run of this very text is read instead (delete the work
    folder to measure again)."""
    folder = Path(folder).resolve()
    path, kept = folder / "results" / "summary.json", folder / "run.json"
    if (folder / "case.toml").is_file() and (folder / "case.toml").read_text() == text and kept.is_file():
        old = json.loads(kept.read_text())
        summary = json.loads(path.read_text()) if path.is_file() else {}
        if summary.get("status") in ("done", "failed"):
            return summary, old["wall_s"], old["stderr"]
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "case.toml").write_text(text)
    shutil.rmtree(folder / "results", ignore_errors=True)
    t0 = time.perf_counter()
    res = subprocess.run([sys.executable, "-m", "coupler", str(folder), "--quiet"], cwd=ROOT,
                         capture_output=True, text=True)
    wall = time.perf_counter() - t0
    summary = json.loads(path.read_text()) if path.is_file() else {}
    kept.write_text(json.dumps({"wall_s": wall, "stderr": res.stderr.strip()[-600:]}))
    return summary, wall, res.stderr.strip()[-600:]


def outcome(summary: dict, stderr: str) -> str:
    if summary.get("status") == "done":
        return summary.get("ended_by", "done")
    err = summary.get("error", "") or stderr
    if "turns compressive" in err:  # coupler/scenes/conveyor/membrane.py, the low-tension map's stop
        return "stopped: membrane compression"
    if "diverges" in err:
        return "stopped: diverging"
    if "linear shell" in err:
        return "stopped: linear range"
    return "error"


def gains(history: list) -> list[tuple[float, float]]:
    """(J, its resolution) per update k -> k+1 from the signed sag residuals (module doc)."""
    out = []
    for a, b in zip(history, history[1:]):
        d0 = a["w_max_m"] - a["w_max_wall_m"]
        d1 = b["w_max_m"] - b["w_max_wall_m"]
        w = a["relaxation_factor"]
        if not w or abs(d0) < 1e-12:  # a held wall (w = 0) makes no update to measure
            continue
        noise = 2.0 * (b["noise_displacement"] or 0.0) * b["u_scale_m"]
        out.append((1.0 - (1.0 - d1 / d0) / w, noise / abs(d0) / w))
    return out


def row_of(tension, speed, scheme, factor, summary, wall, stderr) -> dict:
    h = summary.get("history", [])
    absres = [x["residual_displacement"] * x["u_scale_m"] for x in h]
    ratios = [b / a for a, b in zip(absres, absres[1:]) if a > 0]
    g = gains(h)
    return {"tension_N": tension, "speed_m_s": speed, "relaxation": scheme, "relaxation_factor": factor,
            "outcome": outcome(summary, stderr), "iterations": len(h),
            "gain": g[0][0] if g else None, "gain_resolution": g[0][1] if g else None,
            "gains": ";".join(f"{j:.3f}" for j, _ in g),
            "contraction_ratios": ";".join(f"{r:.3f}" for r in ratios),
            "residual_displacement": ";".join(f"{x['residual_displacement']:.4f}" for x in h),
            "noise_displacement": ";".join(f"{x['noise_displacement'] or 0:.4f}" for x in h),
            "abs_residual_mm": ";".join(f"{1e3 * r:.3f}" for r in absres),
            "factors": ";".join(f"{x['relaxation_factor']:.3f}" for x in h if x["relaxation_factor"] is not None),
            "sag_mm": ";".join(f"{1e3 * x['sag_mid_m']:.2f}" for x in h),
            "sag_ratio": h[-1]["sag_mid_m"] / PITCH if h else None,
            "moving_bulk_gain": BULK_LINE_MASS * speed**2 / tension,
            "note": NOTE_BEFORE_MEMBRANE_STOP if tension < MEMBRANE_STOP_BELOW_N and h and len(h) > 1 else "",
            "wall_time_s": wall, "error": (summary.get("error") or (stderr if not h else ""))[:300]}


def points() -> list[tuple[str, float, float, float]]:
    """(scheme, factor, tension, speed) of the sweep. Aitken runs where it can differ: the
    runs are deterministic (one seed), iteration 1's answer is taken whole and iteration 2 is
    the same in both schemes, so Aitken only acts from the update after iteration 2. At rest
    the shape passes from iteration 2 on and the wall is held: Aitken never updates, the runs
    are the constant ones. At 2 m/s the constant runs end within the noise in 3-4 iterations
    (the seed case itself is the Aitken run at 10 kN). What is left is 6 m/s, where the gain
    is positive and large (at 30 kN it is small again), above the membrane stop (2 kN ends in
    iteration 1 whatever the scheme)."""
    pts = [(SCHEMES[0][0], SCHEMES[0][1], t, v) for t in TENSIONS for v in SPEEDS]
    return pts + [(SCHEMES[1][0], SCHEMES[1][1], t, 6.0) for t in TENSIONS if MEMBRANE_STOP_BELOW_N < t < 30e3]


def measure(work: Path) -> list[dict]:
    rows = []
    for scheme, factor, tension, speed in points():
        folder = work / f"{scheme}_T{tension / 1e3:g}kN_v{speed:g}"
        s, wall, err = run_case(folder, case_text(tension, speed, scheme, factor))
        rows.append(row_of(tension, speed, scheme, factor, s, wall, err))
        r = rows[-1]
        print(f"{scheme:8s} T {tension / 1e3:4g} kN v {speed:3g} m/s: {r['outcome']:24s} "
              f"{r['iterations']} it, gain {r['gain']}, ratios {r['contraction_ratios']}, "
              f"sag {r['sag_mm']} mm, {wall:.0f} s", flush=True)
    return rows


COLOURS = {"converged": "tab:green", "converged_within_noise": "yellowgreen", "max_iterations": "tab:orange",
           "stopped: diverging": "tab:red", "stopped: linear range": "tab:gray",
           "stopped: membrane compression": "tab:purple", "error": "black"}
SPEED_COLOURS = {0.0: "tab:blue", 2.0: "tab:green", 6.0: "tab:red"}


def _split(cell) -> list[float]:
    if cell is None or cell == "":
        return []
    return [float(x) for x in str(cell).split(";")]


def _grid(a, rows, scheme, tensions, speeds):
    mine = {(r["tension_N"], r["speed_m_s"]): r for r in rows if r["relaxation"] == scheme}
    for t in tensions:
        for v in speeds:
            x, y = tensions.index(t), speeds.index(v)
            r = mine.get((t, v))
            if r is None:  # see points(): the same run as the constant one, or nothing to learn
                a.scatter(x, y, s=1500, marker="s", facecolor="white", edgecolor="lightgray")
                a.annotate("= constant\n(wall held)" if v == 0 else "not run", (x, y), ha="center",
                           va="center", fontsize=7, color="gray")
                continue
            a.scatter(x, y, s=1500, marker="s", color=COLOURS.get(r["outcome"], "black"))
            g = "" if r["gain"] is None else f"\nJ = {r['gain']:+.2f}"
            star = " *" if r.get("note") else ""
            a.annotate(f"{int(r['iterations'])} it{star}{g}", (x, y), ha="center", va="center", fontsize=8)
    a.set_xticks(range(len(tensions)), [f"{t / 1e3:g}" for t in tensions])
    a.set_yticks(range(len(speeds)), [f"{v:g}" for v in speeds])
    a.set_xlim(-0.6, len(tensions) - 0.4)
    a.set_ylim(-0.6, len(speeds) - 0.4)
    a.set_xlabel("pre-tension T [kN]")
    a.set_ylabel("belt speed v [m/s]")
    fac = next((r["relaxation_factor"] for r in rows if r["relaxation"] == scheme), 0.0)
    a.set_title(f"{scheme}, {'factor' if scheme == 'constant' else 'first factor'} {fac:g}: "
                "outcome, iterations, gain J", fontsize=10)


def plot(png: Path, rows: list[dict]) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(2, 2, figsize=(12.5, 9.5))
    tensions = sorted({r["tension_N"] for r in rows})
    speeds = sorted({r["speed_m_s"] for r in rows})
    for j, sch in enumerate(dict.fromkeys(r["relaxation"] for r in rows)):
        _grid(ax[0, j], rows, sch, tensions, speeds)
    b = ax[1, 0]
    for r in rows:
        res = _split(r["abs_residual_mm"])
        if res:
            b.semilogy(range(1, len(res) + 1), res, "o-" if r["relaxation"] == "constant" else "s--",
                       color=SPEED_COLOURS.get(r["speed_m_s"], "black"), alpha=0.35 + 0.65 * r["tension_N"] / 30e3,
                       label=f"{r['relaxation'][:5]} {r['tension_N'] / 1e3:g} kN {r['speed_m_s']:g} m/s")
    b.set_xlabel("iteration")
    b.set_ylabel("max |u_fe - u_wall| [mm]")
    b.set_title("absolute displacement residual (o- constant 1.0, s-- Aitken; colour = speed)", fontsize=10)
    b.legend(fontsize=6, ncol=3)
    c = ax[1, 1]
    const = [r for r in rows if r["relaxation"] == "constant" and r["gain"] is not None]
    for v in speeds:
        pts = sorted((r["tension_N"], r["gain"], r["gain_resolution"]) for r in const if r["speed_m_s"] == v)
        if pts:
            c.errorbar([p[0] / 1e3 for p in pts], [p[1] for p in pts], yerr=[p[2] for p in pts], fmt="o-",
                       color=SPEED_COLOURS.get(v, "black"), capsize=3, label=f"measured, v = {v:g} m/s")
        if v > 0:
            tt = [t / 1e3 for t in tensions]
            c.plot(tt, [BULK_LINE_MASS * v**2 / t for t in tensions], ":", color=SPEED_COLOURS.get(v, "black"),
                   label=f"string, m' v^2 / T, v = {v:g} m/s")
    c.axhline(1.0, color="tab:red", lw=0.8)
    c.axhline(-1.0, color="tab:red", lw=0.8)
    c.axhline(0.0, color="gray", lw=0.5)
    c.set_xscale("log")
    c.set_xticks([t / 1e3 for t in tensions], [f"{t / 1e3:g}" for t in tensions])
    c.minorticks_off()
    c.axvline(MEMBRANE_STOP_BELOW_N / 1e3, color="tab:purple", ls="--", lw=0.8)
    c.annotate("membrane stop", (MEMBRANE_STOP_BELOW_N / 1e3, -1.1), color="tab:purple", fontsize=7)
    c.set_ylim(-1.2, 1.9)
    c.set_xlabel("pre-tension T [kN]")
    c.set_ylabel("gain J of the fixed-point map (first update)")
    c.set_title("gain: |J| < 1 converges with factor 1; J < 0 overshoots", fontsize=10)
    c.legend(fontsize=7)
    handles = [plt.Line2D([], [], marker="s", ls="", color=col, markersize=10, label=k) for k, col in COLOURS.items()]
    fig.legend(handles=handles, loc="upper center", ncol=6, fontsize=8, bbox_to_anchor=(0.5, 0.965))
    fig.text(0.01, 0.005, f"* run before the membrane-compression stop existed: the tool now ends runs below "
             f"{MEMBRANE_STOP_BELOW_N / 1e3:.1f} kN in iteration 1 (coupler/scenes/conveyor/membrane.py). J from the first "
             "update (the same run for both schemes), error bar 2 x noise.", fontsize=7)
    fig.suptitle(TITLE, y=0.995, fontsize=11)
    fig.tight_layout(rect=(0, 0.015, 1, 0.94))
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=110)
    plt.close(fig)


def limit(rows: list[dict]) -> dict:
    """The edge from the measured gains J (first update, constant rows: Aitken's iteration 2 is
    the same run). Constant relaxation with factor w converges where |1 - w (1 - J)| < 1, i.e.
    for w < 2 / (1 - J_min) over the measured J_min < 0. A positive J grows as v^2 (the
    carried bed's curvature load): J(v) = J(6 m/s) (v / 6)^2 reaches 1, where no factor
    converges, at v_c; the two-way sag of a linear map, sag_1 / (1 - J), leaves the linear
    shell's range earlier, at v_lin, where the linear-range stop ends the run first."""
    measured = [r for r in rows if r["gain"] is not None and r["relaxation"] == "constant"]
    if not measured:
        return {"measured_points": 0}
    lo = min(measured, key=lambda r: r["gain"])
    hi = max(measured, key=lambda r: r["gain"])
    bound = 2.0 / (1.0 - lo["gain"]) if lo["gain"] < 0 else float("inf")
    fast = max(SPEEDS)
    edges = {}
    for r in sorted((r for r in measured if r["speed_m_s"] == fast and r["gain"] > 0), key=lambda r: r["tension_N"]):
        sag1 = _split(r["sag_mm"])[0] / 1e3  # m, the one-way answer
        j_lin = 1.0 - sag1 / (LINEAR_SAG_RATIO * PITCH)
        edges[f"{r['tension_N'] / 1e3:g} kN"] = {
            "gain_at_6_m_s": round(r["gain"], 3), "v_gain_1_m_s": round(fast / math.sqrt(r["gain"]), 1),
            "v_sag_beyond_linear_range_m_s": round(fast * math.sqrt(max(j_lin, 0.0) / r["gain"]), 1)}
    fails = {f"{r['relaxation']}_T{r['tension_N'] / 1e3:g}kN_v{r['speed_m_s']:g}": r["outcome"] for r in rows
             if r["outcome"] not in ("converged", "converged_within_noise")}
    return {"most_negative_gain": round(lo["gain"], 3),
            "most_negative_at": f"T = {lo['tension_N'] / 1e3:g} kN, v = {lo['speed_m_s']:g} m/s",
            "largest_gain": round(hi["gain"], 3),
            "largest_at": f"T = {hi['tension_N'] / 1e3:g} kN, v = {hi['speed_m_s']:g} m/s",
            "constant_factor_converges_below": round(bound, 2),
            "schema_max_factor": 1.0, "default": "aitken, first factor 0.7 (the cases: 0.8)",
            "default_inside": bool(bound > 1.0 and hi["gain"] < 1.0),
            "speed_edges": edges, "not_converged": fails}
