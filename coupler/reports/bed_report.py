"""The top-level results of a multi-bed run (dem.beds = N, coupler/run/beds.py): summary.json,
the scene's own tables made again from the combined summary (Scene.bed_files), beds.csv and the
beds' other CSVs averaged, from the beds' own folders.

Every number of the sections the scene names (Scene.bed_outputs.combined) and the DEM counts is the
mean over the beds done; each value with a standard error gets the combined one of
coupler/statistics/bed_statistics.py, and summary['beds']['outputs'] the whole statistic (N, s,
window SE, SE, t intervals). What cannot be averaged comes from one bed and says so: the sections
the same in every bed (the FE model, the closed forms), a block of positions from the bed where its
number is least (the conveyor's membrane check). The convergence histories stay in the beds'
folders. With one bed done the run is reported as that bed (its files copied up, its error bars
its window's only); with none it fails with every bed's error.
"""
from __future__ import annotations

import csv
import shutil
from pathlib import Path

import numpy as np

from ..case.seeds import bed_seeds, seed_key
from ..statistics import bed_statistics
from ..errors import UserError
from . import outputs, results

# The run's own header (kept); the scene's sections combined and copied are its Scene.bed_outputs
HEADER = ("case", "kind", "status", "started", "engines", "checks", "fidelity", "_out", "beds", "error")
COMBINED_MEANING = ("the mean over {n} independent beds (only the insertion seed differs); 1 sigma of that mean: "
                    "SE = s / sqrt(N) from the scatter s between the beds, at least sqrt(mean(se_i^2) / N) from the "
                    "beds' own window errors se_i; intervals mean +- t SE, Student t with N - 1 degrees of freedom "
                    "(beds.outputs, coupler/statistics/bed_statistics.py)")


def get(tree, path: str):
    """The entry at a dotted path ('metrics.sag_mid_span_m', 'flexure_resistance.per_span_N.0'), or None."""
    for p in path.split("."):
        if isinstance(tree, dict):
            tree = tree.get(p)
        elif isinstance(tree, list) and p.isdigit() and int(p) < len(tree):
            tree = tree[int(p)]
        else:
            return None
    return tree


def _first_line(text) -> str | None:
    lines = (text or "").strip().splitlines()
    return (lines[-1] if "Traceback" in lines[0] else lines[0]) if lines else None


def write_combined(case: dict, out: Path, summary: dict, found: dict[int, dict]) -> dict:
    """Fill ``summary`` from the beds' summaries ``found`` {index: summary} and write the
    top-level files into ``out``; returns ``summary`` (status 'done')."""
    requested = max(summary.get("beds", {}).get("requested", 0), max(found, default=-1) + 1)
    sec, key = seed_key(case)
    seeds = bed_seeds(case[sec][key], requested)
    runs = []
    for i in range(requested):
        s = found.get(i, {})
        runs.append({"bed": i, "seed": seeds[i], "status": s.get("status", "not run"), "folder": f"beds/bed_{i}",
                     "error": None if s.get("status") == "done" else _first_line(s.get("error")),
                     "wall_time_s": (s.get("wall_time_s") or {}).get("total")})
    done = {i: found[i] for i in sorted(found) if found[i].get("status") == "done"}
    failed = [r for r in runs if r["status"] != "done"]
    beds = {"requested": requested, "combined": len(done), "done": sorted(done), "seeds": seeds, "runs": runs,
            "failed": failed, "ranks_each": _ranks(out, done)}
    if not done:
        raise UserError(f"none of the {requested} beds finished: " + "; ".join(
            f"bed {r['bed']} (seed {r['seed']}) {r['status']}" + (f": {r['error']}" if r["error"] else "")
            for r in failed) + f". Each bed's run and log are in {out / 'beds'}.")
    summary["warnings"] = _warnings(done) + [
        f"bed {r['bed']} (seed {r['seed']}) {r['status']}" + (f": {r['error']}" if r["error"] else "")
        + f"; its run is in {out / r['folder']}; the other beds count" for r in failed]
    if len(done) == 1:
        _one_bed(out, summary, beds, *next(iter(done.items())))
    else:
        _combine(out, summary, beds, [done[i] for i in sorted(done)])
        _write_files(case, out, summary, done)
    summary["status"] = "done"
    return summary


def _ranks(out: Path, done: dict) -> int | None:
    import tomllib

    for i in done:
        try:
            return tomllib.loads((out / "beds" / f"bed_{i}" / "case_used.toml").read_text())["dem"]["ranks"]
        except (OSError, ValueError, KeyError):
            continue
    return None


def _warnings(done: dict) -> list[str]:
    """Each distinct warning of the beds once, with the beds that gave it."""
    seen: dict[str, list[int]] = {}
    for i, s in done.items():
        for w in s.get("warnings") or []:
            seen.setdefault(w, []).append(i)
    return [w if len(b) == len(done) else f"(bed{'s' * (len(b) > 1)} {', '.join(map(str, b))}) {w}"
            for w, b in seen.items()]


