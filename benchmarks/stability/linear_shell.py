"""Linear-shell map: the linearised, pre-tensioned shell's sag error over the sag ratio.

FE-only. The string-like strip of tests/test_shell_nonlinear.py (L = 1 m, b = 0.1 m, steel-like
E = 2e11 Pa, t = 0.5 mm, quad9 of 0.05 m, T = 10 kN: EA/T = 1000, bending correction
8 EI/(T L^2) = 1.7e-4) pinned at one end and pulled by the dead take-up traction T at its
sliding other end, loaded by q per unit length; sag ratio s = q L / (8 T). Per s:
  fe_linear_vs_nonlinear   mid-span sag of the linear model / the geometrically nonlinear one - 1
  fe_nonlinear_vs_exact    the nonlinear model against the exact (extensible) solution of the set-up
  closed_dead_end          closed form of this set-up (coupler/baselines/shell_validity.py, ~ 4 s^2)
  closed_idler, closed_mid the fixed span with T at the idlers (~ -7/12 (4 s)^2) or at mid-span
                           (~ -1/12 (4 s)^2): a belt running over idlers, where its length between
                           the rolls is not fixed (a Lagrangian strip cannot slide over a support)
The FE sweep checks the closed forms (nonlinear FE = exact, linear FE = the closed form's
prediction); the tool enforces the idler case (the conveyor's take-up tension acts at the
idlers), coupler/scenes/conveyor/model.py LINEAR_SAG_RATIO.
"""
from __future__ import annotations

import math

import numpy as np

from coupler.baselines import shell_validity as sv

NAME = "linear_shell"
TITLE = "Linearised shell: sag error against the catenary over the sag ratio"
RATIOS = (0.002, 0.005, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.10)
L, B, T, G_ACC = 1.0, 0.1, 1.0e4, 9.81
E, THK, Q0 = 2.0e11, 0.5e-3, 1000.0
EA = E * THK * B
TOL = 0.01


def exact_sag(q: float) -> float:
    """Mid-span sag of the extensible strip under the dead end tension T (tests/test_shell_nonlinear.py)."""
    xg, wg = np.polynomial.legendre.leggauss(64)
    s = (xg + 1) * L / 4
    N = np.sqrt(T ** 2 + (q * s) ** 2)
    lam = np.ones_like(N)
    for _ in range(50):  # Newton on N = lam (T + EA (lam^2 - 1) / 2), the model's membrane law
        lam -= (lam * (T + EA * (lam ** 2 - 1) / 2) - N) / (T + EA * (3 * lam ** 2 - 1) / 2)
    return float(np.sum(wg * L / 4 * lam * q * s / N))


def _strip():
    from adapters.dolfinx_shell import ShellMaterial, Support
    from adapters.shell_nonlinear import NonlinearShellModel
    from meshes.plate_geometry import plate_mesh

    mat = ShellMaterial(E, E, E / 2, E / 2, E / 2, 0.0, THK, mass_per_area=Q0 / B / G_ACC)
    m = plate_mesh(L, B, 0.05, "quad9")
    X = m.nodes
    left, right = np.where(abs(X[:, 0]) < 1e-9)[0], np.where(abs(X[:, 0] - L) < 1e-9)[0]
    model = NonlinearShellModel(m, mat, [Support(left, (0, 1, 2)), Support(right, (1, 2))],
                                tension=T, gravity=(0, 0, -G_ACC))
    F0 = model.self_weight_vector()[model.node_dofs[:, :3]]  # q = Q0 as nodal forces (quad9: all nodal)
    return model, F0, np.where(abs(X[:, 0] - L / 2) < 1e-9)[0]


