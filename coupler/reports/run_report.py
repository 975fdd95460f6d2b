"""The end of every run, whatever its status: rendered pictures (when the run wrote its
3D files), the scene's charts from summary.json (Scene.charts), report.html.

Called by coupler/run/runner.py after the final summary.json is written. It never raises:
a report that cannot be built is a warning line (on stderr and in summary.json), never
the error of the run; the run's own error, if any, stays the one the user sees.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

from . import results
from .results import write_summary

# A multi-bed run's beds show one bed's pictures (coupler/run/beds.py): the parent names a claim
# file here, the first bed done takes it and renders, the others skip the render (3-6 s each, on
# the slower bed's path to the answer).
RENDER_CLAIM_ENV = "COUPLER_RENDER_CLAIM"
RENDER_TIMEOUT_S = 180  # the quick cases render in 2-10 s on 2 busy cores
# Window classes tried in turn where there is no display: EGL (Mesa's software
# rasteriser), then OSMesa.
HEADLESS_WINDOWS = ("vtkEGLRenderWindow", "vtkOSOpenGLRenderWindow")


def render_pictures(out: Path) -> tuple[list[str], float, str | None]:
    """Run coupler.reports.render in a process of its own; returns (files, seconds, why not)."""
    root = Path(__file__).resolve().parents[2]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(root), os.environ.get("PYTHONPATH")])))
    tries = [None] if os.environ.get("DISPLAY") else HEADLESS_WINDOWS
    why = None
    t0 = time.perf_counter()
    for window in tries:
        if window:
            env["VTK_DEFAULT_OPENGL_WINDOW"] = window
        try:
            res = subprocess.run([sys.executable, "-m", "coupler.reports.render", str(out)], capture_output=True,
                                 text=True, env=env, timeout=RENDER_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            return [], time.perf_counter() - t0, f"rendering took longer than {RENDER_TIMEOUT_S} s"
        if res.returncode == 0:
            return json.loads(res.stdout.strip().splitlines()[-1])["files"], time.perf_counter() - t0, None
        tail = (res.stderr.strip().splitlines() or [f"exit code {res.returncode}"])[-1]
        why = f"rendering failed ({window or 'display'}): {tail}"
        if res.returncode == 3:  # no usable VTK: another window class will not help
            break
    return [], time.perf_counter() - t0, why


def claim_render(out: Path, summary: dict) -> str | None:
    """Whether this run renders its scene: None if it does (no claim asked for, or it took the
    claim), else the run that took it. Only a run that ended well takes the claim."""
    claim = os.environ.get(RENDER_CLAIM_ENV)
    if not claim:
        return None
    if summary.get("status") != "done":
        return "a run that ended well"
    try:
        fd = os.open(claim, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
    except FileExistsError:
        try:
            return Path(claim).read_text(encoding="utf-8").strip() or "another bed"
        except OSError:
            return "another bed"
    except OSError:  # the claim's folder is gone: render, as a run alone would
        return None
    with os.fdopen(fd, "w", encoding="utf-8") as fh:
        fh.write(str(out))
    return None


def _has_3d_files(out: Path) -> bool:
    return (out / "belt.xdmf").exists() or any(out.glob("belt_*.xdmf"))


def charts(out: Path, summary: dict) -> list[Path]:
    """The scene's charts (Scene.charts) from the summary the run wrote, through the one writer."""
    from ..scenes import registry

    scene = registry().get(summary.get("kind"))
    if scene is None or scene.charts is None:
        return []
    return results.write(out, scene.charts(json.loads((Path(out) / "summary.json").read_text())))


def finish(out: Path, summary: dict, quiet: bool = False) -> list[str]:
    """Pictures and report.html for the run in ``out``; returns the warnings it raised."""
    from .report_html import failure_page, write_report

    out = Path(out)
    warnings = []
    info = {}
    steps = []
    taken = claim_render(out, summary) if _has_3d_files(out) else None
    if taken:
        info["render"] = f"not rendered: the multi-bed run shows the pictures of {taken}"
    elif _has_3d_files(out):
        steps.append(("pictures", lambda: render_pictures(out)))
    steps.append(("charts", lambda: charts(out, summary)))
    for name, step in steps:
        try:
            got = step()
            if name == "pictures":
                files, seconds, why = got
                info["render_s"] = round(seconds, 2)
                if why:
                    warnings.append(f"no rendered scene: {why}")
        except Exception as exc:  # noqa: BLE001 - a picture must never fail the run
            warnings.append(f"{name} not made: {type(exc).__name__}: {exc}")
    summary.setdefault("warnings", [])
    summary["warnings"] += [f"report: {w}" for w in warnings]
    summary["report"] = info
    try:
        write_summary(out, summary)  # the report shows its own warnings too
        t0 = time.perf_counter()
        path = write_report(out)
        info.update({"file": path.name, "bytes": path.stat().st_size, "seconds": round(time.perf_counter() - t0, 2)})
        write_summary(out, summary)
    except Exception as exc:  # noqa: BLE001
        warnings.append(f"report.html not written: {type(exc).__name__}: {exc}")
        summary["warnings"].append(f"report: {warnings[-1]}")
        try:
            failure_page(out, f"{type(exc).__name__}: {exc}")
            write_summary(out, summary)
        except OSError:  # the disk that stopped the run may be full still
            pass
    for w in warnings:
        print(f"warning: report: {w}", file=sys.stderr)
    if not quiet and not warnings:
        print(f"report: {out / 'report.html'}")
    return warnings
