"""The route from coupled cells: the carrying strand's main resistance, sag and roll loads from cells run
at the route's tensions (a study, coupler/route/cells.py), the return strand's from the FE belt alone,
each fitted against T (coupler/route/fit.py), and the tension profile integrated with them.

The passes: K tensions log-spaced over the carrying strand's range (the first pass DIN's), the cells
run or read, the fits, the profile; if the coupled profile's range leaves the sampled one (by more
than cells.range_margin) the cells are sampled again over the new range and every cell so far is
fitted; the route stops when the drive force changes less than its own standard error from one pass
to the next, or at once when the range stays inside the sampled one (a new pass would sample the
same cells: the same answer).

What replaces DIN's f, per metre of strand, at the local tension:
- carrying strand (loaded): the cell's main resistance (indentation, belt flexure, bulk flexure)
  plus the idlers' bearings and seals, which no cell models: CEMA's K_x (the book's idler term);
- return strand: the FE belt's indentation and flexure on the flat return rolls plus CEMA's K_x for
  the return idlers (their pitch, no load);
- the carrying strand before the loading point (empty): DIN's f (no empty troughed cell is run).
The cells are level: on a flight at angle delta the load normal to the belt is cos(delta) of it
(0.2 % at the shipped route's 3.4°), not corrected. Gradient, secondary and special resistances
are DIN's, as in the design-code profile; the take-up keeps DIN's minimum tension rule (the sag
limit's string tension and the drive's slack side), and the coupled sag is judged against the limit.

Error bars: the fit's covariance of its parameters of the carrying resistance (cells' SEs, scaled by chi²
per degree of freedom where > 1) carried through the whole integration by finite differences:
the drive force's and every node's tension SE. The return strand is deterministic (no SE); the
idlers' K_x and DIN's other resistances carry none (they are not measured here).
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..baselines import cema
from ..baselines import din22101_resistances as din
from ..baselines.din22101_route import CARRYING, RETURN, Profile
from ..errors import UserError
from . import cells as C
from .design import Design, din_pieces, flight_geometry, point_forces, solve
from .fit import fit

RESISTANCE = "resistance"  # the quantity whose fit sets the profile (coupler/scenes/__init__.py RouteCell)
LOW, HIGH = "resistance_low", "resistance_high"  # at the ends of the rubber data's range, if the cell gives them
ITERATIONS = 60  # the profile's fixed point: T -> resistances -> T (converges in a few: dR/dT L << 1)
TOLERANCE = 1e-3  # N, largest change of a node's tension between two of its iterations


@dataclass
class Coupled:
    profile: Profile
    tension_se: np.ndarray  # N at the nodes
    peripheral_force_se: float
    carry: dict  # name -> Fit
    ret: dict
    kx: tuple  # (carrying, return) idler bearings and seals [N/m], CEMA's K_x
    passes: list = field(default_factory=list)
    converged: bool = False
    why: str = ""
    cells: list = field(default_factory=list)  # [(T, run folder, load per metre)]
    pending: str = ""  # cells submitted, not done yet (Slurm): no answer this time
    rubber_range: tuple | None = None  # (low, high) drive force [N] at the ends of the rubber data's range


def _T_at(prof: Profile, strand: str, x: float, L: float) -> float:
    return float(np.interp(x if strand == CARRYING else 2.0 * L - x, prof.u, prof.T))


def integrate(r, d: Design, carry_R, return_R) -> Profile:
    """The tension profile with ``carry_R(T)``, ``return_R(T)`` [N/m] as the primary resistance of the
    loaded carrying and the return strand (a fixed point on T; DIN's pieces otherwise)."""
    m, L, x_load = d.masses, r.length, r["loading"]["position"]
    _, _, angles = flight_geometry(r)
    f_of = [fl["f"] if fl["f"] is not None else r["resistances"]["f"] for fl in r.flights]
    F_H = sum(v for k, v in d.sums.items() if isinstance(k, tuple) and k[0] == "primary")
    forces = point_forces(r, m, F_H)  # DIN's secondary resistances (ISO's C on DIN's F_H: its empirical ratio)
    prof = d.din
    for _ in range(ITERATIONS):
        def pc(i, q_G, a, b, prof=prof):
            if a < x_load:  # empty before the loading point: DIN's f
                return din.primary_per_metre(f_of[i], m.q_RO, m.q_B, q_G, angles[i])
            return carry_R(_T_at(prof, CARRYING, 0.5 * (a + b), L))

        def pr(i, a, b, prof=prof):
            return return_R(_T_at(prof, RETURN, 0.5 * (a + b), L))
        new = solve(r, din_pieces(r, m, pc, pr), forces, m)
        if new.T.shape == prof.T.shape and np.max(np.abs(new.T - prof.T)) < TOLERANCE:
            return new
        prof = new
    raise UserError(f"{r.path}: the coupled tension profile did not settle in {ITERATIONS} iterations (the cells' "
                    "resistance changes too fast with the tension); see the fits in summary.json")


def rubber_range(r, d: Design, carry: dict, ret: dict, kx) -> tuple | None:
    """The drive force [N] with both strands' resistance at the low and at the high end of the rubber data's
    range (their own fits: a systematic bound beside the statistical SE); None where a fit is missing."""
    out = []
    for end in (LOW, HIGH):
        if end not in carry or end not in ret:
            return None
        fc, fr = carry[end], ret[end]
        out.append(integrate(r, d, lambda T: fc(T) + kx[0], lambda T: fr(T) + kx[1]).peripheral_force)
    return tuple(out)


def answer(r, d: Design, carry: dict, ret: dict, kx) -> tuple[Profile, np.ndarray, float]:
    """The profile with the fits, its nodes' tension SE and the drive force's SE (the carrying
    resistance fit's covariance, by central differences of the whole integration along its axes)."""
    fc, fr = carry[RESISTANCE], ret[RESISTANCE]

    def run(f):
        return integrate(r, d, lambda T: f(T) + kx[0], lambda T: fr(T) + kx[1])
    prof = run(fc)
    w, V = np.linalg.eigh(fc.cov)  # principal axes: independent directions of the fit's parameters
    var_T, var_F = np.zeros_like(prof.T), 0.0
    for lam, v in zip(w, V.T):
        if lam <= 0:
            continue
        h = math.sqrt(lam) * v
        hi, lo = run(fc.moved(h)), run(fc.moved(-h))
        var_T += (0.5 * (hi.T - lo.T)) ** 2
        var_F += (0.5 * (hi.peripheral_force - lo.peripheral_force)) ** 2
    return prof, np.sqrt(var_T), math.sqrt(var_F)


def _range(prof: Profile, strand: str, x_load: float) -> tuple[float, float]:
    on = prof.strand == strand
    if strand == CARRYING:
        on &= prof.x >= x_load
    return float(prof.T[on].min()), float(prof.T[on].max())


def _left(rng, sampled, margin) -> bool:
    return rng[0] < min(sampled) * (1 - margin) or rng[1] > max(sampled) * (1 + margin)


def _fits(names, values: dict) -> dict:
    Ts = sorted(values)
    out = {}
    for n in names:
        pts = [(T, *values[T][n]) for T in Ts if values[T].get(n, (None,))[0] is not None]
        if len(pts) >= 2:
            T, y, se = zip(*pts)
            out[n] = fit(T, y, None if any(s is None for s in se) else se)
    return out


def run(r, route_dir: Path, d: Design, executor: str = "local", cores: int | None = None,
        folder: Path | None = None) -> Coupled | None:
    """The coupled route: passes of cells, fits and profile (the module's docstring)."""
    cfg, m, idl = r["cells"], d.masses, r["idlers"]
    case_dir, case, hook = C.base_case(r, route_dir)
    C.check_same_conveyor(r, case, hook, m)
    slurm = {k[len("slurm_"):]: v for k, v in cfg.items() if k.startswith("slurm_") and v is not None}
    cells = C.Cells(Path(folder) if folder else (route_dir / cfg["folder"]).resolve(), case_dir, r.path, slurm)
    x_load, K, margin = r["loading"]["position"], cfg["count"], cfg["range_margin"]
    D = idl["roll_diameter"]
    kx = (cema.classic(m.q_B, m.q_G, idl["carry_pitch"], 1.0, D).idler_friction_N_per_m,
          cema.classic(m.q_B, 0.0, idl["return_pitch"], 1.0, D).idler_friction_N_per_m)
    prof = d.din
    rng_c, rng_r = _range(prof, CARRYING, x_load), _range(prof, RETURN, x_load)
    sampled_c, sampled_r, passes, F_prev = [], [], [], None
    ret_values, carry_values, cell_rows = {}, {}, {}
    for k in range(1, cfg["max_passes"] + 1):
        if not sampled_c or _left(rng_c, sampled_c, margin):
            wanted = C.snapped(C.log_spaced(*rng_c, K), cells.held())
            sampled_c = sorted(set(sampled_c) | set(wanted))
            try:
                cells.run(sampled_c, executor, cores)
            except UserError as exc:  # a cell's case refused before it ran (its pre-flight): say where on the route
                at = "; ".join(f"{T / 1e3:g} kN at {_where(prof, T)}" for T in sampled_c)
                raise UserError(f"{r.path}: a cell of the route was refused before it ran ({at}): {exc}") from None
            sums = cells.summaries(sampled_c)
            if executor == "slurm" and any(s.get("status") != "done" for s in sums.values()):
                return Coupled(prof, np.zeros_like(prof.T), 0.0, {}, {}, kx, passes, pending=(
                    f"cells submitted to Slurm ({cells.folder}); run 'coupler route' again when the array has "
                    "finished: done cells are read, not rerun"))
            C.not_done(r, sums, lambda T: _where(prof, T))
            for T, s in sums.items():
                carry_values[T] = hook.carrying(s, idl["carry_pitch"])
                cell_rows[T] = (s["_dir"], hook.load_per_metre(s), s.get("converged"))
        if not sampled_r or _left(rng_r, sampled_r, margin):
            # FE only, seconds a tension: sampled 10 % beyond the range each way, so that it is seldom left
            wanted = C.log_spaced(rng_r[0] / 1.1, rng_r[1] * 1.1, cfg["return_count"])
            sampled_r = sorted(set(sampled_r) | set(wanted))
            ret_values.update(C.return_strand(cells.folder, case, hook, idl["return_pitch"], sampled_r))
        carry, ret = _fits(hook.names, carry_values), _fits(hook.names, ret_values)
        prof, T_se, F_se = answer(r, d, carry, ret, kx)
        F = prof.peripheral_force
        rng_c, rng_r = _range(prof, CARRYING, x_load), _range(prof, RETURN, x_load)
        passes.append({"pass": k, "cells_T_N": list(sampled_c), "return_T_N": list(sampled_r),
                       "peripheral_force_N": F, "peripheral_force_se_N": F_se,
                       "carrying_range_N": list(rng_c), "return_range_N": list(rng_r)})
        print(f"route pass {k}: {len(sampled_c)} cells, F_U {F / 1e3:.3f} ± {F_se / 1e3:.3f} kN, carrying "
              f"{rng_c[0] / 1e3:.1f}-{rng_c[1] / 1e3:.1f} kN", file=sys.stderr)
        inside = not _left(rng_c, sampled_c, margin) and not _left(rng_r, sampled_r, margin)
        steady = F_prev is not None and abs(F - F_prev) < F_se
        if inside or steady:
            said = []
            if inside:
                said.append("the coupled tension ranges lie inside the sampled ones (a new pass would sample the "
                            "same cells)")
            if F_prev is not None:
                said.append(f"the drive force changed by {abs(F - F_prev):.0f} N from the last pass, "
                            f"{'less' if steady else 'more'} than its SE {F_se:.0f} N")
            if not inside:
                said.append(f"the carrying range {rng_c[0]:.0f}-{rng_c[1]:.0f} N extrapolates the cells' "
                            f"{min(sampled_c):.0f}-{max(sampled_c):.0f} N")
            why = "; ".join(said)
            return Coupled(prof, T_se, F_se, carry, ret, kx, passes, True, why,
                           [(T, *cell_rows[T]) for T in sampled_c], rubber_range=rubber_range(r, d, carry, ret, kx))
        F_prev = F
    return Coupled(prof, T_se, F_se, carry, ret, kx, passes, False,
                   f"not settled in {cfg['max_passes']} passes (cells.max_passes): the last pass's answer",
                   [(T, *cell_rows[T]) for T in sampled_c], rubber_range=rubber_range(r, d, carry, ret, kx))


def _where(prof: Profile, T: float) -> str:
    """Where along the carrying strand the tension is nearest T (for a cell that did not finish)."""
    on = prof.strand == CARRYING
    i = int(np.argmin(np.abs(prof.T[on] - T)))
    return f"the carrying strand at x = {prof.x[on][i]:.4g} m, tension {prof.T[on][i] / 1e3:.1f} kN there"
