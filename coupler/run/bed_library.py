"""The bed library: a settled (or settled and belt-started) DEM bed written once as the
engine's restart file and reused by every later run of the same bed.

Why: pouring, settling and starting the belt take most of a quick conveyor run's DEM time,
and an honest answer runs that for every independent bed. The bed depends only on what
the DEM is given before the first averaging window (the scene: box, particles, contact
parameters, time step, pour; the belt wall's facets; the belt speed; the settle and
start-up times; the engine's version), not on the coupling or the output settings.

Layout: ``ROOT/<family>/seed-<seed>/`` holds ``bed.restart``, ``bed.json`` (what made it:
the hashed description, the seed, the engine's version and build, the coupler's version, the
date, the particle count, the restart's size and SHA-256) and ``last_used`` (empty: its mtime is
when a run last read or wrote the entry, so a reader never rewrites bed.json). ``family`` is
the SHA-256 of the description without the seed: every seed of one bed family lives under it,
so a run whose seed has no entry could re-mix another seed's bed
(coupler/scenes/conveyor/beds.py: measured not as good as a pour, so only on request) instead
of pouring.

An entry is written aside (a hidden temporary folder beside it) and renamed into place,
so a run reading it side by side with the writer sees a whole entry or none. An entry
that does not read (its JSON, or a restart whose size or checksum does not match) is a
miss: the run pours and replaces it; one the engine cannot read is removed (discard). An
entry made by another engine build (the caller's ``build``: another binary of the same version
may differ) or another coupler version is a miss too, not damage: it is left to age out (or
replaced by a pour of its seed).
Nothing here raises on a broken or unwritable folder: the library only saves time, a
failure costs a pour and a note (a COUPLER_BED_CACHE_LIMIT that is not a size is the user's
input, and stops with a UserError).

ROOT: the case key dem.bed_cache, else the environment variable COUPLER_BED_CACHE, else
``$XDG_CACHE_HOME/coupler/beds`` (``~/.cache/coupler/beds``). ``off`` as either disables
the library.

Size: the whole ROOT (every family) is kept within a limit in bytes, the case key
dem.bed_cache_limit, else COUPLER_BED_CACHE_LIMIT, else DEFAULT_LIMIT: after each store the
least recently used entries go (never the one just stored; one larger than the limit alone is
not kept). An entry leaves by a rename to a hidden ``.trash-*`` folder first, so a run beside
sees it whole or not at all. ``coupler beds`` lists and clears entries (coupler/run/bed_command.py).
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import re
import shutil
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

from .. import __version__
from ..errors import UserError

FORMAT = 1
ENV = "COUPLER_BED_CACHE"
LIMIT_ENV = "COUPLER_BED_CACHE_LIMIT"
OFF = "off"
RESTART, META, USED = "bed.restart", "bed.json", "last_used"
# B: a laptop keeps 2 GB for a cache without noticing (1 % of a 256 GB disk), and it holds about
# 1200 beds of the quick case (1.6 MB each): every bed of weeks of studies
DEFAULT_LIMIT = 2e9
MAX_LIMIT = 1e15  # B: a petabyte, past any disk the library sits on; more is a typo
LEFTOVER_AGE = 3600.0  # s: a hidden .tmp-/.trash- folder this old belongs to a run that died, not one writing
_SIZE = re.compile(r"\s*((?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)\s*([kKMGT]?)B?\s*")
_SCALE = {"": 1.0, "k": 1e3, "K": 1e3, "M": 1e6, "G": 1e9, "T": 1e12}


def default_root(environ=None) -> Path | None:
    """The library's folder when the case names none; None when COUPLER_BED_CACHE=off."""
    env = os.environ if environ is None else environ
    value = env.get(ENV, "").strip()
    if value:
        return None if value.lower() == OFF else Path(value).expanduser()
    xdg = env.get("XDG_CACHE_HOME", "").strip()
    base = Path(xdg) if xdg else Path(env.get("HOME", str(Path.home()))) / ".cache"
    return base / "coupler" / "beds"


