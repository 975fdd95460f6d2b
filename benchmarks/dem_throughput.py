"""LIGGGHTS at its throughput: what the DEM's "Other" time is, and which
input settings buy particle-steps per second without changing the answer.

    .venv/bin/python benchmarks/dem_throughput.py [--repeats 3] [--steps 1000] [--only a,b] [--profile] [OUT_DIR]
        every variant against the baseline (~7 min with 3 repeats on a shared 2-core machine);
        --profile adds a perf sampling of the baseline, grouped (what "Other" is made of)
    .venv/bin/python benchmarks/dem_throughput.py --case [--case-repeats 1] [OUT_DIR]
        the real coupled cases/three_idlers_quick before and after the change, each run by the
        coupler as committed at that revision (git archive into OUT_DIR), ~2-4 min per run

The inputs are the coupler's own: the conveyor scene's DemScene and undeformed belt wall of
cases/three_idlers_quick (coupler/scenes/conveyor/dem.py dem_scene, ShellWallProblem.wall), and
the adapter's script builders (adapters/liggghts_scripts.py header, belt_mesh, pour, sample).
One LIGGGHTS run pours the bed, settles it (dem.settle_time), drops the skirts, starts the belt
(dem.accelerate_time) and writes a restart without the belt wall. Every variant is then a new
serial LIGGGHTS process from that restart: the belt wall (moving at belt.speed) is read again,
a warm-up run rebuilds the wall contacts, and the timed run of --steps steps is a force window
as the coupler runs it (the mesh/vtk dump every dem.sample_interval). A variant is one change
against the baseline; every round runs each variant once with the baseline after every five,
odd rounds backwards, so the machine's load (shared with other sessions) falls on all alike.
Times are the loop's CPU seconds (LIGGGHTS' loop time x the process's CPU/wall ratio: time
spent off the core is not the variant's), each as the mean and the spread (min-max) over the
repeats; the shares are LIGGGHTS' own, within each run. The physics check: the bed's kinetic
energy and the mean vertical belt force of the timed run (equal to 1e-9 where a variant only
reorders work; the bed's weight is the scale).

Shares are LIGGGHTS' own timing block (src/finish.cpp): "Other" is the loop minus pair,
neighbour, comm and output. In 3.8's Verlet loop (src/verlet.cpp) that is the integrator,
every fix's pre_force/post_force/final_integrate — the mesh wall's own neighbour list (fix
neighlist/mesh, rebuilt in pre_force after every neighbour-list build), its contact search
and forces (fix wall/gran post_force), contact-history bookkeeping (fix contacthistory/mesh),
the stress module's per-facet sums — and the computes thermo asks for.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from adapters import liggghts_scripts as S  # noqa: E402
from adapters.liggghts_timing import read_log  # noqa: E402
from meshes.stl import write_stl  # noqa: E402

CASE = ROOT / "cases" / "three_idlers_quick"
RESTART = "bed.restart"
_BUILDS = re.compile(r"^Neighbor list builds = (\d+)")
_DANGER = re.compile(r"^Dangerous builds = (\d+)")


def scene_inputs(case_dir=CASE):
    """(case, DemScene, {split: facets}) of the conveyor scene: the coupler's own builders."""
    from coupler.case.case import load_case
    from coupler.scenes.conveyor import dem as conveyor_dem
    from coupler.scenes.common import ShellWallProblem
    from meshes.belt_geometry import belt_mesh

    case = load_case(case_dir)
    b = case["belt"]
    scene = conveyor_dem.dem_scene(case, conveyor_dem.particle_count(case))
    bm = belt_mesh(b["width"], b["pitch"], b["spans"], b["troughing_angle_deg"], b["centre_roll"], gap=b["roll_gap"],
                   h=b["element_size"], layer=b["idler_layer"], cell_type=b["cell_type"])
    walls = {}
    for split in ("coarse", "fine"):
        c = {**case, "transfer": {**case["transfer"], "split": split}}
        walls[split] = ShellWallProblem(c, bm.mesh, scene, None, offset=b["thickness"] / 2).wall(None, split)
    return case, scene, walls