def _one_bed(out: Path, summary: dict, beds: dict, index: int, s: dict) -> None:
    """Fewer than two beds done: the run is that bed, said so."""
    summary.update({k: v for k, v in s.items() if k not in HEADER and k != "warnings" and k != "report"})
    summary["beds"] = {**beds, "meaning": f"only bed {index} of {beds['requested']} finished: this run is that bed, "
                       "its error bars are its window's only (bed_scatter gives the measured scatter between beds)"}
    summary["warnings"].append(summary["beds"]["meaning"])
    for f in sorted((out / "beds" / f"bed_{index}").iterdir()):
        if f.is_file() and f.suffix in (".txt", ".csv", ".png"):
            shutil.copy(f, out / f.name)


def _bed_outputs(summaries: list[dict]):
    from ..scenes import BedOutputs, registry

    scene = registry().get(summaries[0].get("kind"))
    return (scene and scene.bed_outputs) or BedOutputs(combined=())


def _combine(out: Path, summary: dict, beds: dict, summaries: list[dict]) -> None:
    n = len(summaries)
    what = _bed_outputs(summaries)
    tops = {block.split(".")[0] for block, _ in what.least}  # a least block may be a section of its own
    trees = [{k: s.get(k) for k in (*what.combined, "dem", *tops)} for s in summaries]
    for t in trees:  # the DEM's counts, not its per-run timings
        t["dem"] = {k: v for k, v in (t["dem"] or {}).items() if not isinstance(v, (dict, list))}
    least = [(block, number, [(i, _pop(t, block)) for i, t in zip(beds["done"], trees)]) for block, number in what.least]
    means, outputs = bed_statistics.combine_tree(trees)
    summary.update(means)
    summary.update({k: summaries[0].get(k) for k in what.same_in_every_bed})
    for block, number, found in least:  # positions cannot be averaged: the bed where the number is least
        have = [(i, b) for i, b in found if b and get(b, number) is not None]
        if have:
            i, b = min(have, key=lambda ib: get(ib[1], number))
            _put(summary, block, {**b, "of_bed": i})
    if what.standard_errors:
        summary["standard_errors"] = {**what.standard_errors(summary), "meaning": COMBINED_MEANING.format(n=n)}
    summary["error_bars"] = f"{n} beds combined"
    for k in what.dropped:
        summary.pop(k, None)
    ended = sorted({s.get("ended_by") for s in summaries if s.get("ended_by")})
    iters = [s.get("iterations") for s in summaries if s.get("iterations") is not None]
    conv = [s.get("converged") for s in summaries]  # None: one-way, nothing to converge
    summary.update({"iterations": max(iters) if iters else None,
                    "converged": None if all(c is None for c in conv) else all(bool(c) for c in conv),
                    "ended_by": ended[0] if len(ended) == 1 else ", ".join(ended) or None})
    wt = [s.get("wall_time_s") or {} for s in summaries]
    # the work of all beds (they ran in parallel: 'total', the run's own wall time, is added by beds.run_beds)
    summary["wall_time_s"] = {k: sum(w.get(k) or 0.0 for w in wt) for k in ("dem", "fe")}
    summary["wall_time_s"]["beds_sum"] = sum(w.get("total") or 0.0 for w in wt)
    summary["beds"] = {**beds, "outputs": {p: c.as_dict() for p, c in outputs.items()},
                       "t68": outputs and next(iter(outputs.values())).t68,
                       "t95": outputs and next(iter(outputs.values())).t95,
                       "p68": bed_statistics.P68, "p95": bed_statistics.P95,
                       "meaning": COMBINED_MEANING.format(n=n) + "; every other number of the combined sections is "
                       "the mean over the beds; each bed's run, history and report are in its folder"}


def _pop(tree: dict, path: str):
    """Remove and return the entry at a dotted path of dicts (None where it is not)."""
    *up, last = path.split(".")
    node = get(tree, ".".join(up)) if up else tree
    return node.pop(last, None) if isinstance(node, dict) else None


def _put(tree: dict, path: str, value) -> None:
    *up, last = path.split(".")
    for p in up:
        tree = tree.setdefault(p, {})
    tree[last] = value


def _write_files(case: dict, out: Path, summary: dict, done: dict) -> None:
    from ..scenes import registry

    tables = registry()[case["case"]["kind"]].bed_files  # the scene's own tables, from the combined summary
    own = [*(tables(case, summary) if tables else []), _beds_csv(summary)]
    results.write(out, own)
    folders = [out / "beds" / f"bed_{i}" for i in done]
    # the other CSVs averaged column by column; not the scene's own tables (their numbers are the combined
    # summary's, to full precision, where the beds' CSVs hold 9 digits)
    made = {item.file for item in own}
    for f in sorted(folders[0].glob("*.csv")):
        if f.name not in made and all((d / f.name).is_file() for d in folders[1:]):
            mean_csv([d / f.name for d in folders], out / f.name)


