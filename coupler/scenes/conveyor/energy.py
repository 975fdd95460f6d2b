"""The conveyor run's main resistance (docs/energy.md, "Wiring"): indentation rolling resistance,
belt flexure and bulk flexure per metre of conveyor, their sum and the equivalent DIN 22101 f.

Why here and not in the report: every part is computed on each force sample of the last window
as well as on its mean (the error bar, as for the bearing loads: coupler/statistics/uncertainty.py),
and the rubber data's range is a second, separately stated interval (E', tan delta at the bounds
docs/belt-section.md gives), never mixed into the standard error. The physics is in
coupler/baselines/indentation.py, belt_flexure.py and flexure.py; this module only gathers the
FE's arrays and combines.

DIN 22101 / ISO 5048: F_H = f L g (q_RO + q_RU + (2 q_B + q_G) cos delta), q_B the belt's and q_G
the bulk's mass per metre, q_RO / q_RU the carrying / return idlers' rotating mass. The FE cell is
the carrying strand only: the sum here is its indentation, belt flexure and bulk flexure, without
the return strand and the idlers' own rotating resistance (bearings, seals), so the equivalent
f = sum / (g (2 q_B + q_G)) is a lower bound of a whole conveyor's f. Beside it: CEMA's classic
K_x, K_y estimate (coupler/baselines/cema.py), whose carrying-strand K_y (W_b + W_m) is the sum's
counterpart.

API (plain arrays)::

    developed_s(points, c) -> s                    # coordinate across the troughed belt
    station_indentation(rolls, D, h, E, tan_delta, V) -> (N, [RollIndentation])
    rubber_shares(section, E_rubber, nu_rubber) -> (8,)
    loss_factors(shares, tan_delta, carcass) -> (8,)
    flexure_strips(points, strains, weights, s, rows=None) -> [(x, E, w_x, ds)]
    belt_flexure_per_metre(strips, K, eta, length, n_max) -> FlexureResistance-like dict
    MainResistance(case, bm, model)                # the run's wiring: .sample_outputs(sol), .block(res, series);
                                                   # .fe_parts(sol, roll_diameter, speed): FE-only studies

The block's rows for report.html and its lines for bearing_loads.txt: coupler/scenes/conveyor/resistance.py.
"""
from __future__ import annotations

import math

import numpy as np

from adapters.interfaces import G

from ...baselines import belt_flexure, cema, flexure, indentation
from ...case import belt_section
from ...case.data import source_path
from ...statistics import statistics

# Rubber data's range (docs/belt-section.md "Cover damping", docs/energy.md): assumed from general
# rubber data, not measured for these belts; tan delta from energy-optimised to standard covers.
STORAGE_MODULUS_RANGE = (5.0e6, 15.0e6)  # Pa
LOSS_FACTOR_RANGE = (0.05, 0.25)
# The carcass's own loss factors (docs/energy.md "Which loss factors"): not known, assumed. Steel
# cords: membrane ~0, bending (wire friction) 0 ... 0.1; fabric plies 0.02 ... 0.1. Nominal: the middle.
CARCASS_LOSS = {"steel_cord": {"membrane": (0.0, 0.0, 0.0), "bending": (0.0, 0.05, 0.1)},
                "fabric": {"membrane": (0.02, 0.06, 0.1), "bending": (0.02, 0.06, 0.1)}}
# Gauss points on one line across the belt share s to round-off; coarser than that is another line.
S_ROUND = 1e-9


def developed_s(points: np.ndarray, c: float) -> np.ndarray:
    """Developed coordinate across the troughed belt [m] of points (..., 3): y on the centre part,
    c + the distance from the fold on the wings (meshes/belt_geometry.py's)."""
    y, z = points[..., 1], points[..., 2]
    ya = np.abs(y)
    return np.where(ya > c, np.sign(y) * (c + np.hypot(ya - c, z)), y)


# ---------------------------------------------------------------------------- indentation
def station_indentation(rolls, D: float, h: float, E: float, tan_delta: float, V: float):
    """(total force [N], [RollIndentation]) of one station from rolls = [(s (n,), F (n,)), ...]:
    node positions along each roll's axis and the radial contact forces of the FE (consistent
    nodal loads of the line load, inverted to q by indentation.line_load_from_nodal_forces)."""
    out = []
    for s, F in rolls:
        q = indentation.line_load_from_nodal_forces(s, F, 2)
        out.append(indentation.roll_resistance(s, q, D, h, E, tan_delta, V))
    return float(sum(r.force_N for r in out)), out


