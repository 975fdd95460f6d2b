"""Case files: `CASE_DIR/case.toml`, typed and validated before any engine starts.

All quantities are SI (m, s, kg, N, Pa); each key's unit is in its description
(`coupler keys` prints them all).
"""
from __future__ import annotations

import tomllib
from pathlib import Path

from .errors import CaseError
from .scenes import registry
from .schema import validate
from .sections import case_section


def case_file(case_dir) -> Path:
    return Path(case_dir) / "case.toml"


def load_case(case_dir) -> dict:
    """Read and validate CASE_DIR/case.toml; returns {section: {key: value}} plus '_path'/'_dir'."""
    path = case_file(case_dir)
    if not Path(case_dir).is_dir():
        raise CaseError(case_dir, "CASE_DIR", str(case_dir), "a folder holding case.toml",
                        "no such folder")
    if not path.is_file():
        raise CaseError(path, "case.toml", None, "a TOML file named case.toml in the case folder",
                        "no such file")
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise CaseError(path, "(encoding)", None, "a UTF-8 text file (TOML is UTF-8; save it as UTF-8)",
                        f"a byte that is not UTF-8 at position {exc.start}") from None
    except OSError as exc:
        raise CaseError(path, "case.toml", None, "a readable file", f"no read access ({exc.strerror})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(path, "(syntax)", None, "valid TOML (https://toml.io)", f"a syntax error: {exc}") from None
    scenes = registry()
    if not isinstance(data.get("case", {}), dict):
        raise CaseError(path, "case", data["case"], "a table [case] with name and kind",
                        "a value instead of a table")
    kind = (data.get("case") or {}).get("kind")
    if not isinstance(kind, str) or kind not in scenes:
        raise CaseError(path, "case.kind", kind, "one of " + ", ".join(map(repr, scenes)))
    case = validate(path, data, sections(kind))
    if scenes[kind].check:
        scenes[kind].check(path, case)
    _check_dem(path, case)
    case["_path"], case["_dir"] = str(path), str(Path(case_dir))
    return case


def sections(kind: str) -> dict:
    """All sections of a case of `kind`: [case] first, then the scene's own."""
    scenes = registry()
    return {"case": case_section(scenes), **scenes[kind].sections}


def _check_dem(path, c):
    """Rules on the shared [dem] section that tie keys together."""
    d = c["dem"]
    if d["sample_interval"] > d["average_time"]:
        raise CaseError(path, "dem.sample_interval", d["sample_interval"],
                        f"at most dem.average_time = {d['average_time']:g} s")
    if d["sample_interval"] < d["timestep"]:
        raise CaseError(path, "dem.sample_interval", d["sample_interval"],
                        f"at least dem.timestep = {d['timestep']:g} s")
