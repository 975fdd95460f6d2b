"""Case files: `CASE_DIR/case.toml`, typed and validated before any engine starts.

All quantities are SI (m, s, kg, N, Pa); each key's unit is in its description
(`coupler keys` prints them all).
"""
from __future__ import annotations

import tomllib
from pathlib import Path

from .errors import CaseError
from .schema import Key, Section, validate

KINDS = ("plate_validation", "conveyor")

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

BELT = Section("Belt and idlers: a periodic cell of `spans` spans between three-roll idler stations.", {
    "width": Key(float, "belt width B", unit="m", gt=0.0, max=3.0),
    "pitch": Key(float, "idler pitch a", unit="m", gt=0.0, max=10.0),
    "spans": Key(int, "spans in the periodic cell (stations at x = 0, a, ..., spans*a)", default=2, min=1, max=6),
    "troughing_angle_deg": Key(float, "troughing angle lambda", unit="degree", min=0.0, max=60.0),
    "centre_roll": Key(float, "centre roll length l_M (wing rolls the same length)", unit="m", gt=0.0),
    "roll_gap": Key(float, "gap between centre and wing roll", unit="m", default=0.01, min=0.0),
    "thickness": Key(float, "belt thickness", unit="m", gt=0.0, max=0.1),
    "E_L": Key(float, "longitudinal Young's modulus (membrane stiffness / thickness)", unit="Pa", gt=0.0),
    "E_T": Key(float, "transverse Young's modulus", unit="Pa", gt=0.0),
    "G_LT": Key(float, "in-plane shear modulus", unit="Pa", gt=0.0),
    "G_13": Key(float, "transverse shear modulus, longitudinal", unit="Pa", gt=0.0),
    "G_23": Key(float, "transverse shear modulus, transverse", unit="Pa", gt=0.0),
    "nu_LT": Key(float, "major Poisson's ratio", min=0.0, max=0.49),
    "mass_per_area": Key(float, "belt mass per area (self-weight)", unit="kg/m^2", gt=0.0, max=200.0),
    "tension": Key(float, "belt pre-tension T (take-up force)", unit="N", gt=0.0),
    "speed": Key(float, "belt speed (surface velocity of the DEM wall)", unit="m/s", min=0.0, max=10.0),
    "element_size": Key(float, "FE element size in the middle of the spans", unit="m", gt=0.0),
    "idler_layer": Key(float, "length of the refined layer at each idler", unit="m", gt=0.0),
    "cell_type": Key(str, "FE element type", default="quad9", choices=("triangle6", "quad9")),
    "roll_support": Key(str, "belt on a roll: 'radial' (roll pushes along its radius only, belt free "
                        "along the roll axis) or 'fixed' (held along the axis too)", default="radial",
                        choices=("radial", "fixed")),
})

BULK = Section("The bulk material: monodisperse spheres filling the load cross-section.", {
    "radius": Key(float, "particle radius", unit="m", gt=0.0, max=0.2),
    "density": Key(float, "particle (solid) density", unit="kg/m^3", gt=0.0, max=30000.0),
    "bulk_density": Key(float, "bulk density the load cross-section is filled to", unit="kg/m^3", gt=0.0),
    "cross_section": Key(float, "load cross-section A (sets the particle count)", unit="m^2", gt=0.0),
    "youngs_modulus": Key(float, "particle Young's modulus (DEM-reduced)", unit="Pa", gt=0.0),
    "poisson_ratio": Key(float, "particle Poisson's ratio", min=0.0, max=0.49),
    "restitution": Key(float, "coefficient of restitution", gt=0.0, max=1.0),
    "friction": Key(float, "particle-particle sliding friction", min=0.0, max=2.0),
    "belt_friction": Key(float, "particle-belt sliding friction", min=0.0, max=2.0),
    "rolling_friction": Key(float, "rolling friction (model cdt); 0 = none", default=0.0, min=0.0, max=1.0),
    "fill_width": Key(float, "width of the region the particles are poured from", unit="m", gt=0.0),
    "seed": Key(int, "random seed of the insertion (a prime > 10000)", default=15485863, min=10001),
})

CONVEYOR_DEM = Section("LIGGGHTS run control.", {
    **{k: v for k, v in DEM.keys.items()},
    "accelerate_time": Key(float, "time with the belt moving before the first window", unit="s", gt=0.0),
    "lost_fraction_limit": Key(float, "stop when more than this fraction of the particles is behind the "
                               "belt or has left the domain", default=0.001, gt=0.0, max=0.5),
})

CONVEYOR_COUPLING = Section("The two-way iteration.", {
    **{k: v for k, v in COUPLING.keys.items()},
    "mode": Key(str, "two-way (iterate shape and loads) or one-way (rigid belt: loads, deflection once)",
                default="two-way", choices=("two-way", "one-way")),
})

SECTIONS = {
    "conveyor": {"case": CASE, "belt": BELT, "bulk": BULK, "dem": CONVEYOR_DEM, "transfer": TRANSFER,
                 "coupling": CONVEYOR_COUPLING, "output": OUTPUT},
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
    if "belt" in c:
        b, m = c["belt"], c["bulk"]
        if b["element_size"] > min(b["pitch"], b["width"]) / 4:
            raise CaseError(path, "belt.element_size", b["element_size"],
                            f"at most a quarter of pitch and width ({min(b['pitch'], b['width']) / 4:g} m)",
                            f"value {b['element_size']!r} m too coarse for the belt")
        if 2 * b["idler_layer"] >= b["pitch"]:
            raise CaseError(path, "belt.idler_layer", b["idler_layer"], f"less than half the pitch ({b['pitch'] / 2:g} m)")
        if b["centre_roll"] + 2 * b["roll_gap"] >= b["width"]:
            raise CaseError(path, "belt.centre_roll", b["centre_roll"], f"less than the belt width {b['width']:g} m")
        if m["bulk_density"] >= m["density"]:
            raise CaseError(path, "bulk.bulk_density", m["bulk_density"],
                            f"less than the particle density {m['density']:g} kg/m^3")
        if m["fill_width"] > b["width"]:
            raise CaseError(path, "bulk.fill_width", m["fill_width"], f"at most the belt width {b['width']:g} m")
    d = c["dem"]
    if d["sample_interval"] > d["average_time"]:
        raise CaseError(path, "dem.sample_interval", d["sample_interval"],
                        f"at most dem.average_time = {d['average_time']:g} s")
    if d["sample_interval"] < d["timestep"]:
        raise CaseError(path, "dem.sample_interval", d["sample_interval"],
                        f"at least dem.timestep = {d['timestep']:g} s")
