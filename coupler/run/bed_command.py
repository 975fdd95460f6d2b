"""``coupler beds``: what the bed library (coupler/run/bed_library.py) holds, and clearing it.

    coupler beds [list] [--root DIR] [--family KEY] [--seed N]   one line per entry, the total, the limit
    coupler beds clear [--root DIR] [--family KEY] [--seed N]    remove every entry, or those named

ROOT: --root, else COUPLER_BED_CACHE, else ``$XDG_CACHE_HOME/coupler/beds``. The limit shown is
COUPLER_BED_CACHE_LIMIT's, else the default: a case's dem.bed_cache_limit holds in its own run.
"""
from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

from .. import __version__
from ..errors import UserError
from . import bed_library as bl

USAGE = """\
  coupler beds [list] [--root DIR] [--family KEY] [--seed N]   list the entries, their sizes and what made them
  coupler beds clear [--root DIR] [--family KEY] [--seed N]    remove the entries (all, or those of KEY / N)
"""
MB = 1e6  # B


def _parser():
    p = argparse.ArgumentParser(prog="coupler beds", usage=USAGE, add_help=True)
    p.add_argument("action", nargs="?", choices=("list", "clear"), default="list")
    p.add_argument("--root", metavar="DIR",
                   help=f"the library's folder (default: {bl.ENV}, else ~/.cache/coupler/beds)")
    p.add_argument("--family", metavar="KEY", help="only this family (its key as listed, or its first characters)")
    p.add_argument("--seed", type=int, metavar="N", help="only the entries of this seed")
    return p


def main(argv) -> int:
    a = _parser().parse_args(argv)
    root = Path(a.root).expanduser().absolute() if a.root else bl.default_root()
    if root is None:
        print(f"the bed library is off ({bl.ENV}=off): no folder to {a.action}; name one with --root DIR")
        return 0
    if root.exists() and not root.is_dir():
        raise UserError(f"the bed library {root} is a file, not a folder: give the library's folder (--root DIR or "
                        f"{bl.ENV})")
    held = bl.scan(root) if root.is_dir() else []
    family = None if a.family is None else _family(a.family, held, root)
    chosen = [h for h in held if family in (None, h.folder.parent.name)
              and (a.seed is None or h.folder.name == f"seed-{a.seed}")]
    return _clear(root, chosen) if a.action == "clear" else _list(root, chosen, held, bl.resolve_limit(None))


def _family(given: str, held, root) -> str:
    """The family key ``given`` names: itself, or the one family it starts."""
    families = sorted({h.folder.parent.name for h in held})
    if given in families:
        return given
    starting = [f for f in families if f.startswith(given)]
    if len(starting) > 1:
        raise UserError(f"--family {given!r} starts {len(starting)} families of the bed library {root} "
                        f"({', '.join(starting)}): give more of the key")
    return starting[0] if starting else given


def _list(root, chosen, held, limit) -> int:
    for h in chosen:
        print(_line(h))
    total = sum(h.bytes for h in held)
    some = f"{len(chosen)} of {len(held)} entries" if len(chosen) != len(held) else f"{len(held)} entries"
    print(f"{some}, {sum(h.bytes for h in chosen) / MB:.1f} MB; the library holds {total / MB:.1f} MB of its limit "
          f"{limit / MB:g} MB ({bl.LIMIT_ENV if os.environ.get(bl.LIMIT_ENV, '').strip() else 'the default'}; "
          f"a case's dem.bed_cache_limit holds in its own run), in {root}")
    return 0


def _clear(root, chosen) -> int:
    freed = 0
    for h in chosen:
        if bl.remove(h.folder):
            freed += h.bytes
            print(f"removed {h.name} ({h.bytes / MB:.2f} MB)")
    for family in {h.folder.parent for h in chosen}:  # emptied families go too
        try:
            family.rmdir()
        except OSError:  # still holds entries, or a run is writing one
            pass
    print(f"freed {freed} B ({freed / MB:.1f} MB) in {root}" if chosen else f"no entry to remove in {root}")
    return 0


def _line(h) -> str:
    """One entry: name, size, made, last used, how, particles, versions, and what keyed it."""
    used = time.strftime("%Y-%m-%d %H:%M", time.localtime(h.used))
    head = f"{h.name}  {h.bytes / MB:.2f} MB"
    m = h.meta
    if m is None:
        return f"{head}  used {used}  (bed.json does not read: damaged, a miss for every run)"
    made = str(m.get("date", "?"))[:16].replace("T", " ")
    version = m.get("coupler_version")
    stale = "" if version == __version__ else "  (another coupler version: a miss)"
    return (f"{head}  made {made}  used {used}  {m.get('made_by', '?')}  {m.get('particles', '?')} particles  "
            f"{m.get('engine_version') or 'engine version ?'}  coupler {version or '?'}  {_keyed(m)}{stale}")


def _keyed(meta) -> str:
    """A few of the facts that keyed the entry (its description), and the case that made it."""
    def part(d, key):
        return d.get(key) if isinstance(d, dict) and isinstance(d.get(key), dict) else {}

    w = part(meta, "what")
    sc = part(w, "scene")
    facts = [(label, value * scale, unit) for label, value, scale, unit in (
        ("r", part(sc, "material").get("radius"), 1e3, "mm"), ("dt", sc.get("timestep"), 1.0, "s"),
        ("settle", w.get("settle_time_s"), 1.0, "s"), ("belt", w.get("belt_speed_m_s"), 1.0, "m/s"),
        ("wall facets", part(w, "wall").get("facets"), 1, "")) if isinstance(value, (int, float))]
    text = ", ".join([str(w.get("stage", "?")), *(f"{label} {v:g} {unit}".rstrip() for label, v, unit in facts)])
    return f"{meta.get('case', '?')}: {text}"