def resolve_root(case_value: str | None, environ=None) -> Path | None:
    """dem.bed_cache as a folder; None = the library is off."""
    if case_value is None or not str(case_value).strip():
        return default_root(environ)
    v = str(case_value).strip()
    return None if v.lower() == OFF else Path(v).expanduser()


def resolve_limit(case_value: float | None, environ=None) -> float:
    """The library's size limit in bytes: dem.bed_cache_limit, else COUPLER_BED_CACHE_LIMIT, else
    DEFAULT_LIMIT. A value of the variable that is not a size stops with a UserError."""
    if case_value is not None:
        return float(case_value)
    env = os.environ if environ is None else environ
    value = env.get(LIMIT_ENV, "").strip()
    if not value:
        return DEFAULT_LIMIT
    m = _SIZE.fullmatch(value)
    size = float(m.group(1)) * _SCALE[m.group(2)] if m else math.nan
    if not 0.0 < size <= MAX_LIMIT:  # nan too
        raise UserError(f"the environment variable {LIMIT_ENV} = {value!r} is not a size for the bed library. "
                        f"Allowed: a number of bytes > 0 and <= {MAX_LIMIT:g}, e.g. 2e9, or with k, M, G or T "
                        f"(powers of 1000), e.g. 500M or 5G; unset, the limit is {DEFAULT_LIMIT:g} B. The case key "
                        "dem.bed_cache_limit (bytes) wins over it.")
    return size


def _canonical(what) -> str:
    return json.dumps(what, sort_keys=True, separators=(",", ":"), default=str)


def family_key(what: dict) -> str:
    """SHA-256 of the description of a bed family (every key but the seed), 24 hex digits."""
    return hashlib.sha256(_canonical(what).encode()).hexdigest()[:24]


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


@dataclass
class Entry:
    folder: Path
    meta: dict

    @property
    def seed(self) -> int:
        return int(self.meta["seed"])

    @property
    def restart(self) -> Path:
        return self.folder / RESTART

    @property
    def name(self) -> str:
        return f"{self.folder.parent.name}/{self.folder.name}"


@dataclass
class Stored:
    """An entry on disk as the limit and ``coupler beds`` see it: its size and last use, its
    metadata (None when bed.json does not read)."""
    folder: Path
    bytes: int
    used: float  # s since the epoch: last_used's mtime, else bed.json's, else the folder's
    meta: dict | None

    @property
    def name(self) -> str:
        return f"{self.folder.parent.name}/{self.folder.name}"


def _folders(folder: Path) -> list[Path]:
    try:
        return sorted(p for p in folder.iterdir() if p.is_dir())
    except OSError:
        return []


def _size(folder: Path) -> int:
    """Bytes of the entry: the sum of its files' sizes."""
    with os.scandir(folder) as it:
        return sum(e.stat(follow_symlinks=False).st_size for e in it if e.is_file(follow_symlinks=False))


def _used(folder: Path) -> float:
    for p in (folder / USED, folder / META, folder):
        try:
            return p.stat().st_mtime
        except OSError:
            pass
    return 0.0


