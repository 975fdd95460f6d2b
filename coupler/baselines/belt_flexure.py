"""Belt flexure resistance: what the belt dissipates running through its deflected shape (numpy only, SI).

The deflected shape between idlers stands still in space while the belt runs through it at
speed V: every material line (fixed position s across the belt) sees its generalised
strains e(x) = (eps11, eps22, 2 eps12, kappa11, kappa22, 2 kappa12, gamma13, gamma23) as a
history periodic over the covered length L (one pitch, or the FE cell of several spans).
The mean over L is a constant strain (the pre-tension, the trough's set shape): it does not
cycle and dissipates nothing. Each harmonic n (wavelength L/n) of the rest is a strain
cycle; with a section loss stiffness K'' (loss factor x stiffness, constant over the
harmonics' frequencies n V / L) one cycle dissipates pi eps_n . K'' . eps_n per area
(eps_n the harmonic's real amplitude), and per metre of travel harmonic n makes n / L
cycles. The resistance per metre of conveyor (force per length, N/m) is therefore

    F' = sum_strips w_s  sum_{n>=1} 4 pi n Re(c_n^H K'' c_n) / L,
    c_n = (1/L) int_0^L e(x) exp(-2 pi i n x / L) dx        (complex Fourier coefficients)

(w_s the width a strip stands for). For a single harmonic this is the textbook
loss factor x 2 pi x peak cyclic strain energy per cycle; for the peaked curvature at the
idlers the higher harmonics weigh more than their share of the energy (derivation and the
FE arrays to pass: docs/energy.md).

K'' = Lambda K Lambda with Lambda = diag(sqrt(eta_i)): loss factors per strain component
(membrane L/T/shear, bending L/T/twist, transverse shear), a congruence of the section
stiffness K = [[A, B, 0], [B, D, 0], [0, 0, S]], so positive semi-definite for any eta >= 0
(the coupling B gets the geometric mean of its components' factors).

API::

    section_stiffness(A, B, D, S) -> K (8, 8)
    loss_factors(membrane_L, membrane_T, membrane_shear, bending_L, bending_T, twist, shear) -> (8,)
    resistance(E, x_weights, s_weights, K, eta, length, n_max=None) -> FlexureResistance
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

N_STRAIN = 8
COMPONENTS = ("eps11", "eps22", "2eps12", "kappa11", "kappa22", "2kappa12", "gamma13", "gamma23")
GROUPS = {"membrane": slice(0, 3), "bending": slice(3, 6), "shear": slice(6, 8)}


def section_stiffness(A, B, D, S) -> np.ndarray:
    """8x8 generalised section stiffness on (eps, kappa, gamma), Voigt, engineering shear."""
    K = np.zeros((N_STRAIN, N_STRAIN))
    K[:3, :3], K[:3, 3:6], K[3:6, :3], K[3:6, 3:6] = A, B, np.asarray(B).T, D
    K[6:, 6:] = S
    return K


def loss_factors(membrane_L, membrane_T, membrane_shear, bending_L, bending_T, twist, shear) -> np.ndarray:
    """Loss factor per strain component, in COMPONENTS order (shear: both transverse shears)."""
    eta = np.array([membrane_L, membrane_T, membrane_shear, bending_L, bending_T, twist, shear, shear], float)
    if np.any(eta < 0):
        raise ValueError(f"loss factors must be >= 0, got {eta}")
    return eta


def loss_stiffness(K, eta) -> np.ndarray:
    """K'' = Lambda K Lambda, Lambda = diag(sqrt(eta)); eta a scalar or (8,)."""
    lam = np.sqrt(np.broadcast_to(np.asarray(eta, float), (N_STRAIN,)))
    return lam[:, None] * np.asarray(K, float) * lam[None, :]


@dataclass
class FlexureResistance:
    per_metre_N_per_m: float  # resistance per metre of conveyor
    by_group_N_per_m: dict  # membrane / bending / shear parts (the coupling B split half-half)
    cyclic_energy_J: float  # 1/2 int e_c.K.e_c over the covered area (the cyclic part of the strain energy)
    cyclic_energy_by_group_J: dict
    naive_per_metre_N_per_m: float  # 4 pi sum_groups eta U_c / L^2, i.e. as if all of it were the first harmonic
    harmonics: int
    spectrum_N_per_m: np.ndarray = field(repr=False)  # (n_max,) contribution of each harmonic


def _group_parts(Q: np.ndarray) -> dict:
    """Split a quadratic form's 8x8 matrix into group totals; membrane-bending coupling halved."""
    m, b, s = GROUPS["membrane"], GROUPS["bending"], GROUPS["shear"]
    cpl = float(np.sum(Q[m, b]) + np.sum(Q[b, m]))
    return {"membrane": float(np.sum(Q[m, m])) + 0.5 * cpl, "bending": float(np.sum(Q[b, b])) + 0.5 * cpl,
            "shear": float(np.sum(Q[s, s]))}


