"""The conveyor's use of the bed library (coupler/run/bed_library.py): which bed a run
starts from, what describes it, and the re-mix that makes another seed's bed its own.

Stages: with the rigid start-up (coupling.startup = 'rigid') the entry is the bed poured,
settled and belt-started, taken from the restart the run writes anyway at the top of
coupling iteration 1 (no extra engine command: a first run's numbers are those it always
gave). With the coupled start-up the FE belt shapes the bed while it starts, so the entry
is the settled bed on the resting belt (skirts up), written by one restart after the
settle; the start-up then runs as always. The belt speed and dem.accelerate_time are in
the description of a belt-started bed only.

The re-mix (a run whose seed has no entry, dem.bed_library = 'remix'): the bed of another
seed is moved as a whole by a random fraction of the periodic length along the belt (the
undeformed wall is the same at every x: an exact symmetry, it puts the bed's particles at
new places over the idlers), then REMIX_KICKS random velocity kicks REMIX_INTERVAL apart
(each component normal with sd sqrt(g d), the speed of a fall through one particle
diameter d: the bed dilates and rearranges locally without throwing particles off the
belt), then REMIX_RELAX of relaxation before the loop's own steady-state test.

Measured (benchmarks/bed_library.py, docs/performance.md): such beds are NOT as good as
poured ones. With these kicks they no longer follow their parent, but their loads are
biased (load moved from the centre roll to the wings, sag -1.6 %, t = 2.3-2.7 on 4 of 7
outputs); with the shift alone (and a kick too small to change the bed) they keep half of
the parent's deviation. So the library's default is 'exact' (a rerun of the same seed
only); 'remix' stays for measuring another re-mix, and a run using it says so.
"""
from __future__ import annotations

import dataclasses
import hashlib
import math
import os
import shutil
from pathlib import Path

import numpy as np

from adapters.interfaces import G, DemCheckpoint

from ...case.data import derived
from ...case.sections import is_prime
from ...run.bed_library import ENV, OFF, BedLibrary, resolve_limit, resolve_root

BELT_STARTED, SETTLED = "belt-started", "settled"
REMIX_WARNING = ("this bed is a re-mixed copy of another seed's bed (dem.bed_library = 'remix'), measured NOT "
                 "equivalent to a poured one (biased loads; docs/performance.md, 'A bed made once'): use it to "
                 "measure re-mixing, not for answers")
REMIX_KICKS = 4
REMIX_INTERVAL = 0.025  # s between kicks
REMIX_RELAX = 0.1  # s after the last kick
REMIX_KICK = 0.25  # kick sd over sqrt(g d)
MAX_KICK_SEED = 890_000_000  # LIGGGHTS' Marsaglia generator takes seeds up to 9e8 ("Invalid seed for Marsaglia")
# The engine counters a restart needs; the counters of wall files and input blocks start again in a new run folder
_ENGINE_KEYS = ("step", "inserted", "atoms", "temporary_walls")
_DEM_SUMMARY = ("particles_inserted",)


def _plain(v):
    if isinstance(v, np.ndarray):
        return v.tolist()
    if dataclasses.is_dataclass(v):
        return {f.name: _plain(getattr(v, f.name)) for f in dataclasses.fields(v)}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, np.generic):
        return v.item()
    return v


def description(case, scene, wall, stage: str, engine_version) -> dict:
    """What determines the bed (without its seed): the DEM scene as the engine gets it (box,
    material, time step, pour, skirts, extra commands), the wall's facets (belt geometry,
    thickness, mesh, facet split), the settle time, for a belt-started bed the belt speed and
    start-up time, and the engine and its version."""
    d = case["dem"]
    sc = _plain(scene)
    sc.pop("seed")
    vertices = np.ascontiguousarray(np.asarray(wall.vertices, dtype=np.float64))
    out = {"stage": stage, "scene": sc, "wall": {"facets": int(len(vertices)),
                                                 "sha256": hashlib.sha256(vertices.tobytes()).hexdigest()},
           "settle_time_s": d["settle_time"], "engine": d["engine"], "engine_version": engine_version}
    if stage == BELT_STARTED:
        out.update(belt_speed_m_s=case["belt"]["speed"], accelerate_time_s=d["accelerate_time"])
    return out


def engine_build(case) -> dict:
    """The engine binary the run starts (dem.executable resolved): its real path, size and mtime.
    The version is in the description already; another build of the same version (other compiler
    flags, a patched contact model) may read or continue a restart differently, so its beds miss."""
    exe = shutil.which(derived(case).executable)
    if exe is None:
        return {"executable": None}
    real = os.path.realpath(exe)
    try:
        st = os.stat(real)
    except OSError:
        return {"executable": real}
    return {"executable": real, "bytes": st.st_size, "mtime_ns": st.st_mtime_ns}


def remix_plan(seed: int, scene) -> dict:
    """The re-mix of a bed for ``seed``: its shift (m) and the kicks' sd (m/s) and seeds, all drawn
    from the seed (the same seed, the same re-mix)."""
    rng = np.random.default_rng(int(seed))
    shift = [float(rng.uniform(0.0, hi - lo)) if per else 0.0 for (lo, hi), per in zip(scene.box, scene.periodic)]
    sizes = scene.material.sizes()
    d = 2.0 * sum(r * f for r, f in sizes) / sum(f for _, f in sizes)  # mean diameter by mass fraction
    return {"shift_m": shift, "kick_sd_m_s": REMIX_KICK * math.sqrt(G * d), "kicks": REMIX_KICKS, "interval_s": REMIX_INTERVAL,
            "relax_s": REMIX_RELAX, "seeds": [_prime_from(int(s)) for s in rng.integers(10**6, MAX_KICK_SEED, size=3 * REMIX_KICKS)]}


