"""Accuracy against cost with case.fidelity = 'auto' beside fixed settings, over four belt
geometries: the seed's scene and three others of different width, trough angle, pitch, speed
and tension (all with the seed's ST2500 section and bulk).

Per geometry, one case text with the physics only (coupler/scenes/conveyor/fidelity.py
chooses the rest) is run
  auto        as written (fidelity 'auto');
  auto one-way  the same with coupling.mode pinned to one-way: what the one-way rule rests on;
  coarse      fixed: one-way, particle d = 0.16 l_M, 0.25 s windows;
  medium      fixed: two-way (rigid start-up), d = 0.10 l_M, 0.25 s windows;
  reference   fixed: two-way (rigid start-up), d = 0.08 l_M, windows of one bed transit;
and each run's middle-station centre-roll load Fr2a, outer wing load Fr1a and sag are
compared with the reference's, with error bars of both runs' standard errors combined.
Prints the table, writes docs/fidelity_geometries.csv and docs/img/fidelity_geometries.png.

    .venv/bin/python benchmarks/fidelity_geometries.py [--reuse] [--replot]   (about 30 min on 2 cores;
        --reuse keeps finished runs of unchanged case texts, --replot redraws from the CSV)
"""
import math
import sys

import json

from case_runs import ROOT, pyplot, run_variant, write_rows

# name: (B m, pitch m, trough deg, centre roll m, speed m/s, tension N, cross-section m^2)
GEOMETRIES = {
    "seed": (0.8, 1.0, 30.0, 0.315, 2.0, 10.0e3, 0.07),
    "wide": (1.0, 1.2, 35.0, 0.38, 3.0, 20.0e3, 0.11),
    "narrow": (0.65, 0.8, 20.0, 0.25, 1.5, 6.0e3, 0.035),
    "steep": (0.8, 1.5, 45.0, 0.315, 4.0, 30.0e3, 0.06),  # 0.59 of its DIN capacity
}
KEYS = ("Fr1a", "Fr2a")


def physics(B, a, lam, lM, v, T, A) -> str:
    return f"""[case]
name = "geometry"
kind = "conveyor"

[belt]
width = {B}
pitch = {a}
troughing_angle_deg = {lam}
centre_roll = {lM}
mass_per_area = 33.0
tension = {T}
speed = {v}

[belt_section]
preset = "ST2500"

[bulk]
density = 2650.0
bulk_density = 1400.0
cross_section = {A}
youngs_modulus = 1.0e7
poisson_ratio = 0.25
restitution = 0.4
friction = 0.6
belt_friction = 0.6
rolling_friction = 0.2
fill_width = {round(0.5 * B, 3)}

[coupling]
max_iterations = 4
tolerance_displacement = 0.03
tolerance_load = 0.03
"""


def fixed(text: str, geometry, d_over_lM: float, mode: str, window: float | None) -> str:
    """The physics text with fixed numerical settings added (the rest as auto would have them)."""
    B, a, lam, lM, v, T, A = geometry
    r = round(d_over_lM * lM / 2, 4)
    window = window or 2 * a / v  # one transit of the 2-span cell
    text = text.replace('kind = "conveyor"\n', 'kind = "conveyor"\nfidelity = "fixed"\n')
    text = text.replace("[bulk]\n", f"[bulk]\nradius = {r}\n")
    text = text.replace("speed = ", f"element_size = {round(min(a / 20, B / 16), 4)}\nidler_layer = 0.1\nspeed = ")
    from adapters.interfaces import rayleigh_time

    dt = 0.14 * rayleigh_time(r, 2650.0, 1.0e7, 0.25)
    dt = float(f"{dt:.2g}")
    text += f"""mode = "{mode}"

[dem]
timestep = {dt}
settle_time = 0.6
accelerate_time = {max(0.5, round(2 * a / v, 3))}
relax_time = 0.1
average_time = {round(window, 3)}
sample_interval = {max(dt, float(f"{window / 25:.2g}"))}
max_jump = 0.2
"""
    return text


VARIANTS = (("auto", None), ("auto one-way", "one-way"), ("coarse", (0.16, "one-way", 0.25)),
            ("medium", (0.10, "two-way", 0.25)), ("reference", (0.08, "two-way", None)))