# ---------------------------------------------------------------------------- belt flexure
def rubber_shares(section, E_rubber: float, nu_rubber: float) -> np.ndarray:
    """Per strain component (belt_flexure.COMPONENTS), the share of the section's stiffness a rubber
    layer over the whole thickness would give (upper bound, clipped to 1): docs/energy.md.
    Bending along L about the neutral surface (the tensioned belt's); shear all rubber."""
    t, nu = section.thickness, nu_rubber
    Q = E_rubber / (1.0 - nu * nu) * np.array([1.0, 1.0, (1.0 - nu) / 2.0])
    zn = section.B[0, 0] / section.A[0, 0]
    A = np.diag(section.A)
    Dd = np.array([section.D11_neutral, section.D[1, 1], section.D[2, 2]])
    share = np.concatenate([Q * t / A, Q * np.array([t ** 3 / 12 + t * zn ** 2, t ** 3 / 12, t ** 3 / 12]) / Dd,
                            [1.0, 1.0]])
    return np.clip(share, 0.0, 1.0)


def loss_factors(shares: np.ndarray, tan_delta: float, carcass_membrane: float, carcass_bending: float) -> np.ndarray:
    """eta_i = share_i tan delta + (1 - share_i) eta_carcass (membrane or bending group)."""
    car = np.array([carcass_membrane] * 3 + [carcass_bending] * 3 + [0.0, 0.0])
    return shares * tan_delta + (1.0 - shares) * car


def flexure_strips(points, strains, weights, s, rows=None) -> list:
    """Material lines across the belt from strain samples (cells, n, ...): [(x, E (n, 8), w_x, ds)].

    rows None: one line per distinct s (the Gauss lines of a structured quad mesh, exact);
    else the edges (sorted) of the rows of cells across: one strip per row, its points' Fourier
    coefficients averaged over it (triangle meshes: lowers the result by the strain's variation
    inside a row). w_x = area weight / ds, ds = the strip's area / the covered length."""
    x, E, w = points[..., 0].ravel(), strains.reshape(-1, strains.shape[-1]), weights.ravel()
    s = np.asarray(s).ravel()
    key = np.round(s / S_ROUND).astype(np.int64) if rows is None else np.searchsorted(rows, s)
    order = np.argsort(key, kind="stable")
    out = []
    for grp in np.split(order, np.flatnonzero(np.diff(key[order])) + 1):
        out.append((x[grp], E[grp], w[grp]))
    return out


# The groups the sum takes: the transverse shear at the idlers is not resolved (below).
SUMMED_GROUPS = ("membrane", "bending")


