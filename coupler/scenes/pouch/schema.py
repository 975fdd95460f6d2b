"""The pouch conveyor's case sections and the rules that tie their keys together.

[belt] the belt's own properties (its section from [belt_section], as every scene's); [pouch] the
hanging cross-section, the stations and the edge rollers; [bulk] the particle keys and the bulk's
cross-section per metre of belt (what a designer knows: the flow over speed and bulk density).
"""
from __future__ import annotations

from dataclasses import replace

from ...case import belt_section
from ...case.schema import Key, Section
from ...case.sections import (MAX_ELEMENT, MAX_LAYER, MIN_LAYER, OUTPUT, TRANSFER, check_layer, check_seed,
                              check_windows)
from ...errors import CaseError
from ..pipe import schema as pipe_schema

LUMP_FACTOR = 3.0  # the opening between the edges at least 3 x the largest lump (the bulk must get in)

BELT = Section("The belt: width, thickness, self-weight, pre-tension and speed; its stiffness is [belt_section].", {
    **{k: v for k, v in pipe_schema.BELT.keys.items() if k != "width"},
    "width": Key(float, "belt width B (flat): the developed width that hangs between the two edges", unit="m",
                 gt=0.0, max=3.0),
    "tension": replace(pipe_schema.BELT.keys["tension"], doc="belt pre-tension T (take-up force): the membrane "
                       "prestress T / B along the belt"),
})

POUCH = Section("The pouch: the belt hung by its two edges from roller pairs at stations a pitch apart, the bulk "
                "in the pouch it forms; a periodic cell of `spans` spans.", {
    "spacing": Key(float, "edge spacing: how far apart the stations hold the two edges (less than belt.width: "
                   "the belt hangs between them; the bulk is poured through that opening)", unit="m", gt=0.0,
                   max=3.0),
    "pitch": Key(float, "station pitch a (stations at x = 0, a, ..., spans a)", unit="m", gt=0.0, max=10.0),
    "spans": Key(int, "spans in the periodic cell (the report's middle station is x = (spans // 2) a, so at "
                 "least 2)", default=2, min=2, max=24),
    "edge_support": Key(str, "how a station holds each edge: 'pinned' (the edge's bead between two inclined "
                        "rollers: held across and up, free to turn about the belt's axis) or 'clamped' (its "
                        "turn held too)", default="pinned", choices=("pinned", "clamped")),
    "roller_length": Key(float, "length along the belt over which a station's rollers hold an edge (centred on "
                         "the station; at most twice pouch.station_layer)", unit="m", default=0.1, gt=0.0, max=1.0),
    "roller_angle_deg": Key(float, "half-angle between the two rollers' normals of an edge's pair, about the "
                            "reference edge force's direction: the pair pushes within that cone (each roller's "
                            "force is reported; a negative one is a roller the edge would leave)", unit="degree",
                            default=45.0, min=5.0, max=85.0),
    "pressure_ratio": Key(float, "lateral pressure ratio K of the reference shape (the hanging belt's closed form "
                          "at the design fill: coupler/baselines/hanging_belt.py); the coupled run's pressure is "
                          "the DEM's", default=1.0, min=0.2, max=2.0),
    "element_size": Key(float, "FE element size along the belt in the spans", unit="m", gt=0.0, max=MAX_ELEMENT),
    "station_layer": Key(float, "length of the refined layer at each station (4 elements; at least half "
                         "pouch.element_size)", unit="m", min=MIN_LAYER, max=MAX_LAYER),
    "n_across": Key(int, "FE elements across the belt's width (equal arcs)", min=8, max=400),
})

BULK = Section("The bulk: monodisperse spheres, the pouch filled to a cross-section per metre of belt.", {
    **{k: v for k, v in pipe_schema.BULK.keys.items() if k != "fill_ratio"},
    "cross_section": Key(float, "the bulk's cross-section per metre of belt (flow / (speed x bulk density)); at "
                         "most what the pouch holds to its edges' level", unit="m^2", gt=0.0, max=2.0),
})

SECTIONS = {"belt": BELT, "pouch": POUCH, "belt_section": belt_section.SECTION, "bulk": BULK,
            "dem": pipe_schema.PIPE_DEM, "transfer": TRANSFER, "coupling": pipe_schema.PIPE_COUPLING, "output": OUTPUT}


def check(path, c):
    """Rules that tie this scene's keys together (the schema checks keys one at a time)."""
    b, p, m = c["belt"], c["pouch"], c["bulk"]
    check_seed(path, "bulk.seed", m["seed"])
    check_windows(path, c["dem"])
    belt_section.check(path, c["belt_section"], b)
    if p["spacing"] >= 0.95 * b["width"]:
        raise CaseError(path, "pouch.spacing", p["spacing"], f"less than 0.95 x belt.width ({0.95 * b['width']:.4g} m): "
                        "the belt must hang between its edges to form a pouch")
    if LUMP_FACTOR * 2 * m["radius"] > p["spacing"]:
        raise CaseError(path, "bulk.radius", m["radius"], f"at most pouch.spacing / {2 * LUMP_FACTOR:g} = "
                        f"{p['spacing'] / (2 * LUMP_FACTOR):.4g} m: the opening between the edges at least "
                        f"{LUMP_FACTOR:g} x the largest lump", "particles too large to be poured into the pouch")
    if p["element_size"] > p["pitch"] / 4:
        raise CaseError(path, "pouch.element_size", p["element_size"], f"at most a quarter of the pitch ({p['pitch'] / 4:g} m)")
    if 2 * p["station_layer"] >= p["pitch"]:
        raise CaseError(path, "pouch.station_layer", p["station_layer"], f"less than half the pitch ({p['pitch'] / 2:g} m)")
    check_layer(path, "pouch.station_layer", p["station_layer"], "pouch.element_size", p["element_size"])
    if p["roller_length"] > 2 * p["station_layer"]:
        raise CaseError(path, "pouch.roller_length", p["roller_length"], f"at most 2 x pouch.station_layer "
                        f"({2 * p['station_layer']:g} m): the edge is held inside the refined layers")
    if m["bulk_density"] >= m["density"]:
        raise CaseError(path, "bulk.bulk_density", m["bulk_density"], f"less than the particle density {m['density']:g} kg/m^3")
    from .dem import pass_time
    from .geometry import reference

    try:
        reference(c)
    except (ValueError, RuntimeError, ArithmeticError) as exc:  # overfilled, or no hanging shape to shoot
        raise CaseError(path, "bulk.cross_section", m["cross_section"], "at most what the pouch holds with its fill "
                        f"level at the edges (belt.width {b['width']:g} m hung {p['spacing']:g} m apart)",
                        f"an overfilled pouch ({exc})") from None
    d, tp = c["dem"], pass_time(c)
    if d["settle_time"] < (d["fill_passes"] + 1) * tp:
        raise CaseError(path, "dem.settle_time", d["settle_time"], f"at least (dem.fill_passes + 1) x {tp:.3g} s = "
                        f"{(d['fill_passes'] + 1) * tp:.3g} s: each pour falls into the pouch and settles before the "
                        "next, and the last one as long")
