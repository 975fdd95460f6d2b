"""Case files: `CASE_DIR/case.toml`, typed and validated before any engine starts.

All quantities are SI (m, s, kg, N, Pa); each key's unit is in its description
(`coupler keys` prints them all).
"""
from __future__ import annotations

import tomllib
from pathlib import Path

from .errors import CaseError
from .schema import Key, Section, validate

KINDS = ("plate_validation",)

CASE = Section("What the case is.", {
    "name": Key(str, "case name, used in summary.json"),
    "kind": Key(str, "which scene to build", choices=KINDS),
    "description": Key(str, "one line for humans", default=""),
})

PLATE = Section("Flat plate on two line supports at x = 0 and x = length (the seed's section 3).", {
    "length": Key(float, "span between the line supports", unit="m", gt=0.0, max=100.0),
    "width": Key(float, "plate width (free edges)", unit="m", gt=0.0, max=100.0),
    "thickness": Key(float, "plate thickness", unit="m", gt=0.0),
    "youngs_modulus": Key(float, "Young's modulus of the plate", unit="Pa", gt=0.0),
    "poisson_ratio": Key(float, "Poisson's ratio (0 makes the closed form exact beam theory)",
                         min=0.0, max=0.49),
    "element_size": Key(float, "target FE element edge length", unit="m", gt=0.0),
    "cell_types": Key(list, "FE element types to run", item=str,
                      default=["triangle6", "quad9"], choices=("triangle6", "quad9")),
})

PARTICLES = Section("The bulk material (monodisperse spheres).", {
    "radius": Key(float, "particle radius", unit="m", gt=0.0, max=1.0),
    "density": Key(float, "particle (solid) density", unit="kg/m^3", gt=0.0, max=30000.0),
    "youngs_modulus": Key(float, "particle Young's modulus (DEM-reduced)", unit="Pa", gt=0.0),
    "poisson_ratio": Key(float, "particle Poisson's ratio", min=0.0, max=0.49),
    "restitution": Key(float, "coefficient of restitution", gt=0.0, max=1.0),
    "friction": Key(float, "particle-particle and particle-belt sliding friction", min=0.0, max=2.0),
    "container": Key(str, "how the bed is held: 'periodic' in x and y (no walls: a statistically uniform "
                     "bed, as an area load needs) or 'walls' (four frictional side walls)", default="periodic",
                     choices=("periodic", "walls")),
    "wall_friction": Key(float, "friction against the containing side walls", default=0.0,
                         min=0.0, max=2.0),
    "fill_height": Key(float, "height of the region the particles are poured from", unit="m", gt=0.0),
    "fill_fraction": Key(float, "solid volume fraction of that region at insertion",
                         gt=0.0, max=0.5),
    "seed": Key(int, "random seed of the insertion (a prime > 10000)", default=15485863, min=10001),
})

DEM = Section("LIGGGHTS run control.", {
    "timestep": Key(float, "DEM time step; must stay below 20 % of the Rayleigh time", unit="s", gt=0.0),
    "settle_time": Key(float, "time to let the poured bed settle before any averaging", unit="s", gt=0.0),
    "relax_time": Key(float, "time after each mesh swap before forces are sampled", unit="s",
                      default=0.01, min=0.0),
    "average_time": Key(float, "length of the force-averaging window", unit="s", gt=0.0),
    "sample_interval": Key(float, "time between force samples inside the window", unit="s", gt=0.0),
    "ranks": Key(int, "MPI ranks of the LIGGGHTS run (1 = serial)", default=1, min=1, max=256),
    "executable": Key(str, "LIGGGHTS binary (name on PATH or path)", default="liggghts"),
    "extra_commands": Key(list, "raw LIGGGHTS commands appended to the scene set-up (expert use)",
                          item=str, default=[]),
    "max_jump": Key(float, "largest mesh displacement per swap, as a fraction of the particle radius",
                    default=0.1, gt=0.0, max=0.5),
})

TRANSFER = Section("How DEM facet forces become FE nodal forces.", {
    "method": Key(str, "load transfer method", default="paper",
                  choices=("paper", "consistent", "contact")),
    "compare": Key(list, "further methods whose FE deflection is reported side by side", item=str,
                   default=[], choices=("paper", "consistent", "contact")),
    "split": Key(str, "STL facets per element: coarse (seed: quad 2, triangle 1) or fine (quad 8, tri 4)",
                 default="coarse", choices=("coarse", "fine")),
})

COUPLING = Section("The two-way iteration.", {
    "max_iterations": Key(int, "coupling iterations (1 = one-way: rigid belt, loads, deflection once)",
                          default=2, min=1, max=200),
    "tolerance_displacement": Key(float, "convergence: max change of deflection between iterations, "
                                  "relative to the max deflection", default=0.01, gt=0.0),
    "tolerance_load": Key(float, "convergence: change of total load between iterations, relative",
                          default=0.01, gt=0.0),
    "relaxation": Key(str, "displacement update: constant under-relaxation or Aitken",
                      default="aitken", choices=("constant", "aitken")),
    "relaxation_factor": Key(float, "constant factor, or Aitken's first factor", default=0.7,
                             gt=0.0, max=1.0),
})

OUTPUT = Section("What is written besides summary.json.", {
    "vtk": Key(bool, "write belt displacement for ParaView", default=True),
    "plots": Key(bool, "write PNG plots", default=True),
}, required=False)

SECTIONS = {
    "plate_validation": {"case": CASE, "plate": PLATE, "particles": PARTICLES, "dem": DEM,
                         "transfer": TRANSFER, "coupling": COUPLING, "output": OUTPUT},
}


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
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(path, "(syntax)", None, "valid TOML (https://toml.io)", f"a syntax error: {exc}")
    kind = (data.get("case") or {}).get("kind")
    if kind not in SECTIONS:
        raise CaseError(path, "case.kind", kind, "one of " + ", ".join(map(repr, KINDS)))
    case = validate(path, data, SECTIONS[kind])
    _check_consistency(path, case)
    case["_path"], case["_dir"] = str(path), str(Path(case_dir))
    return case


def _check_consistency(path, c):
    """Rules that tie keys together (the schema checks keys one at a time)."""
    if "plate" in c:
        p = c["plate"]
        if p["element_size"] > min(p["length"], p["width"]):
            raise CaseError(path, "plate.element_size", p["element_size"],
                            f"at most the smaller plate side, {min(p['length'], p['width']):g} m",
                            f"value {p['element_size']!r} m larger than the plate")
        if p["thickness"] > 0.2 * min(p["length"], p["width"]):
            raise CaseError(path, "plate.thickness", p["thickness"],
                            "a plate: at most 1/5 of the smaller side", "a value too thick for a plate")
        if not p["cell_types"]:
            raise CaseError(path, "plate.cell_types", [], "a non-empty list of 'triangle6', 'quad9'")
        r = c["particles"]["radius"]
        if 2 * r > min(p["length"], p["width"]) / 4:
            raise CaseError(path, "particles.radius", r,
                            f"at most 1/8 of the smaller plate side ({min(p['length'], p['width']) / 8:g} m)",
                            f"value {r!r} m too large for the plate")
    d = c["dem"]
    if d["sample_interval"] > d["average_time"]:
        raise CaseError(path, "dem.sample_interval", d["sample_interval"],
                        f"at most dem.average_time = {d['average_time']:g} s")
    if d["sample_interval"] < d["timestep"]:
        raise CaseError(path, "dem.sample_interval", d["sample_interval"],
                        f"at least dem.timestep = {d['timestep']:g} s")