def belt_flexure_per_metre(strips, K, eta, length: float, n_max: int, check: bool = True) -> dict:
    """Belt flexure [N/m of conveyor] summed over the strips, by group (membrane, bending, shear),
    with n_max harmonics and (``check``) with n_max // 2, the resolution check.

    ``per_metre_N_per_m`` is membrane + bending only: the FE's line supports make the transverse
    shear force jump at every idler (by the roll's reaction), so its harmonics decay no faster
    than 1/n and the shear part grows with every harmonic the mesh resolves (seed scene's mesh, a
    uniform test load: 1.0, 2.1, 2.8 N/m at 9, 19, 29 harmonics over two spans, while membrane +
    bending go 3.0, 3.3, 3.4 N/m); the real jump is spread over the roll's contact and the belt's thickness,
    which the FE does not model. The shear part is reported apart (``shear_not_summed_N_per_m``)."""
    batches = _batches(strips, length)

    def run(n):
        by = {g: 0.0 for g in belt_flexure.GROUPS}
        naive = 0.0
        for x, E, wx, ds in batches:
            r = belt_flexure.resistance(E, x, wx, ds, K, eta, length, n)
            naive += r.naive_per_metre_N_per_m
            for g, v in r.by_group_N_per_m.items():
                by[g] += v
        return by, naive

    by, naive = run(n_max)
    half = run(max(1, n_max // 2))[0] if check else {g: float("nan") for g in by}
    return {"per_metre_N_per_m": sum(by[g] for g in SUMMED_GROUPS), "by_group_N_per_m": by,
            "half_harmonics_by_group_N_per_m": half,
            "half_harmonics_per_metre_N_per_m": sum(half[g] for g in SUMMED_GROUPS),
            "shear_not_summed_N_per_m": by["shear"], "naive_all_groups_N_per_m": naive, "harmonics": n_max}


def _batches(strips, length: float) -> list:
    """The strips as (x (n_x, n_s), E (n_x, n_s, 8), x_weights (n_x, n_s), widths (n_s,)) batches of
    strips with the same number of points: the resistance is a sum over strips, so one call per
    batch gives what one call per strip gives (each strip keeps its own points and weights) at a
    fraction of the cost — the flexure is computed for every sample of a window."""
    groups: dict = {}
    for x, E, w in strips:
        ds = w.sum() / length
        groups.setdefault(len(x), []).append((x, E, w / ds, ds))
    out = []
    for g in groups.values():
        xs, Es, wxs, dss = zip(*g)
        out.append((np.stack(xs, axis=1), np.stack(Es, axis=1), np.stack(wxs, axis=1), np.array(dss)))
    return out


# ---------------------------------------------------------------------------- the run's wiring
def _se(series):
    """Standard error of a per-sample series' mean (autocorrelation accounted for), None without samples."""
    if series is not None and len(series) >= 2:
        return statistics.standard_error(np.asarray(series, float)).se
    return None


class MainResistance:
    """What the conveyor run needs: built after the FE model, ``sample_outputs(sol)`` joins the
    per-sample outputs, ``block(res, series)`` gives summary['main_resistance']."""

    def __init__(self, case, bm, model):
        b, m = case["belt"], case["bulk"]
        self.b, self.bm, self.model = b, bm, model
        self.particle_mass = m["density"] * 4.0 / 3.0 * math.pi * m["radius"] ** 3  # as the report's q_G
        path = source_path(case)
        vals = belt_section.check(path, case["belt_section"], b)
        self.form = vals["form"]
        self.damping = belt_section.cover_damping(path, case["belt_section"], b)
        self.L = b["pitch"] * b["spans"]
        self.mid = bm.n_spans // 2  # with one span: station 0, the periodic belt's one idler
        from meshes.belt_geometry import radial_direction

        from .report import idler_rolls

        x = bm.mesh.nodes
        # the idler the report reads
        self.rolls = [(r.roll, r.nodes, x[r.nodes] @ r.axis, radial_direction(r)) for r in idler_rolls(bm)]
        d = self.damping
        self.ind_why = None
        if d["bottom_cover_m"] is None or d["bottom_cover_storage_modulus"] is None \
                or d["bottom_cover_loss_factor"] is None:
            self.ind_why = "no bottom cover thickness, storage modulus or loss factor in [belt_section]"
        # belt flexure: loss factors from the covers' tan delta (thickness-weighted) and the carcass's
        self.bf_why = None
        tds = [(d[f"{c}_cover_m"] or 0.0, d[f"{c}_cover_loss_factor"]) for c in ("bottom", "top")]
        tds = [(h, t) for h, t in tds if t is not None]
        if not tds:
            self.bf_why = "no cover loss factor in [belt_section]"
            self.tan_delta = None
        else:
            hs = sum(h for h, _ in tds)
            self.tan_delta = sum(h * t for h, t in tds) / hs if hs > 0 else float(np.mean([t for _, t in tds]))
        sec = model.section
        if self.form in CARCASS_LOSS:
            self.shares = rubber_shares(sec, vals["rubber_modulus"], vals["rubber_poisson"])
            self.carcass = CARCASS_LOSS[self.form]
        else:  # homogeneous / measured: the whole section is the damped material
            self.shares = np.ones(belt_flexure.N_STRAIN)
            self.carcass = {"membrane": (0.0, 0.0, 0.0), "bending": (0.0, 0.0, 0.0)}
        self.K = belt_flexure.section_stiffness(sec.A, sec.B, sec.D, sec.S)
        c = b["centre_roll"] / 2 + b["roll_gap"] / 2
        self.c = c
        self.triangles = b["cell_type"] == "triangle6"
        xs = np.unique(np.round(x[:, 0], 9))
        # Nyquist of the coarsest cells (P2 nodes at h/2): their 3 Gauss points resolve this
        self.n_max = max(2, int(self.L / (2.0 * 2.0 * np.diff(xs).max())))
        rows = np.unique(np.round(developed_s(x, c), 9))
        self.rows = rows if self.triangles else None

    # -- per solution
    def _indentation(self, sol, E=None, tan_delta=None, D=None, V=None):
        d = self.damping
        E = d["bottom_cover_storage_modulus"] if E is None else E
        td = d["bottom_cover_loss_factor"] if tan_delta is None else tan_delta
        rolls = [(s, sol.reactions[n] @ rad) for _, n, s, rad in self.rolls]
        return station_indentation(rolls, self.b["roll_diameter"] if D is None else D, d["bottom_cover_m"], E, td,
                                   self.b["speed"] if V is None else V)

    def fe_parts(self, sol, roll_diameter=None, speed=None) -> dict:
        """The belt's two parts of one FE solution [N/m] for FE-only studies (benchmarks/main_resistance_study.py):
        indentation at a roll diameter or speed other than the case's (E', tan delta the case's at every
        frequency: no shift) with its contact frequencies, belt flexure (membrane + bending) with the
        frequencies of its first and last harmonic at that speed."""
        V = self.b["speed"] if speed is None else speed
        out = {}
        if self.ind_why is None:
            tot, rolls = self._indentation(sol, D=roll_diameter, V=V)
            out.update(indentation_N_per_m=tot / self.b["pitch"],
                       indentation_frequency_Hz=[r.frequency_Hz for r in rolls])
        if self.bf_why is None:
            f = self._flexure(sol, check=False)
            out.update(belt_flexure_N_per_m=f["per_metre_N_per_m"], belt_flexure_by_group_N_per_m=f["by_group_N_per_m"],
                       belt_flexure_frequency_Hz=[V / self.L, self.n_max * V / self.L])
        return out

    def _flexure(self, sol, tan_delta=None, which=1, check=True):
        st = self.model.strains(sol)
        strips = flexure_strips(st.points, st.strains, st.weights, developed_s(st.points, self.c), self.rows)
        eta = loss_factors(self.shares, self.tan_delta if tan_delta is None else tan_delta,
                           self.carcass["membrane"][which], self.carcass["bending"][which])
        out = belt_flexure_per_metre(strips, self.K, eta, self.L, self.n_max, check)
        out["loss_factors"] = dict(zip(belt_flexure.COMPONENTS, map(float, eta)))
        return out

    def sample_outputs(self, sol) -> dict:
        """This sample's station indentation [N] and belt flexure [N/m] (the error bars' series).
        A failure here must not cost the bearing loads' error bars: it is kept for ``summary``."""
        if getattr(self, "failed", None):
            return {}
        out = {}
        try:
            if self.ind_why is None:
                out["indentation_station_N"] = self._indentation(sol)[0]
            if self.bf_why is None:
                out["belt_flexure_N_per_m"] = self._flexure(sol, check=False)["per_metre_N_per_m"]
        except Exception as exc:  # noqa: BLE001 - a secondary output never stops the run
            self.failed = f"{type(exc).__name__}: {exc}"
            return {}
        return out

    def summary(self, res, series: dict, warnings: list) -> dict | None:
        """``block`` for summary.json, or None with a warning: a main-resistance failure never
        costs the run what it computed."""
        try:
            if getattr(self, "failed", None):
                raise RuntimeError(self.failed)
            return self.block(res, series)
        except Exception as exc:  # noqa: BLE001
            warnings.append(f"main resistance not computed: {type(exc).__name__}: {exc}")
            return None

    # -- the summary block
    def block(self, res, series: dict) -> dict:
        sol, a = res.solution, self.b["pitch"]
        per_m = {}
        ser = {}
        out = {}
        lo_hi = {}
        if self.ind_why is None:
            tot, rolls = self._indentation(sol)
            per_m["indentation"] = tot / a
            ser["indentation"] = series.get("indentation_station_N", np.zeros(0)) / a
            rng = [self._indentation(sol, E, t)[0] / a for E in STORAGE_MODULUS_RANGE for t in LOSS_FACTOR_RANGE]
            lo_hi["indentation"] = (min(rng), max(rng))
            d = self.damping
            out["indentation"] = {
                "per_metre_N_per_m": tot / a, "per_metre_se_N_per_m": _se(ser["indentation"]),
                "per_station_N": tot, "station": self.mid,
                "rolls": {f"roll{r}": {"force_N": x.force_N, "load_N": x.load_N, "coefficient": x.coefficient,
                                       "contact_length_m": x.contact_length_m, "frequency_Hz": x.frequency_Hz}
                          for (r, *_), x in zip(self.rolls, rolls)},
                "rubber_range_N_per_m": list(lo_hi["indentation"]),
                "inputs": {"roll_diameter_m": self.b["roll_diameter"], "bottom_cover_m": d["bottom_cover_m"],
                           "storage_modulus_Pa": d["bottom_cover_storage_modulus"],
                           "loss_factor": d["bottom_cover_loss_factor"], "speed_m_per_s": self.b["speed"],
                           "pitch_m": a}}
        else:
            out["indentation"] = {"per_metre_N_per_m": None, "why_not": self.ind_why}
        if self.bf_why is None:
            f = self._flexure(sol)
            per_m["belt_flexure"] = f["per_metre_N_per_m"]
            ser["belt_flexure"] = series.get("belt_flexure_N_per_m", np.zeros(0))
            rng = [self._flexure(sol, t, w, False)["per_metre_N_per_m"] for t in LOSS_FACTOR_RANGE for w in (0, 2)]
            lo_hi["belt_flexure"] = (min(rng), max(rng))
            out["belt_flexure"] = {**f, "per_metre_se_N_per_m": _se(ser["belt_flexure"]),
                                   "rubber_range_N_per_m": list(lo_hi["belt_flexure"]),
                                   "cover_loss_factor": self.tan_delta,
                                   "carcass_loss_assumed": self.carcass if self.form in CARCASS_LOSS else None,
                                   "rubber_shares": dict(zip(belt_flexure.COMPONENTS, map(float, self.shares)))}
        else:
            out["belt_flexure"] = {"per_metre_N_per_m": None, "why_not": self.bf_why}
        # bulk flexure: the same samples (coupler/baselines/flexure.py), per metre
        t = flexure.travel_tangents(res.facets)
        samples = getattr(res.facet_forces, "samples", None)
        if samples is not None and len(samples) >= 2:
            ser["bulk_flexure"] = flexure.resistance(samples, t) / self.L
            per_m["bulk_flexure"] = float(np.mean(ser["bulk_flexure"]))
        else:
            ser["bulk_flexure"] = np.zeros(0)
            per_m["bulk_flexure"] = float(flexure.resistance(res.facet_forces.mean, t)) / self.L
        lo_hi["bulk_flexure"] = (per_m["bulk_flexure"],) * 2  # no rubber data in it
        out["bulk_flexure"] = {"per_metre_N_per_m": per_m["bulk_flexure"],
                               "per_metre_se_N_per_m": _se(ser["bulk_flexure"])}
        total = sum(per_m.values())
        n = min((len(v) for v in ser.values()), default=0)
        sum_se = _se(sum(v[:n] for v in ser.values())) if n >= 2 and all(len(v) == n for v in ser.values()) \
            else None
        # line masses: the bulk on the belt in the last window, the belt over its developed width
        q_G = self.particle_mass * res.history[-1]["particles"] / self.L
        q_B = self.b["mass_per_area"] * self.model.area / self.L
        w = G * (2 * q_B + q_G)
        lo = sum(v[0] for v in lo_hi.values())
        hi = sum(v[1] for v in lo_hi.values())
        out.update({
            "sum_N_per_m": total, "sum_se_N_per_m": sum_se, "sum_rubber_range_N_per_m": [lo, hi],
            "parts_summed": sorted(per_m),
            "f_equivalent": total / w, "f_equivalent_se": None if sum_se is None else sum_se / w,
            "f_equivalent_rubber_range": [lo / w, hi / w], "f_din": flexure.F_DIN,
            "din_main_resistance_N_per_m": flexure.F_DIN * w, "din_carrying_side_N_per_m": flexure.F_DIN * G * (q_B + q_G),
            "q_B_belt_kg_per_m": q_B, "q_G_bulk_kg_per_m": q_G,
            # CEMA's classic Kx, Ky at this pitch, tension and roll (coupler/baselines/cema.py)
            "cema": cema.classic(q_B, q_G, a, self.b["tension"], self.b["roll_diameter"]).as_dict(),
            "meaning": "carrying strand only, per metre of conveyor: indentation of the bottom cover by the middle "
                       "station's rolls / pitch, belt flexure (cyclic strains of the FE solution x loss factors), "
                       "bulk flexure (DEM); ± = 1 sigma of the last window's mean (every force sample through the "
                       "same chain) in a one-bed run, the SE of the mean over the beds in a multi-bed run "
                       "(beds.outputs); rubber_range = E' 5-15 MPa, tan delta 0.05-0.25 "
                       "(assumed, docs/belt-section.md) and the carcass's assumed loss, not in the ±; "
                       "f_equivalent = sum / (g (2 q_B + q_G)) (DIN 22101 / ISO 5048 without q_RO, q_RU): "
                       "return strand and idler bearings/seals are not in the sum (docs/energy.md)"})
        return out
