"""What a run's summary.json starts from, the same for one run (runner.py) and for a multi-bed
run (beds.py): the engines' versions, the pre-flight lines that are warnings of the run, and
the summary an earlier run left in the folder."""
from __future__ import annotations

import json
import platform
from pathlib import Path

from adapters import registry

from ..case.data import derived

WARNING = "WARNING: "  # a pre-flight line that is also a warning of the run


def engine_versions(case: dict) -> dict:
    d = case["dem"]
    out = {"python": platform.python_version(), **registry.versions(d["engine"], derived(case).executable)}
    try:
        out["os"] = " ".join(platform.freedesktop_os_release().get(k, "") for k in ("NAME", "VERSION_ID"))
    except (OSError, AttributeError):
        out["os"] = platform.platform()
    return out


def previous_summary(out) -> dict:
    try:
        return json.loads((Path(out) / "summary.json").read_text())
    except (OSError, ValueError):
        return {}
