"""Runs a case: validate, check engines, dispatch to the scene, keep results on failure."""
from __future__ import annotations

import platform
import shutil
import time
import traceback
from pathlib import Path

from .case import load_case
from .errors import CaseError, EngineError, UserError
from .results import write_summary

RAYLEIGH_LIMIT = 0.2  # dt / Rayleigh time above which Hertzian DEM is not trusted


def preflight(case: dict) -> list[str]:
    """Checks that need no engine run: time step, binaries. Returns report lines."""
    from adapters.liggghts_process import find_executable
    from adapters.liggghts_scripts import rayleigh_time

    p, d = case.get("particles") or case["bulk"], case["dem"]
    t_r = rayleigh_time(p["radius"], p["density"], p["youngs_modulus"], p["poisson_ratio"])
    frac = d["timestep"] / t_r
    if frac > RAYLEIGH_LIMIT:
        raise CaseError(case["_path"], "dem.timestep", d["timestep"],
                        f"at most {RAYLEIGH_LIMIT:g} x the Rayleigh time {t_r:.3g} s, i.e. "
                        f"<= {RAYLEIGH_LIMIT * t_r:.3g} s, for these particles",
                        f"value {d['timestep']:g} s = {100 * frac:.0f} % of the Rayleigh time")
    if find_executable(d["executable"]) is None:
        raise EngineError("LIGGGHTS", f"the binary '{d['executable']}' (dem.executable in "
                          f"{case['_path']}) was not found. Install it with 'apt-get install liggghts' "
                          "(./setup.sh does), or set dem.executable to the path of a LIGGGHTS 3.8 binary.")
    if d["ranks"] > 1 and shutil.which("mpirun") is None:
        raise EngineError("LIGGGHTS", f"dem.ranks = {d['ranks']} in {case['_path']} needs mpirun "
                          "(Debian package openmpi-bin); install it or set dem.ranks = 1.")
    return [f"time step {d['timestep']:.3g} s = {100 * frac:.1f} % of the Rayleigh time {t_r:.3g} s"]


def engine_versions() -> dict:
    from adapters.liggghts_process import liggghts_version

    out = {"python": platform.python_version(), "liggghts": liggghts_version()}
    try:
        from adapters.dolfinx_compat import VERSION_STRING

        out["dolfinx"] = VERSION_STRING
    except ImportError:
        out["dolfinx"] = None
    try:
        out["os"] = " ".join(platform.freedesktop_os_release().get(k, "") for k in ("NAME", "VERSION_ID"))
    except (OSError, AttributeError):
        out["os"] = platform.platform()
    return out


def run_case(case_dir: Path, out: Path | None = None, quiet: bool = False) -> dict:
    case = load_case(case_dir)
    checks = preflight(case)
    out = Path(out) if out else Path(case_dir) / "results"
    out.mkdir(parents=True, exist_ok=True)
    shutil.copy(case["_path"], out / "case.toml")
    summary = {"case": case["case"]["name"], "kind": case["case"]["kind"], "status": "running",
               "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "engines": engine_versions(),
               "checks": checks, "_out": str(out)}
    write_summary(out, summary)
    from .scenes import SCENES

    try:
        SCENES[case["case"]["kind"]](case, out, summary, quiet=quiet)
        summary["status"] = "done"
    except (UserError, EngineError) as exc:
        summary["status"] = "failed"
        summary["error"] = str(exc)
        write_summary(out, summary)
        raise
    except Exception as exc:  # a bug: keep the results and the traceback for the report
        summary["status"] = "crashed"
        summary["error"] = "".join(traceback.format_exception(exc))
        write_summary(out, summary)
        raise
    write_summary(out, summary)
    return summary