def _prime_from(n: int) -> int:
    """LIGGGHTS 3.8 aborts on a random seed that is not a prime > 10000."""
    while not is_prime(n):
        n += 1
    return n


class BedSource:
    """Where a run's bed comes from: an entry of its own seed ('library'), another seed's entry
    re-mixed ('remixed'), or a pour ('poured', written to the library once the bed is made)."""

    def __init__(self, case, scene, wall, coupled_start: bool, engine_version):
        d = case["dem"]
        self.mode, self.seed, self.scene = d["bed_library"], int(scene.seed), scene
        self.stage = SETTLED if coupled_start else BELT_STARTED
        root = None if self.mode == OFF else resolve_root(d["bed_cache"])
        self.off_by = ("dem.bed_library" if self.mode == OFF else "dem.bed_cache" if d["bed_cache"] is not None
                       else f"{ENV}=off")
        self.case_name = case["case"]["name"]  # for `coupler beds`: which case made an entry (not part of its key)
        self.lib = BedLibrary(root, description(case, scene, wall, self.stage, engine_version), engine_build(case),
                              resolve_limit(d.get("bed_cache_limit"))) if root else None
        self.entry = self.parent = None
        self.kept = self.stored = None  # (restart kept aside, its info) / the entry's name, False: not written
        if self.lib is not None:
            self.entry = self.lib.find(self.seed)
            if self.entry is None and self.mode == "remix":
                self.parent = self.lib.parent_for(self.seed)

    @property
    def source(self):
        """The entry the run starts from, or None (it pours)."""
        return self.entry or self.parent

    @property
    def how(self) -> str:
        return "library" if self.entry else "remixed" if self.parent else "poured"

    def checkpoint(self) -> DemCheckpoint:
        """The source entry as the engine's resume reads it."""
        e = self.source
        return DemCheckpoint(str(e.restart), {**e.meta["engine_state"], "n_walls": 0, "n_blocks": 0})

    def dem_summary(self) -> dict:
        return dict(self.source.meta.get("dem_summary", {}))

    def unreadable(self, exc) -> None:
        """The engine could not read the source entry: it leaves the library, the run pours."""
        self.lib.discard(self.source, str(exc).splitlines()[0].split(". Its log")[0][:300])
        self.entry = self.parent = None

    def remix(self, dem, progress) -> dict:
        """Re-mix the parent's bed for this seed; returns the plan. The run's warning says what it is worth."""
        plan = remix_plan(self.seed, self.scene)
        progress.begin("re-mix", plan["kicks"] * plan["interval_s"] + plan["relax_s"])
        dem.remix(plan["shift_m"], plan["kick_sd_m_s"], plan["seeds"], plan["kicks"], plan["interval_s"],
                  plan["relax_s"])
        progress.end()
        self.plan = plan
        return plan

    @property
    def keeps(self) -> bool:
        """Whether this run's bed is still to be kept: the library is on and the bed is not its own entry."""
        return self.lib is not None and self.entry is None and self.kept is None

    def keep(self, state: DemCheckpoint, dem_summary: dict) -> None:
        """Keep the bed just written (``state``) aside, to become its seed's entry if the run ends well;
        nothing when the bed came from its own entry or the library is off."""
        if not self.keeps:
            return
        aside = Path(state.restart).with_name("bed_library_candidate.restart")
        try:
            shutil.copyfile(state.restart, aside)
        except OSError as exc:
            self.lib.notes.append(f"the bed could not be kept for the bed library ({exc})")
            return
        e = state.engine_state
        self.kept = (aside, {"engine_state": {k: e[k] for k in _ENGINE_KEYS}, "particles": int(e["atoms"]),
                             "dem_summary": {k: dem_summary[k] for k in _DEM_SUMMARY if k in dem_summary}})

    def store(self, engine_version) -> dict:
        """The kept bed into the library (after a run that ended well); returns record()."""
        if self.kept is not None and self.stored is None:
            aside, info = self.kept
            info = {**info, "made_by": "pour" if self.parent is None else f"remix of {self.parent.name}",
                    "stage": self.stage, "engine_version": engine_version, "case": self.case_name}
            got = self.lib.store(self.seed, aside, info)
            self.stored = got.name if got else False
            Path(aside).unlink(missing_ok=True)
        return self.record()

    def record(self) -> dict:
        """summary.json's 'bed_library'."""
        if self.lib is None:
            return {"bed": "poured", "library": f"off ({self.off_by})"}
        out = {"bed": self.how, "library": str(self.lib.root), "mode": self.mode, "stage": self.stage,
               "family": self.lib.key, "entry": self.source.name if self.source else None,
               "stored": self.stored or None}
        if self.parent is not None:
            out["remix"] = {k: v for k, v in getattr(self, "plan", {}).items() if k != "seeds"}
        if self.lib.notes:
            out["notes"] = list(self.lib.notes)
        return out