def liggghts(workdir: Path, lines: list[str], name: str, timeout=900, usage: dict | None = None):
    """Run one serial LIGGGHTS process on `lines`; its log text. ``usage`` gets the process's
    wall and CPU seconds (user + system, from the kernel's account of the waited child)."""
    inp = workdir / f"{name}.in"
    inp.write_text("\n".join(lines) + "\n")
    log = workdir / f"{name}.log"
    ru0, t0 = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
    res = subprocess.run(["liggghts", "-in", inp.name, "-log", log.name, "-echo", "none"], cwd=workdir,
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, timeout=timeout)
    ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if usage is not None:
        usage.update(wall_s=time.perf_counter() - t0,
                     cpu_s=(ru1.ru_utime - ru0.ru_utime) + (ru1.ru_stime - ru0.ru_stime))
    text = log.read_text(errors="replace") if log.exists() else ""
    if res.returncode:
        err = [ln for ln in text.splitlines() if ln.startswith("ERROR")]
        raise Refused(err[0] if err else f"exit {res.returncode}: {res.stderr[-500:]}")
    return text


class Refused(Exception):
    """LIGGGHTS stopped on the input (its ERROR line)."""


def prepare(work: Path, case, scene, wall) -> dict:
    """Pour, settle, start the belt as the coupler does; a restart of the moving bed."""
    d, b = case["dem"], case["belt"]
    write_stl(work / "belt_coarse.stl", wall)
    steps = lambda t: max(1, int(round(t / scene.timestep)))  # noqa: E731
    sv = (b["speed"], 0.0, 0.0)
    model = S.contact_model(scene.material)
    lines = (S.header(scene) + S.belt_mesh("belt_coarse.stl", None, model) + S.pour(scene)
             + S.run(steps(d["settle_time"]), 1000)
             + S.remove_temporary_walls(scene) + S.swap_belt("belt_coarse.stl", sv, model)
             + S.run(steps(d["accelerate_time"]), 1000)
             + ["unfix beltwall", "unfix belt"] + S.write_restart(RESTART))
    t0 = time.perf_counter()
    log = liggghts(work, lines, "prepare")
    runs = read_log(log)
    return {"wall_s": time.perf_counter() - t0, "atoms": runs[-1].atoms,
            "steps": sum(r.steps for r in runs)}


# ----------------------------------------------------------------------------- the variants
def _edit(lines, prefix, new):
    """`lines` with the line starting with `prefix` replaced by `new` (a str, a list, or None to drop)."""
    hits = [i for i, ln in enumerate(lines) if ln.startswith(prefix)]
    if len(hits) != 1:
        raise ValueError(f"{len(hits)} input lines start with {prefix!r}")
    i = hits[0]
    return lines[:i] + ([] if new is None else [new] if isinstance(new, str) else list(new)) + lines[i + 1:]


def _floor_walls(scene, wall, speed) -> list[str]:
    """The floor: the bed between plain primitive walls with the belt's contact model and
    speed (`shear`) instead of the mesh. 3.8's primitives are axis-aligned planes and
    cylinders: a z-plane at the centre roll and an x-cylinder through the centre roll's edges
    and the wings' tips, which lies below the trough's wings by at most the sagitta (13 mm on
    the quick case): the wing particles drop onto it during the warm-up."""
    v = np.asarray(wall.vertices).reshape(-1, 3)
    zb = float(v[:, 2].min())
    yc = float(np.abs(v[np.abs(v[:, 2] - zb) < 1e-9, 1]).max())  # edge of the flat centre part
    tip = v[np.argmax(np.abs(v[:, 1]))]
    yt, zt = abs(float(tip[1])), float(tip[2])
    z0 = (yt ** 2 - yc ** 2 + zt ** 2 - zb ** 2) / (2 * (zt - zb))  # centre: equidistant from both points
    R = float(np.hypot(yc, zb - z0))
    model = S.contact_model(scene.material)
    return [f"fix floor0 all wall/gran {model} primitive type 3 zplane {zb:.9g} shear x {speed:.9g}",
            f"fix floor1 all wall/gran {model} primitive type 3 xcylinder {R:.9g} 0 {z0:.9g} shear x {speed:.9g}"]


