"""The insertion seeds of independent beds (dem.beds = N, coupler/run/beds.py): which key holds a
kind's seed (its plug-in's seed_key), dem.beds > 1 only for those kinds, and bed k's seed.

Bed 0 uses the case's seed unchanged; bed k > 0 a prime drawn from (seed, k) far from the others.
Here, in the case's room, because the case's check and the beds' combined report
(coupler/reports/bed_report.py) need them as much as the runs of the beds do.
"""
from __future__ import annotations

from ..errors import CaseError
from ..scenes import registry
from .sections import SEED_MAX, is_prime

SEED_MIN = 10001  # LIGGGHTS 3.8: seeds are primes > 10000
_SPREAD = (0x9E3779B1, 0x85EBCA77)  # odd multipliers: bed k's seed lands far from bed k - 1's


def seed_keys() -> dict[str, tuple]:
    """The kinds that run beds -> (section, key) of their insertion seed: each plug-in's seed_key
    (the rig and the plate: one bed only, for now)."""
    return {kind: s.seed_key for kind, s in registry().items() if s.seed_key}


def seed_key(case: dict) -> tuple:
    """(section, key) of the case's insertion seed."""
    return seed_keys()[case["case"]["kind"]]


def check(path, case: dict) -> None:
    """dem.beds > 1 only for the kinds built for it."""
    n, kind = case["dem"].get("beds", 1), case["case"]["kind"]
    if n > 1 and kind not in seed_keys():
        raise CaseError(path, "dem.beds", n, f"1 for a '{kind}' case (independent beds are built for: "
                        f"{', '.join(seed_keys())})", f"the value {n}")


def _next_prime(n: int) -> int:
    while not is_prime(n):
        n = n + 1 if n < SEED_MAX else SEED_MIN
    return n


def bed_seeds(seed: int, n: int) -> list[int]:
    """Insertion seeds of beds 0..n-1: bed 0's is ``seed`` (a one-bed run repeats itself), the
    others distinct primes in [10001, 2^31 - 1]; bed k's seed is the same for every n > k."""
    out, k = [seed], 0
    while len(out) < n:
        k += 1
        p = _next_prime(SEED_MIN + (seed * _SPREAD[0] + k * _SPREAD[1]) % (SEED_MAX - SEED_MIN))
        if p not in out:
            out.append(p)
    return out