def _beds_csv(summary: dict) -> outputs.Rows:
    """beds.csv, one row per bed: seed, status and every combined output with its window error."""
    b = summary["beds"]
    paths = list(b["outputs"])
    rows = []
    for r in b["runs"]:
        k = b["done"].index(r["bed"]) if r["bed"] in b["done"] else None
        cells = []
        for p in paths:
            o = b["outputs"][p]
            cells += ["", ""] if k is None else [f"{o['values'][k]:.9g}",
                                                 "" if o["window_ses"][k] is None else f"{o['window_ses'][k]:.9g}"]
        rows.append([r["bed"], r["seed"], r["status"], *cells])
    head = ["bed", "seed", "status", *[c for p in paths for c in (p, p + " (window se)")]]
    return outputs.Rows("beds.csv", head, rows)


def mean_csv(paths: list[Path], target: Path) -> Path | None:
    """The beds' copies of one CSV (same header and rows) averaged column by column; a column
    '<name>_se [unit]' holds the combined standard error of '<name> [unit]'. None when they differ."""
    from ..statistics.bed_statistics import combine_arrays, se_partner

    tables = []
    for p in paths:
        with open(p, newline="") as fh:
            rows = list(csv.reader(fh))
        tables.append((rows[0], np.array(rows[1:], float)))
    head = tables[0][0]
    if any(h != head or a.shape != tables[0][1].shape for h, a in tables):
        return None
    data = np.stack([a for _, a in tables])  # (beds, rows, columns)
    mean = data.mean(axis=0)
    name = [h.split(" [")[0] for h in head]
    for j, nm in enumerate(name):
        p = se_partner(nm)
        if p in name:
            mean[:, j] = combine_arrays(data[:, :, name.index(p)], data[:, :, j])[1]
    target = Path(target)
    results.write(target.parent, [outputs.Rows(target.name, head, [[f"{v:.9g}" for v in row] for row in mean])])
    return target


# --------------------------------------------------------------------------- text and CSV rows
def statistics_lines(beds: dict, display) -> list[str]:
    """The beds' block of a scene's text table: every output of ``display`` ((summary path, label, unit,
    factor, decimals) each) with its N, s, window SE, SE, intervals."""
    out = beds["outputs"]
    n = beds["combined"]
    L = [f"Independent beds: {n} combined of {beds['requested']} (insertion seeds "
         + ", ".join(str(beds["seeds"][i]) for i in beds["done"]) + "). value = mean over the beds; s = their "
         "standard deviation; window = sqrt(mean(se_i²)), the beds' own window errors; SE = max(s/√N, window/√N); "
         f"intervals value ± t SE, Student t with {n - 1} degree{'s' * (n > 2)} of freedom "
         f"(t = {beds['t68']:.3f} for 68.3 %, {beds['t95']:.3f} for 95 %)",
         f"{'output':<28}{'value':>12}{'s':>10}{'window':>10}{'SE':>10}{'68 % interval':>24}{'95 % interval':>24}"]
    for path, label, unit, f, d in display:
        o = out.get(path)
        if o is None:
            continue
        num = lambda v: "-" if v is None else f"{f * v:.{d}f}"  # noqa: E731
        iv = lambda i: "-" if i is None else f"{f * i[0]:.{d}f} .. {f * i[1]:.{d}f}"  # noqa: E731
        L.append(f"{label + ' [' + unit + ']':<28}{num(o['mean']):>12}{num(o['between_bed_sd']):>10}"
                 f"{num(o['within_window_se']):>10}{num(o['se']):>10}{iv(o['interval_68']):>24}"
                 f"{iv(o['interval_95']):>24}" + ("  (floor)" if o["se_floor_applied"] else ""))
    for r in beds["failed"]:
        L.append(f"bed {r['bed']} (seed {r['seed']}) {r['status']}, not combined" + (f": {r['error']}" if r["error"] else ""))
    return L


def statistics_csv_rows(beds: dict, prefix: str, keys) -> list[tuple[str, dict]]:
    """Rows (name, {key: value}) of a scene's CSV for the outputs '<prefix>.<key>'."""
    out = {k: beds["outputs"].get(f"{prefix}.{k}") or {} for k in keys}
    rows = [("between_bed_sd", {k: o.get("between_bed_sd") for k, o in out.items()}),
            ("within_window_se", {k: o.get("within_window_se") for k, o in out.items()})]
    for p in ("68", "95"):
        for j, side in enumerate(("low", "high")):
            rows.append((f"interval_{p}_{side}", {k: (o.get(f"interval_{p}") or [None, None])[j] for k, o in out.items()}))
    rows.append(("beds", {k: o.get("beds") for k, o in out.items()}))
    return rows
