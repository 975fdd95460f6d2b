"""The plate validation's case sections ([plate]: the plate on its two line supports and its FE
meshes; [bulk]: the monodisperse bed and how it is held) and the rules that tie their keys together."""
from __future__ import annotations

from ...case.schema import Key, Section
from ...case.sections import MAX_MODULUS, SEED_DOC, check_seed, check_windows
from ...errors import CaseError


PLATE = Section("Flat plate on two line supports at x = 0 and x = length (the seed's section 3).", {
    "length": Key(float, "span between the line supports", unit="m", gt=0.0, max=100.0),
    "width": Key(float, "plate width (free edges)", unit="m", gt=0.0, max=100.0),
    "thickness": Key(float, "plate thickness", unit="m", gt=0.0, max=1.0),  # a plate test's, not a slab's
    "youngs_modulus": Key(float, "Young's modulus of the plate", unit="Pa", gt=0.0, max=MAX_MODULUS),
    "poisson_ratio": Key(float, "Poisson's ratio (0 makes the closed form exact beam theory)",
                         min=0.0, max=0.49),
    "element_size": Key(float, "target FE element edge length", unit="m", gt=0.0, max=100.0),  # the plate's side
    "cell_types": Key(list, "FE element types to run", item=str,
                      default=["triangle6", "quad9"], choices=("triangle6", "quad9")),
})

BULK = Section("The bulk material (monodisperse spheres).", {
    "radius": Key(float, "particle radius", unit="m", gt=0.0, max=1.0),
    "density": Key(float, "particle (solid) density", unit="kg/m^3", gt=0.0, max=30000.0),
    "youngs_modulus": Key(float, "particle Young's modulus (DEM-reduced)", unit="Pa", gt=0.0, max=MAX_MODULUS),
    "poisson_ratio": Key(float, "particle Poisson's ratio", min=0.0, max=0.49),
    "restitution": Key(float, "coefficient of restitution", gt=0.0, max=1.0),
    "friction": Key(float, "particle-particle and particle-belt sliding friction", min=0.0, max=2.0),
    "container": Key(str, "how the bed is held: 'periodic' in x and y (no walls: a statistically uniform "
                     "bed, as an area load needs) or 'walls' (four frictional side walls)", default="periodic",
                     choices=("periodic", "walls")),
    "wall_friction": Key(float, "friction against the containing side walls", default=0.0,
                         min=0.0, max=2.0),
    "fill_height": Key(float, "height of the region the particles are poured from", unit="m", gt=0.0,
                       max=10.0),  # a bed of metres: a silo, not a plate test
    "fill_fraction": Key(float, "solid volume fraction of that region at insertion",
                         gt=0.0, max=0.5),
    "seed": Key(int, SEED_DOC, default=15485863, min=10001),
})


def check(path, c):
    """Rules that tie this scene's keys together (the schema checks keys one at a time)."""
    check_seed(path, "bulk.seed", c["bulk"]["seed"])
    check_windows(path, c["dem"])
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
    r = c["bulk"]["radius"]
    if 2 * r > min(p["length"], p["width"]) / 4:
        raise CaseError(path, "bulk.radius", r,
                        f"at most 1/8 of the smaller plate side ({min(p['length'], p['width']) / 8:g} m)",
                        f"value {r!r} m too large for the plate")