def _meta(folder: Path) -> dict | None:
    try:
        meta = json.loads((folder / META).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return meta if isinstance(meta, dict) else None


def touch(folder: Path) -> None:
    """Mark an entry used now (the file's mtime, set to the nanosecond: the kernel's own clock for
    file times may be a few ms coarse, and two uses that close must still be told apart)."""
    now = time.time_ns()
    try:
        (folder / USED).touch()
        os.utime(folder / USED, ns=(now, now))
    except OSError:  # an entry just evicted, a read-only library: its age only
        pass


def remove(folder: Path) -> bool:
    """Take an entry out: renamed to a hidden .trash-* folder (a run beside sees it whole or gone),
    then deleted. False when it could not be moved (gone already, or not ours to remove)."""
    trash = folder.parent / f".trash-{folder.name}-{uuid.uuid4().hex[:8]}"
    try:
        folder.rename(trash)
    except OSError:
        return False
    shutil.rmtree(trash, ignore_errors=True)
    return True


def _clear_leftovers(family: Path) -> None:
    """Remove the .tmp-*/.trash-* folders of runs that died; younger ones are being written or deleted."""
    now = time.time()
    try:
        hidden = [p for p in family.iterdir() if p.name.startswith((".tmp-", ".trash-"))]
    except OSError:
        return
    for p in hidden:
        try:
            old = now - p.stat().st_mtime > LEFTOVER_AGE
        except OSError:
            continue
        if old:
            shutil.rmtree(p, ignore_errors=True)


def scan(root) -> list[Stored]:
    """Every entry under ``root`` (all families), by family and seed; dead runs' leftovers removed."""
    out = []
    for family in _folders(Path(root)):
        if family.name.startswith("."):
            continue
        _clear_leftovers(family)
        for folder in _folders(family):
            if not folder.name.startswith("seed-"):
                continue
            try:
                size = _size(folder)
            except OSError:  # evicted by a run beside this one
                continue
            out.append(Stored(folder, size, _used(folder), _meta(folder)))
    return out


def prune(root, limit: float, keep: Path | None = None) -> list[Stored]:
    """Remove the least recently used entries under ``root`` until they hold at most ``limit``
    bytes, never ``keep``; returns those removed."""
    held = scan(root)
    total = sum(h.bytes for h in held)
    removed = []
    for h in sorted((h for h in held if h.folder != keep), key=lambda h: h.used):
        if total <= limit:
            break
        if remove(h.folder):
            removed.append(h)
        elif h.folder.exists():  # not ours to remove: it still counts
            continue
        total -= h.bytes
    return removed


class BedLibrary:
    """The entries of one bed family under ``root`` (``what``: the JSON-able description; ``build``:
    the engine binary's identity as the caller knows it, compared, not hashed into the family;
    ``limit``: bytes the whole root may hold)."""

    def __init__(self, root, what: dict, build: dict | None = None, limit: float = DEFAULT_LIMIT):
        self.root, self.what, self.build, self.limit = Path(root), what, dict(build or {}), float(limit)
        self.key = family_key(what)
        self.folder = self.root / self.key
        self.notes: list[str] = []  # what went wrong, for summary.json (never raised)

    def _note(self, text: str) -> None:
        if text not in self.notes:  # a run reads an entry more than once (find, then store)
            self.notes.append(text)

    def _made_elsewhere(self, meta: dict) -> str:
        """What else made the entry ('' when this coupler and engine build did)."""
        if meta.get("coupler_version") != __version__:
            return f"another coupler version ({meta.get('coupler_version') or 'not recorded'}, this is {__version__})"
        if _canonical(meta.get("build")) != _canonical(self.build):
            return f"another engine build ({_canonical(meta.get('build'))}, this run's {_canonical(self.build)})"
        return ""

    def _entry_folder(self, seed: int) -> Path:
        return self.folder / f"seed-{int(seed)}"

    def read(self, folder: Path) -> Entry | None:
        """The entry in ``folder`` if whole and of this family, else None (noted when broken)."""
        meta_path = folder / META
        if not meta_path.is_file():
            return None
        elsewhere = ""
        try:
            meta = json.loads(meta_path.read_text(encoding="utf-8"))
            ok = (isinstance(meta, dict) and meta.get("format") == FORMAT and meta.get("family") == self.key
                  and _canonical(meta.get("what")) == _canonical(self.what)
                  and folder.name == f"seed-{int(meta['seed'])}")
            elsewhere = ok and self._made_elsewhere(meta)
            restart = folder / RESTART
            ok = ok and (bool(elsewhere) or restart.is_file() and restart.stat().st_size == meta["restart_bytes"]
                         and _sha256(restart) == meta["restart_sha256"])
        except (OSError, ValueError, KeyError, TypeError):
            ok = False
        if not ok:
            self._note(f"the bed library entry {folder} is damaged or incomplete: ignored, rebuilt")
            return None
        if elsewhere:  # whole, but not this run's: a miss, left to age out of the library
            self._note(f"the bed library entry {folder} was made by {elsewhere}: not used")
            return None
        return Entry(folder, meta)

    def find(self, seed: int) -> Entry | None:
        """The whole entry of exactly this seed, else None; marked used."""
        e = self.read(self._entry_folder(seed))
        if e is not None:
            touch(e.folder)
        return e

    def parents(self) -> list[Entry]:
        """Whole entries made by a pour (not by a re-mix), by seed: what a re-mix may start from."""
        if not self.folder.is_dir():
            return []
        out = []
        try:
            folders = sorted(p for p in self.folder.iterdir() if p.name.startswith("seed-"))
        except OSError:
            return []
        for p in folders:
            e = self.read(p)
            if e is not None and e.meta.get("made_by") == "pour":
                out.append(e)
        return sorted(out, key=lambda e: e.seed)

    def parent_for(self, seed: int) -> Entry | None:
        """The pour-made entry a bed of ``seed`` re-mixes: one of them, fixed by the seed."""
        ps = self.parents()
        if not ps:
            return None
        e = ps[int(seed) % len(ps)]
        touch(e.folder)
        return e

    def discard(self, entry: Entry, why: str) -> None:
        """Remove an entry the engine could not read (noted); a pour then writes the seed's entry again."""
        self.notes.append(f"the bed library entry {entry.folder} could not be read by the engine ({why}): "
                          "removed, the bed is poured")
        remove(entry.folder)

    def store(self, seed: int, restart, info: dict) -> Entry | None:
        """Copy ``restart`` in as the entry of ``seed`` with ``info`` (made_by, particles, engine
        state, ...); atomic; None when it could not be written (noted), another run wrote it
        first (theirs is kept) or it alone exceeds the limit (noted). Then the library is brought
        within its limit (bound)."""
        final = self._entry_folder(seed)
        tmp = self.folder / f".tmp-{final.name}-{os.getpid()}-{uuid.uuid4().hex[:8]}"
        try:
            tmp.mkdir(parents=True)
            shutil.copyfile(restart, tmp / RESTART)
            meta = {"format": FORMAT, "family": self.key, "seed": int(seed), "what": self.what,
                    "date": time.strftime("%Y-%m-%dT%H:%M:%S%z"), **info,
                    "coupler_version": __version__, "build": self.build,
                    "restart_bytes": (tmp / RESTART).stat().st_size, "restart_sha256": _sha256(tmp / RESTART)}
            with open(tmp / META, "w", encoding="utf-8") as fh:
                json.dump(meta, fh, indent=1, default=str)
                fh.flush()
                os.fsync(fh.fileno())
            if final.exists():
                if self.read(final) is not None:  # written by a run beside this one: keep theirs
                    shutil.rmtree(tmp, ignore_errors=True)
                    return None
                remove(final)
            try:
                tmp.rename(final)
            except OSError:
                if self.read(final) is None:
                    raise
                shutil.rmtree(tmp, ignore_errors=True)  # a run beside this one renamed its entry in first
                return None
        except OSError as exc:
            shutil.rmtree(tmp, ignore_errors=True)
            self.notes.append(f"the bed could not be written to the bed library {self.root} ({exc.__class__.__name__}: "
                              f"{exc}); the run goes on without it")
            return None
        touch(final)
        return Entry(final, meta) if self.bound(final) else None

    def bound(self, new: Path) -> bool:
        """Evict the least recently used entries (every family) until the root holds at most the
        limit; False when ``new`` alone exceeds it (then it is removed, noted)."""
        try:
            size = _size(new)
        except OSError:
            return False
        if size > self.limit:
            remove(new)
            self.notes.append(f"the bed ({size / 1e6:.3g} MB) is larger than the bed library's whole limit "
                              f"({self.limit / 1e6:.3g} MB): not kept; raise dem.bed_cache_limit or {LIMIT_ENV} "
                              "(bytes) to keep beds like it")
            return False
        prune(self.root, self.limit, keep=new)
        return True
