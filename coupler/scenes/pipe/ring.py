"""The pipe belt's cross-section in closed form: a curved beam on six unilateral point supports.

Plane strain, per metre along the pipe (kappa11 = eps11 = 0): the section's bending stiffness
EI = D22 [N m], optionally its hoop stiffness EA = A22 [N/m] (default: inextensible), own
weight q = mass_per_area g per metre of developed belt [N/m^2 = N/m per m], the rolls as line
supports along x (coupler/scenes/pipe/geometry.py, ``rolls_as_lines``). Angles as in
geometry.py: theta = atan2(z, y), the bottom -pi/2.

The belt is the open spiral of geometry.py, unwrapped angle psi from the inner layer's free edge
psi0 = th1 = pi/2 - phi/2 to the outer layer's free edge th1 + 2 pi + phi, on the centreline
r(psi) = R (inner layer and single part), rising by ``layer_offset`` over ``step_angle`` before
th1 + 2 pi (geometry.py's step), R + layer_offset on the outer layer. layer_offset = 0 (and
step_angle = 0) is the thin ring: both layers on radius R.

Method (flexibility / unit-load, bending and optional hoop strain, no transverse shear):
clamp the spiral at psi0 (a reference: its rigid motion ry, rz, rphi are unknowns); every force on
it is a load: weight, the forming couples, the six roll forces R_k n_k (n_k from the roll into
the belt), the overlap's links, one tangential restraint. The moment and the axial force at
psi are the statics of everything beyond psi (exact expressions: point forces, couples, and the
weight integrated by Gauss-Legendre quadrature on each smooth piece), the displacement of a
point p is
    u(p) = integral_psi0^p [ M/EI  e_x x (x_p - x) + N/EA t ] ds,   phi(p) = integral M/EI ds,
by 32-point Gauss-Legendre quadrature between consecutive load points (the integrands are
smooth there: error at round-off). Unknowns: roll forces, link forces, the restraint force,
ry, rz, rphi; equations: a contact condition per active roll (n_k . u = gap), per active link,
the restraint (tangential displacement 0), and the ring's equilibrium (Fy, Fz, Mx). Rolls push,
never pull: an active set (a roll with R_k < 0 is released, a released roll that the belt
would penetrate is taken back) iterated to a fixed point.

The forming prestress: a flat belt bent to radius R carries M0 = EI/R (its curvature 1/R, the
stress-free curvature 0), uniform over every layer (``forming_profile="uniform"``: the step and
the outer layer included); ``"cylinder"``: M0 cos^2(tilt) where the centreline leaves the
cylinder (the step), what the shell's ``cylinder_forming_curvature(mesh, ..., radius=R)`` puts
on a tilted cell. A uniform moment is self-equilibrated (N = Q = 0, dM/ds = 0); only at a free
edge must the total moment vanish, so its equivalent load on the stress-free ring is a couple
that OPENS the belt: +M0 at the inner edge (start of the spiral), -M0 at the outer edge (and
dM_pre/ds along a varying prestress). Moments are vectors along +x, positive = curvature
increasing; M is the moment the part at larger psi exerts on the part at smaller psi,
M = EI dphi/ds: M_elastic = (statics of the real loads beyond psi) - M_pre(psi). The reported
``moment`` is the one layer's total M_elastic + M_pre (zero at a free edge; over the overlap
each layer has its own, at psi and psi + 2 pi).

Overlap models (the links join the inner layer at psi = th and the outer at th + 2 pi, on one
radius, for th at ``link_angles`` in the overlap):
- "none": a seamless closed ring of length 2 pi R (no overlap): the two ends are welded by one
  link (force and couple). No free edge, so the forming gives no load and no contact force at
  all: a uniformly bent closed ring is in equilibrium by itself.
- "sliding": radial links only (the layers slide freely, no friction), unilateral by default
  (``unilateral_links``: the layers may separate, never pull). With many bilateral links and
  layer_offset = 0 this is the ring bending with 2 EI over the overlap, each layer carrying its
  own hoop force, the layers free to rotate against each other about the axis.
- "welded": full links (force and couple, a rigid offset from inner to outer): over the overlap
  one section of thickness 2 t. Needs EA (inextensible layers welded one thickness apart cannot
  bend: the overlap would be rigid); with ``layer_offset`` = t it bends with 2 EI + EA t^2 / 2
  (8 EI for a homogeneous section); on the thin ring (offset 0) the weld has no arm: 2 EI with
  one hoop strain. The forming loads are the same two edge couples as when sliding (each
  layer was formed on its own, then joined: the overlap carries 2 M0): they do NOT cancel; the
  welded ring's forming contact forces are zero only if the prestress were uniform over a
  uniform stiffness, i.e. the seamless ring (or a composite formed as a whole with EI the same
  as the single layer's, which is no belt).
Layered sections (``coupling``, ``shear_stiffness``, ``forming_resultants``; docs/pipe-conveyor.md,
"The layered section"). A section unsymmetric through its thickness couples hoop force and bending:
N = EA eps + B kappa, M = B eps + EI kappa (plane strain, eps11 = kappa11 = 0: EA = A22, EI = D22,
B = -B22 of a section whose +z points into the pipe, the ring's kappa growing inwards). The unit-load
integrand takes (eps, kappa) = [[EA, B], [B, EI]]^-1 (N - N_pre, M - M_pre) and, with a transverse
shear stiffness S, the shear strain Q / S along the normal e_x x t (Timoshenko: u gains the integral
of Q/S n ds). The forming from flat is an initial strain (eps0, k0), its prestress (N_pre, M_pre) =
[[EA, B], [B, EI]] (eps0, k0) times the profile:
- bent about the mid-surface (eps0 = 0, the default): N_pre = B k0, M_pre = EI k0. A free edge must
  shed both; the hoop force released shortens the circumference by B k0 / EA (1.1 % for EP800/4:
  B k0 = 21.9 kN/m) -- a welded overlap keeps its length, so the ring shrinks off its rolls;
- formed without membrane force (eps0 = -B k0 / EA, what nothing pulling the belt round the pipe
  gives): N_pre = 0, M_pre = (EI - B^2 / EA) k0 = D22* k0. At a fixed hoop force the ring bends
  with D22* too (kappa = M / D22* - B N / (EA D22*)): to first order in t/R a ring of EI = D22*
  about its neutral line, B / EA outside the centreline. D22* = D22 - B22^2 / A22 = 4.096 N m for
  EP800/4 (D22 = 8.158 N m); with the Poisson couplings (N11 = 0 along the pipe instead of
  eps11 = 0: A22 - A12^2/A11, B22 - A12 B12/A11, D22 - B12^2/A11) D22* = 4.096 N m as well
  ((D - B A^-1 B)_22; 3e-5 apart).
The pipe can rotate about its axis on frictionless radial rolls; tangential restraints (at
``restraint_angles``, default one at the first roll's contact point) take what turns it (zero
for a mirror-symmetric load; the step makes the real belt slightly asymmetric).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

G = 9.81  # m/s^2, as adapters/interfaces.py
_XG, _WG = np.polynomial.legendre.leggauss(32)


@dataclass
class RingSolution:
    """Forces per metre of pipe [N/m]; moments [N m/m]; angles [rad]."""
    roll_angles: np.ndarray  # (K,)
    force: np.ndarray  # (K,) contact force of each roll on the belt, along its normal, >= 0
    active: np.ndarray  # (K,) bool: the roll touches
    roll_displacement: np.ndarray  # (K,) belt displacement along the roll normal (0 if touching, > 0 lifted), m
    link_angles: np.ndarray  # (L,)
    link_force: np.ndarray  # (L,) radial compression between the layers (sliding) or (L, 3) Fy, Fz, C (welded)
    link_active: np.ndarray  # (L,) bool
    restraint_force: np.ndarray  # (T,) tangential force at each restraint, N/m (along e_theta)
    psi: np.ndarray  # (n,) unwrapped spiral angle of the moment samples
    moment: np.ndarray  # (n,) total bending moment (forming prestress included)
    moment_elastic: np.ndarray  # (n,)
    weight: float  # belt weight per metre of pipe, N/m
    iterations: int

    def vertical_reaction(self) -> float:
        """Sum of the rolls' vertical force on the belt plus the restraint's, N/m (= weight)."""
        return float(np.sum(self.force * -np.sin(self.roll_angles))) + self._restraint_z

    _restraint_z: float = 0.0  # vertical part of the restraints' forces


class _Spiral:
    """Centreline r(psi) (cos psi, sin psi) of the spiral and its arc-length density."""

    def __init__(self, R, psi0, phi, offset, step):
        self.R, self.psi0, self.phi, self.offset, self.step = R, psi0, phi, offset, step
        self.psi_end = psi0 + 2 * math.pi + phi
        self.s0 = psi0 + 2 * math.pi - step  # start of the step

    def r(self, psi):
        psi = np.asarray(psi, float)
        if self.offset == 0.0:
            return np.full(psi.shape, self.R), np.zeros(psi.shape)
        if self.step <= 0.0:
            raise ValueError("ring: a layer_offset needs a step_angle > 0")
        u = np.clip((psi - self.s0) / self.step, 0.0, 1.0)
        inside = (psi > self.s0) & (psi < self.s0 + self.step)
        return (self.R + self.offset * (3 * u ** 2 - 2 * u ** 3),
                np.where(inside, self.offset * (6 * u - 6 * u ** 2) / self.step, 0.0))

    def point(self, psi):
        r, _ = self.r(psi)
        return np.stack([r * np.cos(psi), r * np.sin(psi)], axis=-1)

    def frame(self, psi):
        """Position (.., 2), unit tangent (.., 2), ds/dpsi (..)."""
        r, dr = self.r(psi)
        c, s = np.cos(psi), np.sin(psi)
        d = np.stack([dr * c - r * s, dr * s + r * c], axis=-1)
        g = np.linalg.norm(d, axis=-1)
        return np.stack([r * c, r * s], axis=-1), d / g[..., None], g


def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def ring_solution(radius: float, bending_stiffness: float, mass_per_area: float = 0.0,
                  overlap_model: str = "sliding", overlap_angle: float = 0.0,
                  forming: bool = True, weight: bool = True, roll_angles=None,
                  layer_offset: float = 0.0, step_angle: float = 0.0,
                  membrane_stiffness: float | None = None, unilateral_links: bool = True,
                  link_angles=None, n_links: int = 61, restraint_angles=None,
                  forming_radius: float | None = None, forming_profile: str = "uniform",
                  gaps=None, g: float = G, coupling: float = 0.0, shear_stiffness: float | None = None,
                  forming_resultants=None,
                  n_moment: int = 721, max_iterations: int = 2000) -> RingSolution:
    """Contact forces of the six rolls on the formed belt's cross-section (see the module doc).

    ``radius`` R: mid-surface radius of the single layer, m; ``bending_stiffness`` EI = D22, N m;
    ``mass_per_area`` kg/m^2; ``overlap_angle`` phi, rad (geometry.PipeMesh.overlap_angle; 0 with
    "none"); ``roll_angles`` default the hexagon with a roll at the bottom; ``gaps`` per roll, m
    (default 0); ``link_angles`` default ``n_links`` equally spaced over the overlap, both ends
    included; ``membrane_stiffness`` EA = A22, N/m (None: inextensible).

    A layered section (see "Layered sections" in the module doc): ``coupling`` B, N (N = EA eps +
    B kappa, M = B eps + EI kappa, kappa positive where the curvature grows, so B > 0 where the
    stiff carcass lies outside the mid-surface; needs EA), ``shear_stiffness`` S = S23, N/m (None:
    no transverse shear strain), ``forming_resultants`` (N0, M0) at the forming curvature 1/R_f
    (default (B, EI) / R_f: the flat belt bent about its mid-surface, eps = 0)."""
    R, EI = float(radius), float(bending_stiffness)
    if not (R > 0 and EI > 0 and mass_per_area >= 0):
        raise ValueError("ring: radius and bending_stiffness must be > 0, mass_per_area >= 0")
    if overlap_model not in ("none", "sliding", "welded"):
        raise ValueError(f"ring: overlap_model {overlap_model!r}; allowed: 'none', 'sliding', 'welded'")
    EA = None if membrane_stiffness is None else float(membrane_stiffness)
    Bc = float(coupling)
    if Bc and EA is None:
        raise ValueError("ring: a coupling B needs membrane_stiffness (the section's A22)")
    if EA is not None and not EA * EI > Bc ** 2:
        raise ValueError("ring: EA EI must exceed B^2 (a positive definite section)")
    S = None if shear_stiffness is None else float(shear_stiffness)
    if S is not None and not S > 0:
        raise ValueError("ring: shear_stiffness must be > 0 (or None: no shear strain)")
    if overlap_model == "welded" and EA is None:
        raise ValueError("ring: the welded overlap needs membrane_stiffness (inextensible welded layers are rigid)")
    phi = 0.0 if overlap_model == "none" else float(overlap_angle)
    if overlap_model != "none" and not (0 < phi < 2 * math.pi):
        raise ValueError("ring: overlap_angle must be in (0, 2 pi) with an overlap")
    if overlap_model == "none" and layer_offset != 0.0:
        raise ValueError("ring: the seamless ring has no layer offset")
    th = np.asarray(roll_angles if roll_angles is not None else
                    -math.pi / 2 + np.arange(6) * math.pi / 3, float)
    K = len(th)
    gap = np.zeros(K) if gaps is None else np.asarray(gaps, float)
    psi0 = math.pi / 2 - phi / 2
    sp = _Spiral(R, psi0, phi, float(layer_offset), float(step_angle))
    q = mass_per_area * g if weight else 0.0
    k_f = 1.0 / (R if forming_radius is None else float(forming_radius))
    N0, M0 = (Bc * k_f, EI * k_f) if forming_resultants is None else (float(v) for v in forming_resultants)
    if not forming:
        N0 = M0 = 0.0
    if forming_profile not in ("uniform", "cylinder"):
        raise ValueError(f"ring: forming_profile {forming_profile!r}; allowed: 'uniform', 'cylinder'")

    def profile(psi):
        if forming_profile == "uniform":
            return np.ones(np.shape(psi))
        r, dr = sp.r(psi)  # cylinder_forming_curvature's k22 = cos^2(tilt)/R on a tilted cell
        return r ** 2 / (r ** 2 + dr ** 2)

    def M_pre(psi):
        return M0 * profile(psi)

    # where each roll touches: the outermost layer at its angle
    a = psi0 + np.mod(th - psi0, 2 * math.pi)
    psi_roll = np.where(a < psi0 + phi - 1e-12, a + 2 * math.pi, a) if phi > 0 else a
    if overlap_model == "none":
        lk = np.zeros(0)
    else:
        lk = np.linspace(psi0, psi0 + phi, n_links) if link_angles is None else \
            psi0 + np.mod(np.asarray(link_angles, float) - psi0 + 1e-12, 2 * math.pi) - 1e-12
        lk = np.sort(lk)
        if np.any(lk < psi0 - 1e-9) or np.any(lk > psi0 + phi + 1e-9):
            raise ValueError("ring: link angles outside the overlap")
    ra = np.atleast_1d(np.asarray([th[0]] if restraint_angles is None else restraint_angles, float))
    a = psi0 + np.mod(ra - psi0, 2 * math.pi)
    psi_res = np.where((phi > 0) & (a < psi0 + phi - 1e-12), a + 2 * math.pi, a)
    e_res = np.stack([-np.sin(psi_res), np.cos(psi_res)], axis=1)

    # ---- unknowns: each a set of point actions (psi, Fy, Fz, C) on the spiral
    actions = []  # list of lists of (psi, fy, fz, c)
    kinds = []
    for k in range(K):
        n = -np.array([math.cos(th[k]), math.sin(th[k])])
        actions.append([(psi_roll[k], n[0], n[1], 0.0)])
        kinds.append(("roll", k))
    welded = overlap_model in ("welded", "none")
    if overlap_model == "none":
        link_pairs = [(psi0, psi0 + 2 * math.pi)]
    else:
        link_pairs = [(p, p + 2 * math.pi) for p in lk]
    for j, (pi_, po) in enumerate(link_pairs):
        xi_, xo = sp.point(pi_), sp.point(po)
        d = xo - xi_
        if welded:
            for comp in range(3):
                f = np.zeros(2)
                c = 0.0
                if comp < 2:
                    f[comp] = 1.0
                else:
                    c = 1.0
                # (F, C) on the outer end, (-F, -C - d x F) on the inner: a rigid link in equilibrium
                actions.append([(po, f[0], f[1], c), (pi_, -f[0], -f[1], -c - _cross(d, f))])
                kinds.append(("link", j, comp))
        else:
            e = np.array([math.cos(pi_), math.sin(pi_)])
            actions.append([(po, e[0], e[1], 0.0), (pi_, -e[0], -e[1], 0.0)])
            kinds.append(("link", j, 0))
    for i, (p, e) in enumerate(zip(psi_res, e_res)):
        actions.append([(p, e[0], e[1], 0.0)])
        kinds.append(("restraint", i))
    n_f = len(actions)

    # ---- quadrature between every action point
    brk = {psi0, sp.psi_end, sp.s0, sp.s0 + sp.step, psi0 + 2 * math.pi, psi0 + phi}
    for acts in actions:
        for p, *_ in acts:
            brk.add(float(p))
    brk = np.array(sorted(b for b in brk if psi0 - 1e-12 <= b <= sp.psi_end + 1e-12))
    brk = brk[np.concatenate([[True], np.diff(brk) > 1e-13])]
    lo, hi = brk[:-1], brk[1:]
    Q = (0.5 * (hi - lo)[:, None] * (_XG[None, :] + 1.0) + lo[:, None])  # (S, 32)
    Wq = 0.5 * (hi - lo)[:, None] * _WG[None, :]
    X, T, gq = sp.frame(Q)  # (S, 32, 2), (S, 32, 2), (S, 32)
    ds = Wq * gq

    def statics(acts, with_load):
        """Moment M and resultant force F (2) of everything beyond each quadrature point."""
        M = np.zeros(Q.shape)
        F = np.zeros(Q.shape + (2,))
        for p, fy, fz, c in acts:
            beyond = Q < p - 1e-14
            f = np.array([fy, fz])
            arm = sp.point(np.array(p)) - X
            M += np.where(beyond, _cross(arm, f) + c, 0.0)
            F += np.where(beyond[..., None], f, 0.0)
        if with_load:
            if M0:
                # the elastic moment is the statics of the real loads minus the prestress (so the
                # total vanishes at a free edge); seamless: the closure link's couple takes it up
                M -= M_pre(Q)
            if N0:  # likewise the hoop force: its prestress N0 is taken off the statics' F . t
                F -= (N0 * profile(Q))[..., None] * T
            if q:
                # weight beyond psi: the rest of this segment by a mapped quadrature, then whole segments
                seg_w = np.sum(ds, axis=1)  # (S,) developed length
                seg_y = np.sum(ds * X[..., 0], axis=1)
                tail_w = np.concatenate([np.cumsum(seg_w[::-1])[::-1][1:], [0.0]])
                tail_y = np.concatenate([np.cumsum(seg_y[::-1])[::-1][1:], [0.0]])
                u = Q[..., None] + 0.5 * (hi[:, None, None] - Q[..., None]) * (_XG + 1.0)
                xu, _, gu = sp.frame(u)
                wu = 0.5 * (hi[:, None, None] - Q[..., None]) * _WG * gu
                Wt = np.sum(wu, axis=-1) + tail_w[:, None]
                Yt = np.sum(wu * xu[..., 0], axis=-1) + tail_y[:, None]
                M += -q * (Yt - X[..., 0] * Wt)  # (y - y_p) x (-q)
                F[..., 1] += -q * Wt
        return M, F

    nrm = np.stack([-T[..., 1], T[..., 0]], axis=-1)  # e_x x t: the in-plane normal
    det = EA * EI - Bc ** 2 if EA else EI

    def kinematics(M, F, targets):
        """Displacement (2) and rotation of each target psi relative to the clamp: curvature and hoop
        strain (eps, kappa) = [[EA, B], [B, EI]]^-1 (N, M), shear strain Q / S."""
        N = np.einsum("sqd,sqd->sq", F, T)
        kap = (EA * M - Bc * N) / det * ds if EA else M / EI * ds
        hoop = ((EI * N - Bc * M) / det)[..., None] * T * ds[..., None] if EA else None
        if S is not None:
            shear = (np.einsum("sqd,sqd->sq", F, nrm) / S)[..., None] * nrm * ds[..., None]
            hoop = shear if hoop is None else hoop + shear
        cum = lambda v: np.concatenate([[0.0 * v[0].sum(axis=0)], np.cumsum(v.sum(axis=1), axis=0)])
        Phi = cum(kap)
        Yk = cum(kap * X[..., 0])
        Zk = cum(kap * X[..., 1])
        Hy = cum(hoop[..., 0]) if hoop is not None else np.zeros(len(brk))
        Hz = cum(hoop[..., 1]) if hoop is not None else np.zeros(len(brk))
        i = t_idx
        uy = -t_x[:, 1] * Phi[i] + Zk[i] + Hy[i]
        uz = t_x[:, 0] * Phi[i] - Yk[i] + Hz[i]
        return np.stack([uy, uz, Phi[i]], axis=1)

    # targets: roll points, restraint, both ends of every link
    n_r = len(psi_res)
    targets = list(psi_roll) + list(psi_res) + [p for pair in link_pairs for p in pair]
    t_idx = np.array([int(np.argmin(np.abs(brk - p))) for p in targets])
    assert np.all(np.abs(brk[t_idx] - np.array(targets)) < 1e-12)  # every target is a break point
    t_x = sp.point(np.array(targets))
    basis = [statics(acts, False) for acts in actions] + [statics([], True)]
    kin = np.stack([kinematics(M, F, targets) for M, F in basis])  # (n_f + 1, n_t, 3)
    net = np.zeros((n_f + 1, 3))  # net Fy, Fz, moment about the axis of each basis
    for j, acts in enumerate(actions):
        for p, fy, fz, c in acts:
            x = sp.point(np.array(p))
            net[j] += [fy, fz, _cross(x, np.array([fy, fz])) + c]
    if q:
        xq = X.reshape(-1, 2)
        w = ds.reshape(-1)
        net[-1] += [0.0, -q * w.sum(), -q * np.sum(w * xq[:, 0])]
    total_weight = q * float(ds.sum())
    # the prestress's equivalent couples (+M_pre at the start, dM_pre/ds along, -M_pre at the end)
    # have no net moment

    x0 = sp.point(np.array(psi0))

    def rigid(p):
        xp = sp.point(np.array(p))
        return np.array([[1.0, 0.0, -(xp[1] - x0[1])], [0.0, 1.0, xp[0] - x0[0]]])

    # rows: per unknown force j an equation; plus 3 equilibrium rows. Columns: forces, ry, rz, rphi
    n_u = n_f + 3
    A = np.zeros((n_u, n_u))
    b = np.zeros(n_u)
    for j, kd in enumerate(kinds):
        if kd[0] == "roll":
            k = kd[1]
            n = -np.array([math.cos(th[k]), math.sin(th[k])])
            A[j, :n_f] = kin[:n_f, k, :2] @ n
            A[j, n_f:] = n @ rigid(psi_roll[k])
            b[j] = gap[k] - kin[-1, k, :2] @ n
        elif kd[0] == "restraint":
            i, et = kd[1], e_res[kd[1]]
            A[j, :n_f] = kin[:n_f, K + i, :2] @ et
            A[j, n_f:] = et @ rigid(psi_res[i])
            b[j] = -kin[-1, K + i, :2] @ et
        else:
            jj, comp = kd[1], kd[2]
            ti, to = K + n_r + 2 * jj, K + n_r + 1 + 2 * jj
            pi_, po = link_pairs[jj]
            if welded:
                d = sp.point(np.array(po)) - sp.point(np.array(pi_))
                # u_o - u_i - phi_i e_x x d, and phi_o - phi_i (the rigid motion cancels)
                rel = kin[:, to] - kin[:, ti]
                rel_u = rel[:, :2] - kin[:, ti, 2:3] * np.array([-d[1], d[0]])
                row = rel_u[:, comp] if comp < 2 else rel[:, 2]
            else:
                e = np.array([math.cos(pi_), math.sin(pi_)])
                row = (kin[:, to, :2] - kin[:, ti, :2]) @ e
            A[j, :n_f] = row[:n_f]
            b[j] = -row[-1]
    A[n_f:, :n_f] = net[:n_f].T
    b[n_f:] = -net[-1]

    roll_rows = np.arange(K)
    link_rows = np.array([j for j, kd in enumerate(kinds) if kd[0] == "link"], dtype=np.int64)
    uni = roll_rows if (welded or not unilateral_links) else np.concatenate([roll_rows, link_rows])
    active = np.ones(n_f, dtype=bool)
    tol_f = 1e-10 * (M0 / R + q * R * 2 * math.pi) + 1e-300  # round-off of a force, N/m
    at_once, last = 20, None
    for it in range(1, max_iterations + 1):
        # an inactive force is zero: replace its row by x_j = 0
        Aa, ba = A.copy(), b.copy()
        off = np.flatnonzero(~active)
        Aa[off] = 0.0
        Aa[off, off] = 1.0
        ba[off] = 0.0
        try:
            z = np.linalg.solve(Aa, ba)
        except np.linalg.LinAlgError:
            if it <= at_once and last is not None:  # flipping all at once released too much: one at a time
                at_once, active = 0, last
                continue
            raise ValueError(f"ring: the supports that touch ({np.flatnonzero(active[:K]).tolist()}) "
                             "cannot hold the ring (a mechanism)") from None
        resid = A @ z - b  # on an inactive row: the separation (>= 0 allowed)
        # after 20 steps, Murty's least-index principal pivoting: flip the first violated contact.
        # The compliance on the contact forces is symmetric positive definite, so it ends
        pull = active[uni] & (z[uni] < -tol_f)
        pen = ~active[uni] & (resid[uni] < -1e-12 * R)
        bad = np.flatnonzero(pull | pen)
        if len(bad) == 0:
            break
        last = active.copy()
        if it <= at_once:  # all at once first (usually settles in a few steps), then one at a time
            active[uni[bad]] = ~active[uni[bad]]
        else:
            active[uni[bad[0]]] = not active[uni[bad[0]]]
    else:
        raise ValueError(f"ring: the active set did not settle in {max_iterations} iterations")

    # ---- the moment round the ring
    Ms = basis[-1][0] + sum(z[j] * basis[j][0] for j in range(n_f))
    psi_out = Q.reshape(-1)
    m_el = Ms.reshape(-1)
    order = np.argsort(psi_out)
    psi_out, m_el = psi_out[order], m_el[order]
    m_tot = m_el + (M_pre(psi_out) if M0 else 0.0)  # the moment of the one layer at psi
    idx = np.linspace(0, len(psi_out) - 1, min(n_moment, len(psi_out))).astype(int)
    roll_disp = np.array([(A[k] @ z - b[k]) for k in range(K)])
    if welded and overlap_model != "none":
        lf = z[link_rows].reshape(-1, 3)
        la = np.ones(len(lf), dtype=bool)
    elif overlap_model == "none":
        lf, la = np.zeros(0), np.zeros(0, dtype=bool)
    else:
        lf, la = z[link_rows], active[link_rows]
    zr = z[n_f - n_r:n_f]
    sol = RingSolution(th, z[:K], active[:K].copy(), roll_disp, lk, lf, la, zr,
                       psi_out[idx], m_tot[idx], m_el[idx], total_weight, it)
    sol._restraint_z = float(zr @ e_res[:, 1])
    return sol