def resistance(E, x, x_weights, s_weights, K, eta, length: float, n_max: int | None = None) -> FlexureResistance:
    """Flexure resistance per metre of conveyor from generalised strains sampled over the covered length.

    E: (n_x, n_s, 8) strains at positions x along the belt (any points in one period
    [x0, x0 + length), e.g. Gauss points of a structured mesh) and n_s material lines across;
    x (n_x,) shared by the lines, or (n_x, n_s) each line its own; x_weights likewise, (n_x,) or
    (n_x, n_s): quadrature weights along x (each line's sum = length); s_weights (n_s,): width
    each line stands for [m]; K (8, 8) section stiffness; eta: loss factor(s), scalar or (8,);
    n_max: highest harmonic (default: n_x // 2, what the sampling resolves)."""
    E = np.asarray(E, float)
    ws = np.asarray(s_weights, float)
    if E.ndim != 3 or E.shape[1:] != (len(ws), N_STRAIN):
        raise ValueError(f"E must be (n_x, n_s, 8) with n_s = {len(ws)}, got {E.shape}")
    shape = E.shape[:2]
    try:
        x, wx = (np.broadcast_to(np.asarray(v, float).reshape(len(v), -1), shape) for v in (x, x_weights))
    except ValueError:
        raise ValueError(f"x and x_weights must be (n_x,) or (n_x, n_s) = {shape}, got "
                         f"{np.shape(x)} and {np.shape(x_weights)}") from None
    sums = wx.sum(axis=0)
    if np.any(np.abs(sums - length) > 1e-9 * length):
        raise ValueError(f"x_weights sum to {sums.min():g}-{sums.max():g} m, not the covered length {length:g} m")
    n_max = shape[0] // 2 if n_max is None else int(n_max)
    K = np.asarray(K, float)
    Kpp = loss_stiffness(K, eta)
    n = np.arange(1, n_max + 1)
    ph = np.exp(-2j * np.pi * n[:, None, None] * x[None] / length) * wx[None] / length  # (n_max, n_x, n_s)
    # Fourier coefficients, line by line: (n_s, n_max, n_x) @ (n_s, n_x, 8) -> (n_max, n_s, 8)
    c = np.matmul(ph.transpose(2, 0, 1), E.transpose(1, 0, 2).astype(complex)).transpose(1, 0, 2)
    # per harmonic: sum_s w_s Re(c^H K'' c)
    quad = ((c.conj() @ Kpp) * c).real.sum(axis=2) @ ws
    spectrum = 4.0 * np.pi * n * quad / length
    # cyclic part and its strain energy
    mean = np.einsum("xs,xsi->si", wx, E) / length
    Ec = E - mean[None]
    C = ((wx * ws[None, :])[..., None] * Ec).reshape(-1, N_STRAIN).T @ Ec.reshape(-1, N_STRAIN)  # int e_c e_c^T dA
    U = 0.5 * float(np.sum(K * C))
    U_by = {k: 0.5 * v for k, v in _group_parts(K * C).items()}
    naive = 4.0 * np.pi * 0.5 * float(np.sum(Kpp * C)) / length ** 2
    # group split of the dissipation: the split is linear in the matrix, so the harmonics'
    # matrices are summed with their weights 4 pi n / L first and split once
    a = (4.0 * np.pi * n / length)[:, None] * ws[None, :]  # (n_max, n_s)
    Cw = ((a[..., None] * c.conj()).reshape(-1, N_STRAIN).T @ c.reshape(-1, N_STRAIN)).real
    by = _group_parts(Kpp * Cw)
    return FlexureResistance(float(spectrum.sum()), by, U, U_by, naive, n_max, spectrum)
