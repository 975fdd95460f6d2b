"""Combining independent beds (dem.beds = N; numpy and scipy only).

Why: a run's standard error is that of one window of one particle bed, and the bed is a
random draw (its packing): six beds of three_idlers_quick scattered by 1.9-5.7 x the error
each reported. N beds that differ only in their insertion seed measure that
scatter. For one output with values x_i and window standard errors se_i (i = 1..N):

    value  = mean(x_i)
    s      = sample standard deviation of x_i (ddof 1): the between-bed scatter
    within = sqrt(mean(se_i^2)): the typical window noise
    SE     = max(s / sqrt(N), sqrt(mean(se_i^2) / N))

s already contains the window noise (each x_i carries its own); the floor only keeps a lucky
small s of two or three beds from claiming less than the windows alone allow. The intervals
are value +- t SE with Student's t of N - 1 degrees of freedom at 68.27 % (one sigma's
coverage) and 95 %. One bed has no s: its SE is its window's (labelled so), no interval.

Also here: the mean over beds of every number a summary holds (``combine_tree``, which
pairs each ``*_se*`` key with its value). The measured typical bed-to-bed scatter that a
one-bed run quotes is the scene's (the conveyor's: coupler/scenes/conveyor/report.py typical_scatter).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

P68 = math.erf(1 / math.sqrt(2))  # 0.6827: the coverage of +-1 sigma of a normal
P95 = 0.95


def t_quantile(p: float, dof: int) -> float:
    """Two-sided Student t factor: P(|T| <= t) = p with ``dof`` degrees of freedom."""
    from scipy import stats

    return float(stats.t.ppf(0.5 + p / 2, dof))


@dataclass(frozen=True)
class Combined:
    """One output over N beds (see the module's doc for the formulas)."""
    n: int
    mean: float
    between_bed_sd: float | None  # s; None for one bed
    within_window_se: float | None  # sqrt(mean(se_i^2)); None when a bed has none
    se: float | None  # the combined standard error of the mean
    floor_applied: bool  # SE is the window floor, not s / sqrt(N)
    t68: float | None
    t95: float | None
    interval_68: tuple | None
    interval_95: tuple | None
    values: tuple
    ses: tuple

    def as_dict(self) -> dict:
        return {"beds": self.n, "mean": self.mean, "between_bed_sd": self.between_bed_sd,
                "within_window_se": self.within_window_se, "se": self.se, "se_floor_applied": self.floor_applied,
                "t68": self.t68, "t95": self.t95,
                "interval_68": list(self.interval_68) if self.interval_68 else None,
                "interval_95": list(self.interval_95) if self.interval_95 else None,
                "values": list(self.values), "window_ses": list(self.ses)}


def _finite(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def combine(values, ses=None) -> Combined:
    """``values`` of one output over N >= 1 beds, ``ses`` their window standard errors (None
    entries, or no list, where a bed has none: then there is no floor)."""
    x = np.asarray(values, float)
    n = len(x)
    if n == 0:
        raise ValueError("combine: no beds")
    se_list = list(ses) if ses is not None else [None] * n
    within = (float(np.sqrt(np.mean(np.square(np.asarray(se_list, float)))))
              if len(se_list) == n and all(_finite(e) for e in se_list) else None)
    mean = float(x.mean())
    if n == 1:
        return Combined(1, mean, None, within, within, False, None, None, None, None, (mean,), tuple(se_list))
    s = float(x.std(ddof=1))
    floor = within / math.sqrt(n) if within is not None else 0.0
    se = max(s / math.sqrt(n), floor)
    t68, t95 = t_quantile(P68, n - 1), t_quantile(P95, n - 1)
    return Combined(n, mean, s, within, se, floor > s / math.sqrt(n), t68, t95,
                    (mean - t68 * se, mean + t68 * se), (mean - t95 * se, mean + t95 * se),
                    tuple(float(v) for v in x), tuple(se_list))


def combine_arrays(values, ses) -> tuple[np.ndarray, np.ndarray]:
    """(mean, SE) element by element of (N, ...) arrays over N >= 2 beds (profiles, fields); a NaN
    window error leaves that element without the floor."""
    x, e = np.asarray(values, float), np.asarray(ses, float)
    n = x.shape[0]
    floor = np.sqrt(np.mean(e**2, axis=0) / n)
    return x.mean(axis=0), np.fmax(x.std(axis=0, ddof=1) / np.sqrt(n), floor)


# --------------------------------------------------------------------------- summaries
def mean_tree(objs: list):
    """The mean over beds of every number in equally shaped JSON trees (dicts by key, lists
    element by element); equal non-numbers are kept, differing ones (or a number missing in
    a bed) become None."""
    first = objs[0]
    if all(isinstance(o, dict) for o in objs):
        return {k: mean_tree([o[k] for o in objs]) for k in first if all(k in o for o in objs)}
    if all(isinstance(o, list) for o in objs) and len({len(o) for o in objs}) == 1:
        return [mean_tree([o[i] for o in objs]) for i in range(len(first))]
    if all(o == first for o in objs):
        return first
    if all(_finite(o) for o in objs):
        return float(np.mean(objs))
    return None


def se_partner(key: str) -> str | None:
    """'sag_mid_span_se_m' -> 'sag_mid_span_m', 'f_equivalent_se' -> 'f_equivalent'."""
    m = re.search(r"_se(?=_|$)", key)
    return key[:m.start()] + key[m.end():] if m else None


def _pairs(values: list, ses: list, path: str, out: dict):
    """Leaves of a value subtree and its standard-error subtree, over the beds."""
    if all(isinstance(v, dict) for v in values + ses):
        for k in values[0]:
            if all(k in v for v in values) and all(k in e for e in ses):
                _pairs([v[k] for v in values], [e[k] for e in ses], f"{path}.{k}", out)
    elif all(isinstance(v, list) for v in values + ses) and len({len(v) for v in values + ses}) == 1:
        for i in range(len(values[0])):
            _pairs([v[i] for v in values], [e[i] for e in ses], f"{path}.{i}", out)
    elif all(_finite(v) for v in values):
        out[path] = combine(values, [e if _finite(e) else None for e in ses])


def _set(tree, path: list, value):
    for p in path[:-1]:
        tree = tree[int(p)] if isinstance(tree, list) else tree[p]
    last = path[-1]
    if isinstance(tree, list):
        tree[int(last)] = value
    else:
        tree[last] = value


def combine_tree(objs: list) -> tuple[dict, dict[str, Combined]]:
    """(means of every number, {path of each value with a standard error: Combined}) over the
    beds' trees; in the means each ``*_se*`` entry holds the combined standard error of its
    value. Paths are dotted ('metrics.sag_mid_span_m', 'flexure_resistance.per_span_N.0')."""
    means = mean_tree(objs)
    found: dict[str, Combined] = {}

    def walk(nodes: list, path: str):
        if not all(isinstance(n, dict) for n in nodes):
            return
        for k in nodes[0]:
            if not all(k in n for n in nodes):
                continue
            p = se_partner(k)
            if p and all(p in n for n in nodes):
                _pairs([n[p] for n in nodes], [n[k] for n in nodes], f"{path}{p}", found)
            else:
                walk([n[k] for n in nodes], f"{path}{k}.")

    walk(objs, "")
    for path, c in found.items():
        parts = path.split(".")
        _set(means, parts, c.mean)
        se_key = _se_key(objs[0], parts)
        _set(means, se_key, c.se)
    return means, found


def _se_key(tree: dict, parts: list) -> list:
    """The path of a value's standard error: the first '*_se*' sibling on the way whose partner
    is that path's key ('bearing_loads_middle_station_N.Fr1a' -> '..._se_N.Fr1a')."""
    node = tree
    for i, p in enumerate(parts):
        if isinstance(node, dict):
            for k in node:
                if se_partner(k) == p:
                    return [*parts[:i], k, *parts[i + 1:]]
            node = node[p]
        else:
            node = node[int(p)]
    raise KeyError(".".join(parts))
