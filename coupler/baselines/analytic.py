"""Analytic baselines for the conveyor case (numpy only; SI units: m, kg, s, N, Pa).

Angles are passed in degrees and the argument names say so (``lam_deg``, ``beta_deg``),
because the standards state them in degrees (VDI 2341's f_G = 0.5 + 0.005 λ[°]).

Contents ("reconstruction" marks what is not from a standard):
- :func:`din_cross_section`, :func:`capacity` — DIN 22101 load cross-section and flow;
- :func:`surcharge_equivalent_angle` — circular surcharge → DIN equivalent angle β;
- :func:`vdi_load_split` — VDI 2341 load split on a three-roll set;
- :func:`string_sag`, :func:`catenary_sag`, :func:`din_min_tension` — sag between idlers;
- :func:`krause_hettler` — a Krause/Hettler *type* lateral-pressure model (a
  RECONSTRUCTION) giving the eight bearing loads of the seed's Table 1;
- :data:`SEED_TABLE1`, :func:`seed_scene_params`, :func:`baseline_table`,
  :func:`format_baseline_table` — what the conveyor case prints beside the simulation.

Sources, the model's derivation, the axis convention of the bearing loads (that of
``coupler.baselines.bearing_loads``) and the reference numbers: docs/analytic-baselines.md.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from adapters.interfaces import G  # m/s², the value DIN 22101 uses

#: The seed paper's Table 1 (bearing loads in N after ≈12.5 s simulated time; B = 0.8 m,
#: a = 1 m, λ = 30°, v = 2 m/s, ρ = 1400 kg/m³, A_th = 0.07 m²). Source: Dratt et al.,
#: Bulk Solids Europe 2012, section 3.1 (docs/analytic-baselines.md).
SEED_TABLE1 = {
    "krause_hettler": {"Fr1a": 62.0, "Fr1b": 244.0, "Fa1": -26.0, "Fr2a": 352.0, "Fr2b": 352.0,
                       "Fr3a": 62.0, "Fr3b": 244.0, "Fa3": 26.0},
    "fem_dem": {"Fr1a": 83.0, "Fr1b": 203.0, "Fa1": -20.0, "Fr2a": 379.0, "Fr2b": 378.0,
                "Fr3a": 81.0, "Fr3b": 199.0, "Fa3": 21.0},
}


# --------------------------------------------------------------------------- DIN 22101
@dataclass(frozen=True)
class CrossSection:
    B: float  # belt width [m]
    l_M: float  # centre roll length [m]
    lam_deg: float  # troughing angle [°]
    beta_deg: float  # equivalent surcharge angle [°]
    b: float  # usable width [m]
    top_width: float  # width of the fill at the trough's edge level [m]
    A1: float  # trough part [m²]
    A2: float  # surcharge part [m²]
    A: float  # total [m²]


def usable_width(B: float) -> float:
    """DIN 22101 usable belt width b = 0.9 B − 0.05 m, valid for B ≤ 2 m. Source: DIN 22101
    (as implemented in mdVoith/eytelwein; docs/analytic-baselines.md)."""
    if not 0.0 < B <= 2.0:
        raise ValueError(f"b = 0.9 B - 0.05 holds for 0 < B <= 2 m, got B = {B}")
    return 0.9 * B - 0.05


def din_cross_section(B: float, l_M: float, lam_deg: float, beta_deg: float) -> CrossSection:
    """DIN 22101 theoretical load cross-section of a three-roll set (centre roll l_M, wings
    at the troughing angle λ), equivalent surcharge angle β. Source: DIN 22101 (via
    mdVoith/eytelwein; docs/analytic-baselines.md):

        b  = 0.9 B − 0.05
        A1 = [l_M + (b − l_M)/2 · cos λ] · (b − l_M)/2 · sin λ
        A2 = [l_M + (b − l_M) cos λ]² · tan β / 4
        A  = A1 + A2

    (the roll gap is ignored, as in DIN 22101; straight surcharge lines at β)."""
    b = usable_width(B)
    if not 0.0 < l_M < b:
        raise ValueError("centre roll must be shorter than the usable width")
    lam, beta = math.radians(lam_deg), math.radians(beta_deg)
    w = (b - l_M) / 2.0
    A1 = (l_M + w * math.cos(lam)) * w * math.sin(lam)
    top = l_M + (b - l_M) * math.cos(lam)
    A2 = top ** 2 * math.tan(beta) / 4.0
    return CrossSection(B, l_M, lam_deg, beta_deg, b, top, A1, A2, A1 + A2)


def surcharge_equivalent_angle(theta_deg: float) -> float:
    """Equivalent (straight-line) surcharge angle β [°] of a circular-arc surcharge meeting
    the fill edges at the angle θ: equal areas, w² tan β / 4 = R² (θ − sin θ cos θ) with
    R = w / (2 sin θ), i.e. tan β = (θ − sin θ cos θ) / sin² θ. Derived (circle segment
    geometry); θ = 25° → β = 16.6° (docs/analytic-baselines.md)."""
    t = math.radians(theta_deg)
    return math.degrees(math.atan((t - math.sin(t) * math.cos(t)) / math.sin(t) ** 2))


def capacity(A: float, v: float, rho: float) -> dict:
    """Volume and mass flow of a load cross-section A [m²] at belt speed v [m/s] and bulk
    density ρ [kg/m³]: Q_V = A v, Q_m = A v ρ (DIN 22101, theoretical, filling factor 1).
    Returns SI values plus t/h for printing."""
    QV = A * v
    Qm = QV * rho
    return {"A": A, "v": v, "rho": rho, "volume_flow": QV, "mass_flow": Qm, "mass_flow_t_per_h": Qm * 3.6,
            "line_load": A * rho}


# --------------------------------------------------------------------------- VDI 2341
@dataclass(frozen=True)
class LoadSplit:
    f_G: float  # material share on the centre roll
    f_B: float  # belt share on the centre roll
    F_centre: float  # vertical load on the centre roll per station [N]
    F_wing: float  # vertical load on EACH wing roll per station [N]
    F_wing_normal: float  # its component normal to the wing roll, F_wing cos λ [N]
    F_total: float  # (m'_G + m'_B) g a [N]


def vdi_load_split(B: float, l_M: float, lam_deg: float, m_G: float, m_B: float, a: float,
                   g: float = G) -> LoadSplit:
    """Static roll loads of a three-roll set after VDI 2341 (via mdVoith/eytelwein):
    material share on the centre roll f_G = 0.5 + 0.005 λ[°], belt share
    f_B = (l_M + 0.020 m)/B; per station of pitch a the centre roll carries
    (f_G m'_G + f_B m'_B) g a and each wing ((1 − f_G) m'_G + (1 − f_B) m'_B) g a / 2
    (vertical loads; line loads m'_G, m'_B in kg/m). Dynamic/misalignment factors of the
    standard are not applied."""
    f_G = 0.5 + 0.005 * lam_deg
    f_B = (l_M + 0.020) / B
    Fc = (f_G * m_G + f_B * m_B) * g * a
    Fw = ((1.0 - f_G) * m_G + (1.0 - f_B) * m_B) * g * a / 2.0
    return LoadSplit(f_G, f_B, Fc, Fw, Fw * math.cos(math.radians(lam_deg)), (m_G + m_B) * g * a)


# --------------------------------------------------------------------------- sag
def string_sag(q: float, a: float, T) -> np.ndarray | float:
    """Mid-span sag of a string (membrane, no bending stiffness) under the line load q
    [N/m] over the span a [m] at tension T [N]: h = q a² / (8 T). Textbook; DIN 22101's
    sag relation. Vectorised over T."""
    return q * a ** 2 / (8.0 * np.asarray(T, float)) if np.ndim(T) else q * a ** 2 / (8.0 * T)


def catenary_sag(q: float, a: float, T, tension_at: str = "mid") -> np.ndarray | float:
    """Exact mid-span sag [m] of a span a [m] under q [N/m] per belt length at tension T [N]
    (textbook; vectorised over T). ``tension_at``: where T acts —
    ``"mid"``: T is the horizontal tension H, h = (H/q)(cosh(q a / 2H) − 1), larger than the
    parabola by ≈ (q a / T)² / 48; ``"idler"``: T = H cosh(q a / 2H) at the supports;
    ``"dead_end"``: the belt length a between the supports is fixed and the horizontal tension
    is the dead T, h = (T/q)(sqrt(1 + (q a / 2T)²) − 1) (coupler/baselines/shell_validity.py)."""
    if np.ndim(T):
        return np.array([catenary_sag(q, a, t, tension_at) for t in np.asarray(T, float).tolist()])
    if tension_at == "dead_end":
        return T / q * (math.sqrt(1.0 + (q * a / (2.0 * T)) ** 2) - 1.0)
    if tension_at == "mid":
        H = T
    elif tension_at == "idler":
        # T = H cosh(q a / 2H): fixed point iteration converges fast for beta < 1
        H = T
        for _ in range(200):
            H_new = T / math.cosh(q * a / (2.0 * H))
            if abs(H_new - H) < 1e-15 * T:
                break
            H = H_new
    else:
        raise ValueError("tension_at is 'idler', 'mid' or 'dead_end'")
    return H / q * (math.cosh(q * a / (2.0 * H)) - 1.0)


def din_min_tension(m_G: float, m_B: float, a: float, sag_ratio: float, g: float = G) -> float:
    """DIN 22101 minimum belt tension for a permitted sag ratio s = h/a:
    T_min = (m'_B + m'_G) g a / (8 s) [N] (docs/analytic-baselines.md)."""
    return (m_B + m_G) * g * a / (8.0 * sag_ratio)


# --------------------------------------------------------------------------- Krause/Hettler type
@dataclass(frozen=True)
class KHParams:
    """Parameters of :func:`krause_hettler` (SI, angles in degrees).

    Geometry as in ``meshes.belt_geometry.belt_mesh``: the belt folds at the developed
    coordinate |s| = c = l_M/2 + gap/2, the wing roll carries it for
    c + gap/2 <= |s| <= c + gap/2 + l_W; bearings at the roll ends moved inward by
    ``bearing_inset``.
    k default 1.5: see docs/analytic-baselines.md."""
    B: float = 0.8  # belt width [m]
    l_M: float = 0.315  # centre roll length [m]
    l_W: float | None = None  # wing roll length [m] (None: = l_M, DIN 15207 equal rolls)
    lam_deg: float = 30.0  # troughing angle [°]
    gap: float = 0.020  # roll gap in the developed belt coordinate [m] (VDI 2341's 20 mm)
    a: float = 1.0  # idler pitch [m]
    rho: float = 1400.0  # bulk density [kg/m³]
    k: float = 1.5  # lateral pressure ratio σ_h/σ_v [-]
    m_B: float = 26.4  # belt line load [kg/m] (33 kg/m² ST2500 × 0.8 m)
    surcharge: str = "arc"  # "arc" (circular, angle theta_deg) or "line" (straight, beta_deg)
    theta_deg: float = 25.0  # surcharge angle of the arc [°] (the seed rig's CEMA 25°)
    beta_deg: float = 15.0  # straight-line surcharge angle [°]
    bearing_inset: float = 0.0  # bearing distance from each roll end [m]
    g: float = G
    n_gauss: int = 48  # Gauss–Legendre points per smooth segment


@dataclass
class KHResult:
    params: KHParams
    bearing: dict  # Fr1a, Fr1b, Fa1, Fr2a, Fr2b, Fa2, Fr3a, Fr3b, Fa3 [N]
    roll_force: dict  # roll -> (3,) resultant load ON the roll [N]
    vertical: dict  # roll -> downward load component [N]
    A: float  # material cross-section used [m²]
    A_trough: float
    A_surcharge: float
    m_G: float  # material line load ρ A [kg/m]
    W_total: float  # (m'_G + m'_B) g a [N]
    wetted_wing: float  # wetted length on each wing roll [m]
    wing_outer_share: float  # Fr1a / (Fr1a + Fr1b)
    centre_share: float  # vertical load on roll 2 / W_total
    extra: dict = field(default_factory=dict)


def _profile(s, c, lam):
    """(y, z) of the belt at developed coordinate s (fold at |s| = c)."""
    s = np.asarray(s, float)
    o = np.maximum(np.abs(s) - c, 0.0)
    return np.sign(s) * (np.minimum(np.abs(s), c) + o * math.cos(lam)), o * math.sin(lam)


def krause_hettler(p: KHParams | None = None, **kw) -> KHResult:
    """Bearing loads of a three-roll idler station from a Krause/Hettler TYPE lateral
    pressure model — a RECONSTRUCTION (the original, Krause & Hettler [7] of the seed paper,
    could not be read; the details are ours).

    Trough filled to the DIN usable width plus a surcharge (arc or straight lines);
    σ_v = ρ g z, σ_h = k σ_v acting on the belt, which passes them and its own weight on
    to the roll under it (lever rule over the roll gaps); bearing loads by moment balance
    over each roll's bearing span, resolved as in ``coupler.baselines.bearing_loads``. Vertical
    equilibrium holds exactly for any k. The model, its assumptions and the choice of the
    default k = 1.5: docs/analytic-baselines.md ("Krause/Hettler type lateral-pressure
    model").
    """
    p = KHParams(**kw) if p is None else (KHParams(**{**asdict(p), **kw}) if kw else p)
    lam = math.radians(p.lam_deg)
    lW = p.l_M if p.l_W is None else p.l_W
    half_lM, gap = p.l_M / 2.0, p.gap
    c = half_lM + gap / 2.0
    s_w0 = half_lM + gap  # inner end of the wing roll (developed)
    s_w1 = s_w0 + lW  # outer end
    b = usable_width(p.B)
    sb, sB = b / 2.0, p.B / 2.0
    if not s_w0 < sb:
        raise ValueError("the fill (usable width) does not reach the wing rolls")
    if sb > s_w1 or sB > s_w1 + 1e-12:
        raise ValueError("belt or fill wider than the rolls")
    # fill level and free surface
    h1 = (sb - c) * math.sin(lam)
    ye = c + (sb - c) * math.cos(lam)  # half top width
    A_tr = (c + ye) * h1
    if p.surcharge == "arc":
        th = math.radians(p.theta_deg)
        R = ye / math.sin(th)
        zc = h1 - R * math.cos(th)
        A_su = R * R * (th - math.sin(th) * math.cos(th))

        def z_surf(y):
            return zc + np.sqrt(R * R - y * y)
    elif p.surcharge == "line":
        tb = math.tan(math.radians(p.beta_deg))
        A_su = ye * ye * tb

        def z_surf(y):
            return h1 + (ye - np.abs(y)) * tb
    else:
        raise ValueError("surcharge must be 'arc' or 'line'")
    A = A_tr + A_su
    m_G = p.rho * A
    wB = p.m_B / p.B * p.g  # belt weight per developed width and length [N/m²]
    xg, wg = np.polynomial.legendre.leggauss(p.n_gauss)

    def loads(s0, s1, with_material):
        """Quadrature points s (n,) and load vectors ON the belt (n, 3) per station."""
        s = 0.5 * (s1 - s0) * xg + 0.5 * (s1 + s0)
        w = 0.5 * abs(s1 - s0) * wg * p.a
        y, zb = _profile(s, c, lam)
        o = np.abs(s) > c + 1e-15
        ny = np.where(o, -np.sign(s) * math.sin(lam), 0.0)
        nz = np.where(o, math.cos(lam), 1.0)
        f = np.zeros((len(s), 3))
        if with_material:
            sv = p.rho * p.g * (z_surf(y) - zb)
            f[:, 1] -= p.k * sv * ny
            f[:, 2] -= sv * nz
        f[:, 2] -= wB
        return s, f * w[:, None]

    def pieces(s0, s1):
        """Split [s0, s1] (0 <= s0 < s1) at the wetted edge; yields (a, b, material?)."""
        out = []
        if s0 < sb:
            out.append((s0, min(s1, sb), True))
        if s1 > sb:
            out.append((max(s0, sb), s1, False))
        return out

    rolls = {}
    for side in (1.0, -1.0):  # +1: left (y > 0, roll 1), -1: right (roll 3)
        wing = 1 if side > 0 else 3
        pts = {2: [], wing: []}  # (s, force) lists per roll

        def add(roll, s, f):
            pts[roll].append((np.asarray(s, float), np.asarray(f, float)))

        def seg(s0, s1):
            for a0, a1, mat in pieces(s0, s1):
                for u0, u1 in ((a0, min(a1, c)), (max(a0, c), a1)):  # split at the fold
                    if u1 > u0:
                        yield loads(side * u0, side * u1, mat)  # exact mirror images

        for s, f in seg(0.0, half_lM):  # centre roll (this half)
            add(2, s, f)
        for s, f in seg(half_lM, s_w0):  # gap: lever rule between the roll ends
            t = (np.abs(s) - half_lM) / gap
            add(2, np.full_like(s, side * half_lM), f * (1.0 - t)[:, None])
            add(wing, np.full_like(s, side * s_w0), f * t[:, None])
        for s, f in seg(s_w0, sB):  # wing roll
            add(wing, s, f)
        for r, lst in pts.items():
            rolls.setdefault(r, []).extend(lst)

    bearing, roll_force, vertical = {}, {}, {}
    ends = {2: (-half_lM, half_lM), 1: (s_w0, s_w1), 3: (-s_w1, -s_w0)}
    for r in (1, 2, 3):
        s = np.concatenate([q[0] for q in rolls[r]])
        # the belt passes its load on to the roll: load ON the roll = load on the belt
        # (= − the roll's reaction on the belt, as in coupler.baselines.bearing_loads)
        F = np.concatenate([q[1] for q in rolls[r]])
        e0, e1 = ends[r]
        P0 = np.array([0.0, *_profile(e0, c, lam)])
        P1 = np.array([0.0, *_profile(e1, c, lam)])
        ax = (P1 - P0) / np.linalg.norm(P1 - P0)  # positive y component
        if r == 1 or r == 2:
            pa, pb = P1 - p.bearing_inset * ax, P0 + p.bearing_inset * ax
        else:
            pa, pb = P0 + p.bearing_inset * ax, P1 - p.bearing_inset * ax
        y, z = _profile(s, c, lam)
        X = np.column_stack([np.zeros_like(y), y, z])
        span = float((pa - pb) @ ax)
        xi = (X - pb) @ ax
        Ftot = F.sum(axis=0)
        fr = F - np.outer(F @ ax, ax)
        Ra = (xi[:, None] * fr).sum(axis=0) / span
        Rb = fr.sum(axis=0) - Ra
        bearing[f"Fr{r}a"], bearing[f"Fr{r}b"] = float(np.linalg.norm(Ra)), float(np.linalg.norm(Rb))
        bearing[f"Fa{r}"] = float(Ftot @ ax)
        roll_force[r], vertical[r] = Ftot, float(-Ftot[2])
    W = (m_G + p.m_B) * p.g * p.a
    return KHResult(p, bearing, roll_force, vertical, A, A_tr, A_su, m_G, W, sb - s_w0,
                    bearing["Fr1a"] / (bearing["Fr1a"] + bearing["Fr1b"]), vertical[2] / W)


# --------------------------------------------------------------------------- the case's table
def seed_scene_params(**overrides) -> dict:
    """The seed's scene (section 3.1, Table 1; docs/analytic-baselines.md) as parameters for
    :func:`baseline_table`. Belt: ST2500 with 8 + 6 mm covers ≈ 33 kg/m²
    → m'_B = 33 × 0.8 = 26.4 kg/m. Tensions: the seed rig's 5–25 kN range."""
    d = dict(B=0.8, l_M=0.315, l_W=None, lam_deg=30.0, gap=0.020, a=1.0, rho=1400.0, v=2.0,
             k=1.5, belt_mass_per_area=33.0, surcharge="arc", theta_deg=25.0, beta_deg=15.0,
             tensions=(5e3, 10e3, 15e3, 20e3, 25e3), sag_ratio=0.01, bearing_inset=0.0)
    d.update(overrides)
    return d


def baseline_table(params: dict) -> dict:
    """Everything the conveyor case prints beside the simulation, from ``params`` (keys as
    in :func:`seed_scene_params`; ``m_B`` [kg/m] may be given instead of
    ``belt_mass_per_area`` [kg/m²]). DIN 22101 cross-section (straight surcharge at the
    equivalent angle of the arc when ``surcharge == 'arc'``) and capacity; VDI 2341 split
    with m'_G = ρ A of the Krause/Hettler section; string and catenary sag over the
    tensions; DIN minimum tension for ``sag_ratio``; Krause/Hettler type bearing loads
    (reconstruction); the seed's Table 1."""
    P = seed_scene_params(**params)
    m_B = float(P["m_B"]) if "m_B" in P else P["belt_mass_per_area"] * P["B"]
    beta = surcharge_equivalent_angle(P["theta_deg"]) if P["surcharge"] == "arc" else P["beta_deg"]
    din = din_cross_section(P["B"], P["l_M"], P["lam_deg"], beta)
    kh = krause_hettler(KHParams(B=P["B"], l_M=P["l_M"], l_W=P["l_W"], lam_deg=P["lam_deg"], gap=P["gap"],
                                 a=P["a"], rho=P["rho"], k=P["k"], m_B=m_B, surcharge=P["surcharge"],
                                 theta_deg=P["theta_deg"], beta_deg=P["beta_deg"],
                                 bearing_inset=P["bearing_inset"]))
    m_G = kh.m_G
    vdi = vdi_load_split(P["B"], P["l_M"], P["lam_deg"], m_G, m_B, P["a"])
    q = (m_G + m_B) * G
    T = np.asarray(P["tensions"], float)
    return {
        "params": {k: (list(v) if isinstance(v, tuple) else v) for k, v in P.items()},
        "din22101": {**asdict(din), **{f"capacity_{k}": v for k, v in capacity(din.A, P["v"], P["rho"]).items()
                                        if k not in ("A", "v", "rho")}},
        "vdi2341": {**asdict(vdi), "m_G": m_G, "m_B": m_B},
        "sag": {"q": q, "a": P["a"], "T": T.tolist(), "string": string_sag(q, P["a"], T).tolist(),
                "catenary": catenary_sag(q, P["a"], T).tolist(),
                "T_min_din": din_min_tension(m_G, m_B, P["a"], P["sag_ratio"]), "sag_ratio": P["sag_ratio"]},
        "krause_hettler": {"bearing": kh.bearing, "A": kh.A, "m_G": m_G, "m_B": m_B, "k": P["k"],
                           "vertical": {str(r): v for r, v in kh.vertical.items()}, "W_total": kh.W_total,
                           "centre_share": kh.centre_share, "wing_outer_share": kh.wing_outer_share,
                           "wetted_wing": kh.wetted_wing, "reconstruction": True},
        "seed_table1": SEED_TABLE1,
    }


def format_baseline_table(table: dict, simulated: dict | None = None, simulated_se: dict | None = None,
                          seed_columns: bool = True, simulated_label: str = "simulation",
                          se_label: str = "± standard error", se_note: str | None = None) -> str:
    """Plain-text report of :func:`baseline_table`, with the bearing loads side by side:
    this model (Krause/Hettler type, reconstruction), Table 1's Krause/Hettler and FEM–DEM
    rows (``seed_columns``: only where the scene is the seed's), and optionally ``simulated``
    (a dict with the Table 1 keys, e.g. one station of ``coupler.baselines.bearing_loads.bearing_loads``)
    with its errors ``simulated_se`` (column ``se_label``, explained by ``se_note``)."""
    d, v, s, kh = table["din22101"], table["vdi2341"], table["sag"], table["krause_hettler"]
    L = ["Analytic baselines (SI units)",
         f"DIN 22101: b = {d['b']:.3f} m, A1 = {d['A1']:.5f} m², A2 = {d['A2']:.5f} m² "
         f"(β = {d['beta_deg']:.1f}°), A = {d['A']:.5f} m², Q_V = {d['capacity_volume_flow']:.4f} m³/s, "
         f"Q_m = {d['capacity_mass_flow']:.1f} kg/s = {d['capacity_mass_flow_t_per_h']:.1f} t/h",
         f"VDI 2341: f_G = {v['f_G']:.3f}, f_B = {v['f_B']:.3f}; m'_G = {v['m_G']:.2f} kg/m, "
         f"m'_B = {v['m_B']:.2f} kg/m: centre {v['F_centre']:.1f} N, each wing {v['F_wing']:.1f} N "
         f"(vertical), total {v['F_total']:.1f} N per station",
         f"Sag q a²/(8T), q = {s['q']:.1f} N/m, a = {s['a']:.2f} m: " + ", ".join(
             f"T = {t / 1e3:g} kN: {h * 1e3:.2f} mm" for t, h in zip(s["T"], s["string"]))
         + f"; DIN T_min for h/a = {s['sag_ratio']:g}: {s['T_min_din'] / 1e3:.2f} kN",
         f"Krause/Hettler type (RECONSTRUCTION, k = {kh['k']:g}, A = {kh['A']:.5f} m²): centre roll "
         f"{100 * kh['centre_share']:.1f} % of the vertical load, wing outer/inner split "
         f"{kh['wing_outer_share']:.2f}",
         ""]
    cols = [("this model (K/H type)", kh["bearing"])]
    if seed_columns:
        cols += [("Table 1 Krause/Hettler", SEED_TABLE1["krause_hettler"]), ("Table 1 FEM-DEM", SEED_TABLE1["fem_dem"])]
    if simulated is not None:
        cols.append((simulated_label, simulated))
    if simulated_se is not None:
        cols.append((se_label, simulated_se))
    w = [max(24, len(n) + 2) for n, _ in cols]
    L.append(f"{'bearing load [N]':<18}" + "".join(f"{n:>{wi}}" for (n, _), wi in zip(cols, w)))
    for key in SEED_TABLE1["fem_dem"]:  # Table 1's loads in its order (the conveyor's TABLE1_KEYS)
        L.append(f"{key:<18}" + "".join(f"{float(c[key]):>{wi}.1f}" if c.get(key) is not None else f"{'-':>{wi}}"
                                         for (_, c), wi in zip(cols, w)))
    if simulated_se is not None:
        L.append(se_note or "standard error: 1 sigma of the window mean from the force samples' time series, "
                 "autocorrelation accounted for (coupler/statistics/statistics.py)")
    return "\n".join(L)