class Bench:
    """Inputs of every variant from one prepared bed."""

    def __init__(self, work: Path, case, scene, walls, steps: int, warmup: int, restart_step: int):
        self.work, self.case, self.scene, self.walls = work, case, scene, walls
        self.restart_step = restart_step
        self.steps, self.warmup = steps, warmup
        self.speed = case["belt"]["speed"]
        self.every = max(1, int(round(case["dem"]["sample_interval"] / scene.timestep)))
        for split, fac in walls.items():
            write_stl(work / f"belt_{split}.stl", fac)
        (work / "f").mkdir(exist_ok=True)

    def lines(self, v: dict, tag: str) -> list[str]:
        r = self.scene.material.radius
        model = S.contact_model(self.scene.material)
        head = S.restart_header(self.scene, RESTART, temporary_walls=False)
        for prefix, new in v.get("header", ()):
            head = _edit(head, prefix, new(r) if callable(new) else new)
        head = head[:1] + [ln(r) if callable(ln) else ln for ln in v.get("extra", ())] + head[1:]
        if v.get("floor"):
            wall = _floor_walls(self.scene, self.walls["coarse"], self.speed)
        else:
            wall = S.belt_mesh(f"belt_{v.get('split', 'coarse')}.stl", (self.speed, 0.0, 0.0), model)
            stress = "fix belt all mesh/surface/stress"
            wall[0] = wall[0].replace(stress, v.get("mesh", stress)) + v.get("mesh_options", "")
        every = self.every * v.get("dump_intervals", 1)
        timed = (S.sample(f"f/{tag}_*.vtk", every, self.steps) if every
                 else S.run(self.steps, self.steps // 20))
        for prefix, new in v.get("timed", ()) if every else ():
            new = [ln.format(every=every, pattern=f"f/{tag}_*.vtk") for ln in new] if new else None
            timed = _edit(timed, prefix, new)
        return head + wall + S.run(self.warmup, self.warmup // 5) + timed


def _skin(k):
    return {"what": f"neighbor skin {k:g} r", "header": [("neighbor ", lambda r: f"neighbor {k * r:.6g} bin")]}


# One change at a time against the baseline (the coupler's window input today). The letters are
# the groups of variants measured.
VARIANTS = {
    "base": {"what": "the coupler's force window (adapters/liggghts_scripts.py: skin 0.5 r, sort 1000, "
                     "check/timestep 1000, binary mesh/vtk dump every sample interval)"},
    "before": {"what": "the window before the binary dump: the same with the ASCII mesh/vtk dump",
               "timed": [("dump_modify fdump binary", None)]},
    "a_floor": {"what": "floor: the bed between primitive walls (z-plane + x-cylinder, shear at belt speed), "
                        "no mesh, no dump", "floor": True, "dump_intervals": 0},
    "b_skin0.2": _skin(0.2),
    "b_skin0.3": _skin(0.3),
    "b_skin0.75": _skin(0.75),
    "b_skin1.0": _skin(1.0),
    "b_every2": {"what": "neigh_modify delay 0 every 2 check yes",
                 "header": [("neigh_modify", "neigh_modify delay 0 every 2 check yes")]},
    "b_bin1r": {"what": "neigh_modify binsize 1 r (the bins of the pair and mesh lists; default half the cutoff)",
                "header": [("neigh_modify", lambda r: f"neigh_modify delay 0 binsize {r:.6g}")]},
    "c_sort_off": {"what": "atom_modify sort 0 0 (no spatial sort)", "extra": ["atom_modify sort 0 0"]},
    "c_sort100": {"what": "atom_modify sort 100 0", "extra": ["atom_modify sort 100 0"]},
    "c_sort10000": {"what": "atom_modify sort 10000 0", "extra": ["atom_modify sort 10000 0"]},
    "c_sort_bin2r": {"what": "atom_modify sort 1000, bin 2 r (default half the cutoff, 1.25 r)",
                     "extra": [lambda r: f"atom_modify sort 1000 {2 * r:.6g}"]},
    "d_no_ts": {"what": "no fix check/timestep/gran", "header": [("fix ts ", None)]},
    "d_ts100000": {"what": "fix check/timestep/gran every 100000 steps", "header": [
        ("fix ts ", "fix ts all check/timestep/gran 100000 {0:g} {0:g}".format(S.RAYLEIGH_LIMIT))]},
    "e_nodump_stress_off": {"what": "no dump; mesh/surface/stress ... stress off", "dump_intervals": 0,
                            "mesh_options": " stress off"},
    "e_nodump_plain_mesh": {"what": "no dump; plain mesh/surface (no stress module)", "dump_intervals": 0,
                            "mesh": "fix belt all mesh/surface"},
    "f_fine": {"what": "facet split fine (4 x the facets)", "split": "fine"},
    "g_nodump": {"what": "no mesh/vtk dump", "dump_intervals": 0},
    "g_dump_half": {"what": "mesh/vtk dump every 2 sample intervals (half the samples)", "dump_intervals": 2},
    "g_no_area": {"what": "mesh/vtk dump of id and f only (the adapter reads no area)",
                  "timed": [("dump fdump ", ["dump fdump all mesh/vtk {every} {pattern} id f belt"])]},
    "h_no_rke": {"what": "thermo without compute erotate/sphere",
                 "header": [("thermo_style", "thermo_style custom step atoms ke")]},
    # `newton on` also switches newton bond, which 3.8 refuses once the box exists: pair only
    "i_newton_on": {"what": "newton on off (pair forces once per pair, reverse communication)",
                    "header": [("newton", "newton on off")]},
    "i_no_commvel": {"what": "communicate single vel no", "header": [("communicate", "communicate single vel no")]},
}


def _last_thermo(log: str) -> np.ndarray:
    """The thermo rows (step, atoms, ke, ...) of the last run in a log."""
    blocks, rows = [], None
    for ln in log.splitlines():
        if ln.split()[:1] == ["Step"]:
            rows = []
        elif ln.startswith("Loop time"):
            if rows is not None:
                blocks.append(rows)
            rows = None
        elif rows is not None:
            try:
                rows.append([float(x) for x in ln.split()])
            except ValueError:
                pass
    return np.array(blocks[-1]) if blocks else np.zeros((0, 3))


def run_variant(bench: Bench, name: str, tag: str) -> dict:
    """One LIGGGHTS process on variant `name`: its timed run's breakdown and a physics check."""
    from adapters.liggghts_vtk_polydata import read_cell_fields

    v = VARIANTS[name]
    for f in (bench.work / "f").glob(f"{tag}_*.vtk"):
        f.unlink()
    use = {}
    try:
        log = liggghts(bench.work, bench.lines(v, tag), tag, usage=use)
    except Refused as exc:
        return {"refused": str(exc)}
    t = read_log(log)[-1]
    builds = [int(m.group(1)) for m in map(_BUILDS.match, log.splitlines()) if m]
    danger = [int(m.group(1)) for m in map(_DANGER.match, log.splitlines()) if m]
    th = _last_thermo(log)
    ke = float(th[1:, 2].mean()) if len(th) > 1 else float("nan")  # the set-up row left out
    start = bench.restart_step + bench.warmup  # the timed run's set-up step: its force is spurious (reference notes)
    fz = []
    for f in sorted((bench.work / "f").glob(f"{tag}_*.vtk")):
        if int(re.search(r"_(\d+)\.vtk$", f.name).group(1)) > start:
            fz.append(float(read_cell_fields(f)["f"][:, 2].sum()))
        f.unlink()
    return {"loop_s": t.loop_s, "seconds": dict(t.seconds), "steps": t.steps, "atoms": t.atoms,
            "ranks": t.ranks, "process_wall_s": use["wall_s"], "process_cpu_s": use["cpu_s"],
            # the loop's CPU seconds, if the process was kept off the core evenly over its life
            "loop_cpu_s": t.loop_s * min(1.0, use["cpu_s"] / use["wall_s"]), "builds": builds[-1] if builds else None,
            "dangerous": danger[-1] if danger else None, "ke_J": ke,
            "belt_fz_N": float(np.mean(fz)) if fz else None, "n_samples": len(fz)}


def schedule(names: list[str], repeats: int, base_every: int = 5) -> list[str]:
    """Run order: every round holds each variant once with the baseline between every
    `base_every` of them; odd rounds go backwards, so a slow drift of the machine's load
    falls on early and late variants alike."""
    others = [n for n in names if n != "base"]
    order = []
    for k in range(repeats):
        seq = others if k % 2 == 0 else others[::-1]
        rnd = ["base"]
        for i, n in enumerate(seq):
            rnd.append(n)
            if (i + 1) % base_every == 0 or i == len(seq) - 1:
                rnd.append("base")
        order += rnd
    return order


def _stats(xs):
    xs = [x for x in xs if x is not None]
    return (float(np.mean(xs)), float(min(xs)), float(max(xs))) if xs else (float("nan"),) * 3


def summarise(results: dict[str, list[dict]]) -> dict:
    """Per variant: means and spreads (min, max) over its repeats."""
    out = {}
    for name, runs in results.items():
        ok = [r for r in runs if "refused" not in r]
        if not ok:
            out[name] = {"refused": runs[0]["refused"]}
            continue
        ps = [r["steps"] * r["atoms"] / r["ranks"] for r in ok]
        row = {"n": len(ok), "loop_s": _stats([r["loop_s"] for r in ok]),
               "loop_cpu_s": _stats([r["loop_cpu_s"] for r in ok]),
               "psteps_per_s_rank": _stats([p / r["loop_s"] for p, r in zip(ps, ok)]),
               "psteps_per_cpu_s": _stats([p / r["loop_cpu_s"] for p, r in zip(ps, ok)]),
               "share": {k: _stats([100 * r["seconds"].get(k, 0.0) / r["loop_s"] for r in ok])
                         for k in ("pair", "neigh", "comm", "output", "other")},
               "cpu_seconds": {k: _stats([r["seconds"].get(k, 0.0) * r["loop_cpu_s"] / r["loop_s"] for r in ok])
                               for k in ("pair", "neigh", "comm", "output", "other")},
               "builds": ok[0]["builds"], "dangerous": max(r["dangerous"] or 0 for r in ok),
               "ke_J": _stats([r["ke_J"] for r in ok]), "belt_fz_N": _stats([r["belt_fz_N"] for r in ok])}
        out[name] = row
    return out


def print_table(summary: dict, what: dict[str, str]):
    base = summary["base"]
    b_cpu = base["loop_cpu_s"][0]
    print(f"\n{'variant':22s} {'loop CPU s':>16s} {'x base':>6s} {'pstep/CPU-s':>17s} {'pair%':>5s} {'neigh%':>6s} "
          f"{'comm%':>5s} {'outp%':>5s} {'other%':>11s} {'builds':>6s} {'KE J':>9s} {'belt Fz N':>12s}")
    for name, row in summary.items():
        if "refused" in row:
            print(f"{name:22s} refused by LIGGGHTS: {row['refused']}")
            continue
        c, p, sh = row["loop_cpu_s"], row["psteps_per_cpu_s"], row["share"]
        fz = row["belt_fz_N"][0]
        print(f"{name:22s} {c[0]:6.2f} ({c[1]:.2f}-{c[2]:.2f}) {c[0] / b_cpu:6.3f} {p[0] / 1e6:5.2f}e6 "
              f"({p[1] / 1e6:.2f}-{p[2] / 1e6:.2f}) {sh['pair'][0]:5.1f} {sh['neigh'][0]:6.1f} {sh['comm'][0]:5.1f} "
              f"{sh['output'][0]:5.1f} {sh['other'][0]:4.1f} ({sh['other'][1]:.0f}-{sh['other'][2]:.0f}) "
              f"{row['builds']:6d} {row['ke_J'][0]:9.3f} {'-' if fz != fz else f'{fz:12.4f}'}")
    print("\n" + "\n".join(f"  {n}: {what[n]}" for n in summary))


# perf's symbols grouped by what they do (first match wins); the Other share of LIGGGHTS'
# timing holds the mesh wall's, the histories' and the integrator's groups (src/verlet.cpp)
PROFILE_GROUPS = [
    ("mesh wall: particle-facet distances (TriMesh::resolve*)", r"TriMesh::resolve|calcBaryTriCoords", True),
    ("mesh wall: per-facet contact loop (FixWallGran::post_force_mesh)", r"FixWallGran::", True),
    ("mesh wall: contact forces (Walls::Granular)", r"Walls::Granular", True),
    ("mesh wall: its neighbour list (FixNeighlistMesh)", r"FixNeighlistMesh", True),
    ("mesh wall: contact history (FixContactHistoryMesh, mesh id map)", r"FixContactHistoryMesh|TrackingMesh", True),
    ("mesh wall: stress module (MeshModuleStress)", r"MeshModuleStress", True),
    ("pair contact history (FixContactHistory)", r"FixContactHistory::", True),
    ("integration, gravity (FixNVESphere, FixGravity)", r"FixNVESphere|FixGravity", True),
    ("pair style loop (PairStyles::Granular)", r"PairStyles::Granular", False),
    ("contact model, pairs and walls (ContactModels::)", r"ContactModels::", False),
    ("neighbour lists (Neighbor::)", r"Neighbor::", False),
    ("output (formatting, VTK writer)", r"printf|hack_digit|vtk|strchrnul|strlen|mpn_|Dump", False),
]


def profile(bench: Bench, name: str = "base") -> list[tuple[str, float, bool]] | None:
    """Where variant `name`'s process spends its time by perf's sampling (all its runs):
    [(group, % of samples, counted in Other)], or None without a usable perf."""
    perf = shutil.which("perf")
    if not perf:
        return None
    tag = f"{name}_perf"
    inp = bench.work / f"{tag}.in"
    inp.write_text("\n".join(bench.lines(VARIANTS[name], tag)) + "\n")
    rec = subprocess.run([perf, "record", "-F", "999", "-o", "perf.data", "--", "liggghts", "-in", inp.name, "-log",
                          f"{tag}.log", "-echo", "none"], cwd=bench.work, capture_output=True, text=True)
    if rec.returncode:
        print(f"perf record failed ({rec.stderr.strip()[-300:]}): no profile")
        return None
    rep = subprocess.run([perf, "report", "-i", "perf.data", "--no-children", "--sort", "symbol", "--stdio",
                          "-g", "none", "--percent-limit", "0.01"], cwd=bench.work, capture_output=True, text=True)
    sums = {g: 0.0 for g, _, _ in PROFILE_GROUPS}
    rest = 0.0
    for ln in rep.stdout.splitlines():
        m = re.match(r"^\s*([\d.]+)%\s+\[[.k]\]\s+(.*)$", ln)
        if not m:
            continue
        pct, sym = float(m.group(1)), m.group(2)
        g = next((g for g, rx, _ in PROFILE_GROUPS if re.search(rx, sym)), None)
        if g:
            sums[g] += pct
        else:
            rest += pct
    (bench.work / "perf.data").unlink(missing_ok=True)
    return [(g, sums[g], other) for g, _, other in PROFILE_GROUPS] + [("everything else", rest, None)]


def _tree(rev: str, dest: Path) -> Path:
    """The project's files at git revision `rev`, unpacked into `dest` (no worktree, no checkout)."""
    dest.mkdir(parents=True)
    arc = subprocess.run(["git", "archive", rev], cwd=ROOT, capture_output=True, check=True).stdout
    subprocess.run(["tar", "-x", "-C", str(dest)], input=arc, check=True)
    return dest


def _change_revisions() -> tuple[str, str]:
    """(before, after): the commit that made the force dump binary, and its parent."""
    after = subprocess.run(["git", "log", "-1", "--format=%h", "-S", "dump_modify fdump binary yes", "--",
                            "adapters/liggghts_scripts.py"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    if not after:
        sys.exit("no commit with the binary force dump in adapters/liggghts_scripts.py: give --revisions BEFORE,AFTER")
    return f"{after}~1", after


def case_runs(work: Path, revisions: tuple[str, str], repeats: int) -> dict:
    """cases/three_idlers_quick run by the coupler as committed at each revision (its own code
    from `git archive`, this venv), alternating before/after; wall time, the DEM's timing and
    the answer of every run."""
    trees = {lab: _tree(rev, work / f"tree_{lab}") for lab, rev in zip(("before", "after"), revisions)}
    out = {"revisions": dict(zip(("before", "after"), revisions)), "runs": {"before": [], "after": []}}
    for k in range(repeats):
        for lab in (("before", "after") if k % 2 == 0 else ("after", "before")):
            res = work / f"case_{lab}_{k}"
            t0 = time.perf_counter()
            p = subprocess.run([sys.executable, "-m", "coupler", "cases/three_idlers_quick", "--out", str(res),
                                "--quiet"], cwd=trees[lab], capture_output=True, text=True)
            wall = time.perf_counter() - t0
            if p.returncode:
                sys.exit(f"the {lab} case run failed (exit {p.returncode}):\n{(p.stdout + p.stderr)[-2000:]}")
            s = json.loads((res / "summary.json").read_text())
            tot = s["dem"]["timing"]["total"]
            h = s["history"][-1]
            row = {"wall_s": wall, "wall_time_s": s["wall_time_s"], "dem_loop_s": tot["loop_s"],
                   "share_pct": tot["share_pct"], "psteps_per_s_rank": tot["particle_steps_per_s_per_rank"],
                   "iterations": s.get("iterations"), "sim_time_s": h["sim_time_s"],
                   "bearing_loads_middle_N": h["bearing_loads_middle_N"], "sag_mid_m": h["sag_mid_m"],
                   "phases": {ph: {"loop_s": g["loop_s"], "other_pct": g["share_pct"].get("other")}
                              for ph, g in s["dem"]["timing"]["phases"].items()}}
            out["runs"][lab].append(row)
            print(f"  case {lab} ({out['revisions'][lab]}): {wall:.0f} s, DEM loop {tot['loop_s']:.1f} s, other "
                  f"{tot['share_pct']['other']:.1f} %, output {tot['share_pct']['output']:.1f} %, "
                  f"{tot['particle_steps_per_s_per_rank'] / 1e6:.2f}e6 particle-steps/s/rank, "
                  f"{row['iterations']} iterations", flush=True)
            shutil.rmtree(res)
    for lab in trees:
        shutil.rmtree(trees[lab])
    return out


def print_case(cr: dict):
    b, a = cr["runs"]["before"], cr["runs"]["after"]
    print(f"\ncases/three_idlers_quick, real coupled runs (before = {cr['revisions']['before']}, after = "
          f"{cr['revisions']['after']}, each as committed):")
    for key, fmt in (("wall_s", "{:.0f} s"), ("dem_loop_s", "{:.1f} s"), ("psteps_per_s_rank", "{:.3g}"),
                     ("iterations", "{}"), ("sim_time_s", "{:.3f} s")):
        print(f"  {key:28s} before " + ", ".join(fmt.format(r[key]) for r in b)
              + "   after " + ", ".join(fmt.format(r[key]) for r in a))
    for part in ("other", "output", "pair"):
        print(f"  {part + ' share %':28s} before " + ", ".join(f"{r['share_pct'][part]:.1f}" for r in b)
              + "   after " + ", ".join(f"{r['share_pct'][part]:.1f}" for r in a))
    for ph in b[0]["phases"]:
        if ph == "snapshots":
            continue
        cells = [", ".join(f"{r['phases'][ph]['loop_s']:.2f} ({r['phases'][ph]['other_pct']:.1f})" for r in runs)
                 for runs in (b, a)]
        print(f"  {ph + ' loop s (other %)':28s} before {cells[0]}   after {cells[1]}")
    print("  answer (middle station, last iteration, first run of each): before -> after")
    loads_b, loads_a = b[0]["bearing_loads_middle_N"], a[0]["bearing_loads_middle_N"]
    scale = max(abs(v) for v in loads_b.values())
    for k, x in loads_b.items():
        y = loads_a[k]
        rel = f"{100 * (y - x) / abs(x):+.4f} %" if abs(x) > 1e-6 * scale else "(zero load)"
        print(f"    {k:10s} {x:10.3f} N -> {y:10.3f} N  {rel}")
    x, y = b[0]["sag_mid_m"], a[0]["sag_mid_m"]
    print(f"    {'sag':10s} {1e3 * x:10.4f} mm -> {1e3 * y:10.4f} mm {100 * (y - x) / abs(x):+.4f} %")
    for lab, runs in (("before", b), ("after", a)):
        if len(runs) > 1:  # a serial run repeats itself exactly: the difference above is the change's
            d = max(abs(r["bearing_loads_middle_N"][k] - runs[0]["bearing_loads_middle_N"][k]) / scale
                    for r in runs[1:] for k in loads_b)
            print(f"  repeats of {lab} differ by at most {100 * d:.2g} % of the largest load")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", nargs="?", help="folder for the runs (default: a new folder under /tmp, deleted after)")
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--steps", type=int, default=1000, help="steps of the timed run")
    ap.add_argument("--warmup", type=int, default=500, help="steps before it (wall contacts rebuilt)")
    ap.add_argument("--only", default="", help="comma-separated variants (base is always run)")
    ap.add_argument("--profile", action="store_true", help="also sample the baseline with perf: what Other is")
    ap.add_argument("--case", action="store_true", help="instead: the real quick case before/after the change")
    ap.add_argument("--case-repeats", type=int, default=1)
    ap.add_argument("--revisions", default="", help="BEFORE,AFTER git revisions for --case (default: the "
                    "commit that made the force dump binary, and its parent)")
    args = ap.parse_args(argv)
    names = list(VARIANTS) if not args.only else ["base"] + [n for n in args.only.split(",") if n != "base"]
    unknown = [n for n in names if n not in VARIANTS]
    if unknown:
        sys.exit(f"unknown variant(s) {', '.join(unknown)}; known: {', '.join(VARIANTS)}")
    work = Path(args.out or tempfile.mkdtemp(prefix="dem_throughput_", dir="/tmp")).resolve()
    work.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    if args.case:
        revs = tuple(args.revisions.split(",")) if args.revisions else _change_revisions()
        cr = case_runs(work, revs, args.case_repeats)
        print_case(cr)
        print(f"\n{time.perf_counter() - t0:.0f} s in all; load average now {os.getloadavg()[0]:.2f}")
        (work / "dem_throughput_case.json").write_text(json.dumps(cr, indent=1) + "\n")
        if not args.out:
            shutil.rmtree(work)
        return
    case, scene, walls = scene_inputs()
    prep = prepare(work, case, scene, walls["coarse"])
    print(f"bed: {prep['atoms']} particles of cases/three_idlers_quick poured, settled and belt started in "
          f"{prep['steps']} steps ({prep['wall_s']:.0f} s); facets: coarse {len(walls['coarse'].vertices)}, "
          f"fine {len(walls['fine'].vertices)}; timed run {args.steps} steps after {args.warmup}", flush=True)
    bench = Bench(work, case, scene, walls, args.steps, args.warmup, prep["steps"])
    results: dict[str, list[dict]] = {n: [] for n in names}
    for k, name in enumerate(schedule(names, args.repeats)):
        r = run_variant(bench, name, f"{name}_{k:03d}")
        results[name].append(r)
        if "refused" in r:
            print(f"  {name}: refused ({r['refused']})", flush=True)
        else:
            print(f"  {name}: loop {r['loop_s']:.2f} s, CPU {r['loop_cpu_s']:.2f} s, other "
                  f"{100 * r['seconds']['other'] / r['loop_s']:.1f} %", flush=True)
    summary = summarise(results)
    print_table(summary, {n: VARIANTS[n]["what"] for n in names})
    prof = profile(bench) if args.profile else None
    if prof:
        print("\nwhere the baseline's process spends its time (perf samples, % of all; * = inside LIGGGHTS' Other):")
        for g, pct, other in prof:
            print(f"  {'*' if other else ' '} {pct:5.1f} %  {g}")
        print(f"    {sum(p for _, p, o in prof if o):5.1f} %  in Other, against Other's "
              f"{summary['base']['share']['other'][0]:.1f} % of the timed loop")
    print(f"\n{time.perf_counter() - t0:.0f} s in all; load average now {os.getloadavg()[0]:.2f}")
    (work / "dem_throughput.json").write_text(json.dumps({"summary": summary, "runs": results, "profile": prof},
                                                         indent=1) + "\n")
    if not args.out:
        shutil.rmtree(work)


if __name__ == "__main__":
    main()