def measure(work):
    model, F0, mid = _strip()
    rows = []
    for s in RATIOS:
        q = 8 * T * s / L
        nl = model.solve(F0 * q / Q0)
        lin = model.solve_linear(F0 * q / Q0)
        w_nl, w_lin, w_ex = -nl.u[mid, 2].mean(), -lin.u[mid, 2].mean(), exact_sag(q)
        rows.append({"sag_ratio": s, "q_N_per_m": q, "sag_exact_m": w_ex, "sag_nonlinear_m": w_nl,
                     "sag_linear_m": w_lin, "fe_linear_vs_nonlinear": w_lin / w_nl - 1,
                     "fe_linear_vs_exact": w_lin / w_ex - 1, "fe_nonlinear_vs_exact": w_nl / w_ex - 1,
                     "closed_dead_end": sv.linearisation_error(s, "dead_end"),
                     "closed_idler": sv.linearisation_error(s, "idler"),
                     "closed_mid": sv.linearisation_error(s, "mid"),
                     "newton_iterations": nl.timings["newton_iterations"]})
        print(f"  s = {100 * s:.1f} %: linear/nonlinear - 1 = {rows[-1]['fe_linear_vs_nonlinear']:+.3e}, "
              f"closed form {rows[-1]['closed_dead_end']:+.3e}, nonlinear/exact - 1 = "
              f"{rows[-1]['fe_nonlinear_vs_exact']:+.2e}", flush=True)
    return rows


def _crossing(rows, key, tol=TOL):
    """Sag ratio where |key| reaches tol, interpolated linearly in s^2 (the error ~ s^2)."""
    s = np.array([r["sag_ratio"] for r in rows])
    e = np.abs([r[key] for r in rows])
    k = int(np.argmax(e > tol))
    if e[k] <= tol or k == 0:
        return None
    s2 = s[k - 1] ** 2 + (tol - e[k - 1]) * (s[k] ** 2 - s[k - 1] ** 2) / (e[k] - e[k - 1])
    return round(math.sqrt(s2), 5)


def limit(rows):
    return {"tolerance": TOL,
            "fe_strip_sag_ratio": _crossing(rows, "fe_linear_vs_nonlinear"),
            "closed_dead_end_sag_ratio": round(sv.sag_ratio_limit(TOL, "dead_end"), 5),
            "closed_mid_sag_ratio": round(sv.sag_ratio_limit(TOL, "mid"), 5),
            "closed_idler_sag_ratio": round(sv.sag_ratio_limit(TOL, "idler"), 5),
            "enforced": "closed_idler_sag_ratio (coupler/scenes/conveyor/model.py LINEAR_SAG_RATIO)",
            "worst_fe_nonlinear_vs_exact": float(max(abs(r["fe_nonlinear_vs_exact"]) for r in rows))}


def plot(png, rows):
    from case_runs import pyplot

    plt = pyplot()
    edge = limit(rows)
    s = 100 * np.array([r["sag_ratio"] for r in rows])
    fine = np.geomspace(0.2, 10.0, 200)
    fig, ax = plt.subplots(figsize=(7.5, 5))
    for tension_at, style, label in (("idler", "-", "closed form, fixed span, T at the idlers (enforced)"),
                                     ("dead_end", "--", "closed form, strip on material supports"),
                                     ("mid", ":", "closed form, fixed span, T at mid-span")):
        ax.loglog(fine, [abs(sv.linearisation_error(x / 100, tension_at)) for x in fine], style, color="k",
                  lw=1.5 if tension_at == "idler" else 1, label=label)
    ax.loglog(s, np.abs([r["fe_linear_vs_nonlinear"] for r in rows]), "o", color="C0",
              label="FE strip: linear vs geometrically nonlinear shell")
    ax.loglog(s, np.abs([r["fe_nonlinear_vs_exact"] for r in rows]), "x", color="C3",
              label="FE strip: nonlinear shell vs exact (bending, mesh)")
    ax.axhline(TOL, color="0.5", lw=0.8)
    for key, color in (("closed_idler_sag_ratio", "g"), ("fe_strip_sag_ratio", "C0")):
        if edge[key]:
            ax.axvline(100 * edge[key], color=color, lw=1, ls="-.")
            ax.text(100 * edge[key], 2e-5, f" {100 * edge[key]:.2f} %", color=color, fontsize=8, rotation=90)
    ax.set_xlabel("sag ratio s = q a / (8 T) [%]")
    ax.set_ylabel("|linear sag / exact sag - 1|")
    ax.set_ylim(1e-6, 0.2)
    ax.set_title(TITLE, fontsize=10)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)
