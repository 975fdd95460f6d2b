"""The load the belt carries: the pour topped up to the case's load once the belt runs.

The pour is a set-up, not the load: the bed falls into the trough between skirt boards, and when
the skirts drop at the belt start it slumps to the angle the running bulk keeps; what goes over
the edges then is the set-up's spill, not the running belt's (an overloaded running belt spills
from 1.1 x its DIN 22101 capacity on the seed's scene, docs/stability.md map 7). So once the belt
runs, the particles missing are poured again over the bed (the scene's fill region, free space
only) and given a fall to land, up to ``PASSES`` times, until the belt carries the asked load to
``CARRIED`` or a pass adds nothing that stays (the belt holds no more of this bulk). The loop then
judges only the running belt's spill (coupler/coupling/lost.py), and the run reports the load
actually carried (``summary.json`` ``load_carried``).
"""
from __future__ import annotations

import math

from adapters.interfaces import G

from ...coupling import lost

CARRIED = 0.99  # the load is the case's when this fraction of its particles is on the belt
PASSES = 3  # top-ups at most: each a fall of the fill region's height and its settling


def fall_time(scene) -> float:
    """Twice the fall time from the top of the scene's fill region to the belt, s."""
    z = scene.fill_region[2]
    return 2.0 * math.sqrt(2.0 * max(z[1], 0.0) / G)


def on_belt(dem, facets, radius: float) -> int:
    """Particles on the belt now: in the domain and not beyond its edges."""
    c = lost.count(dem.particles("load_count"), facets, dem.atoms, radius)
    return c["particles"] - c["outside_width"]


def top_up(dem, scene, facets, asked: int, radius: float, say=None) -> tuple[int, dict]:
    """(particles on the belt, the record) after topping the running belt's bed up to ``asked``."""
    now = on_belt(dem, facets, radius)
    first = now
    passes = []
    t = fall_time(scene)
    while now < CARRIED * asked and len(passes) < PASSES:
        added = dem.pour_more(asked - now, t, label="top up")
        after = on_belt(dem, facets, radius)
        passes.append({"poured": int(added), "on_belt_after": int(after), "seconds": t})
        if say:
            say(f"top-up {len(passes)}: {added} particles poured over the running belt's bed, {after} of {asked} "
                "on it now")
        gained, now = after - now, after
        if gained <= 0.1 * max(added, 1):  # the belt holds no more of this bulk
            break
    return now, {"asked_particles": int(asked), "on_belt_after_start": int(first), "on_belt": int(now),
                 "fraction": now / max(asked, 1), "top_ups": passes}


def describe(record: dict, cross_section: float) -> str | None:
    """A warning when the belt carries less than CARRIED of the asked load, else None."""
    f = record["fraction"]
    if f >= CARRIED:
        return None
    return (f"the running belt carries {100 * f:.1f} % of the asked load ({record['on_belt']} of "
            f"{record['asked_particles']} particles, {f * cross_section:.4g} of bulk.cross_section = "
            f"{cross_section:g} m2) after {len(record['top_ups'])} top-up(s): the rest went over its edges as the bed "
            "settled into the running trough, or found no room in the pour; the loads are those of the load carried")