def measure(out):
    rows = []
    for gname, geo in GEOMETRIES.items():
        text = physics(*geo)
        for label, fx in VARIANTS:
            if fx is None or isinstance(fx, str):  # auto, or auto with the coupling mode pinned
                t = text if fx is None else text.replace("[coupling]\n", f'[coupling]\nmode = "{fx}"\n')
            else:
                t = fixed(text, geo, fx[0], fx[1], fx[2])
            s, wall = run_or_reuse(out / gname / label.replace(" ", "_"), t, "--reuse" in sys.argv)
            if s is None:
                print(f"{gname} {label}: failed")
                continue
            f, se, m = s["bearing_loads_middle_station_N"], s["bearing_loads_middle_station_se_N"], s["metrics"]
            row = {"geometry": gname, "variant": label, "wall_time_s": round(wall, 1), "iterations": s["iterations"],
                   "mode": s["mode"], "particles": s["dem"]["particles_inserted"],
                   "sag_mm": 1e3 * m["sag_mid_span_m"], "sag_se_mm": 1e3 * (m["sag_mid_span_se_m"] or 0.0),
                   **{k: f[k] for k in KEYS}, **{f"{k}_se": se[k] for k in KEYS},
                   "choices": "; ".join(f"{c['key']}={c['value']}" for c in (s.get("fidelity") or {}).get("choices", [])
                                        if c["value"] is not None)}
            rows.append(row)
            print(f"{gname:7s} {label:9s} {wall:6.1f} s, {row['particles']:6d} particles, {row['mode']}, "
                  f"{row['iterations']} it: Fr2a {row['Fr2a']:.1f} ± {row['Fr2a_se']:.1f} N, Fr1a {row['Fr1a']:.1f} ± "
                  f"{row['Fr1a_se']:.1f} N, sag {row['sag_mm']:.2f} ± {row['sag_se_mm']:.2f} mm", flush=True)
    return errors(rows)


def run_or_reuse(folder, text, reuse):
    """run_variant, or with ``reuse`` the finished run of the same case text in ``folder``."""
    done = folder / "results" / "summary.json"
    if reuse and done.is_file() and (folder / "case.toml").read_text() == text and (folder / "wall_s").is_file():
        s = json.loads(done.read_text())
        if s.get("status") == "done":
            return s, float((folder / "wall_s").read_text())
    s, wall = run_variant(folder, text)
    (folder / "wall_s").write_text(f"{wall}\n")
    return s, wall


def errors(rows):
    """Each run's relative difference from its geometry's reference, with the combined SE."""
    for r in rows:
        ref = next((x for x in rows if x["geometry"] == r["geometry"] and x["variant"] == "reference"), None)
        for k, se in (("Fr2a", "Fr2a_se"), ("Fr1a", "Fr1a_se"), ("sag_mm", "sag_se_mm")):
            if ref is None:
                r[f"{k}_error"] = r[f"{k}_error_se"] = None
                continue
            r[f"{k}_error"] = r[k] / ref[k] - 1
            r[f"{k}_error_se"] = math.hypot(r[se], ref[se]) / abs(ref[k]) if r is not ref else ref[se] / abs(ref[k])
    return rows


def plot(png, rows):
    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.4))
    marks = {"auto": ("*", 14), "auto one-way": ("P", 9), "coarse": ("v", 7), "medium": ("s", 7),
             "reference": ("o", 7)}
    colours = dict(zip(GEOMETRIES, ("C0", "C1", "C2", "C3")))
    for ax, (k, title) in zip(axes, (("Fr2a", "centre roll Fr2a"), ("Fr1a", "outer wing Fr1a"),
                                      ("sag_mm", "mid-span sag"))):
        for g in GEOMETRIES:
            pts = sorted((r for r in rows if r["geometry"] == g and not r["variant"].startswith("auto")
                          and r.get(f"{k}_error") is not None), key=lambda r: r["wall_time_s"])
            ax.plot([r["wall_time_s"] for r in pts], [100 * r[f"{k}_error"] for r in pts], "-", color=colours[g],
                    alpha=0.5)
            for r in (x for x in rows if x["geometry"] == g and x.get(f"{k}_error") is not None):
                m, ms = marks[r["variant"]]
                ax.errorbar(r["wall_time_s"], 100 * r[f"{k}_error"], yerr=200 * r[f"{k}_error_se"], fmt=m, ms=ms,
                            color=colours[g], capsize=3,
                            label=f"{g}" if r["variant"] == "auto" else None)
        ax.axhline(0, color="k", lw=0.6)
        ax.set_xscale("log")
        ax.set_xlabel("wall time, s (2 cores)")
        ax.set_ylabel("difference from the reference, %  (bars: 2 combined SE)")
        ax.set_title(title)
        ax.grid(alpha=0.3)
    axes[0].legend(title="geometry (star = auto)", fontsize=8)
    fig.suptitle("fidelity 'auto' (stars; plus: auto's settings run one-way) against fixed settings: coarse one-way "
                 "(v), medium two-way (square), reference (o)", fontsize=10)
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)


def main(argv):
    csv_path = ROOT / "docs" / "fidelity_geometries.csv"
    if "--replot" in argv:
        from stability_map import read_rows

        rows = read_rows(csv_path)
    else:
        rows = measure(ROOT / "benchmarks" / "out" / "fidelity_geometries")
        write_rows(csv_path, rows)
    plot(ROOT / "docs" / "img" / "fidelity_geometries.png", rows)


if __name__ == "__main__":
    main(sys.argv[1:])
