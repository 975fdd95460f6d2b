"""Which conveyor outputs depend on which belt stiffness: FE-only sweep under one DEM load.

Takes the results folder of a conveyor run (its case.toml and nodal_forces.csv: the bulk's
load on the belt nodes in the last window), rebuilds the same belt model, and solves it
with each stiffness of the section scaled by 1/4 and 4 in turn (and with the old
homogeneous section). Same load for every variant: the differences are the belt's, not
DEM noise (the two-way feedback of the shape on the load, < 1 % in the seed's scene, is
left out). Prints a table and writes section_sensitivity.csv into the results folder.

    .venv/bin/python benchmarks/section_sensitivity.py RESULTS_DIR   (e.g. the results folder of cases/three_idlers)
"""
from __future__ import annotations

import csv
import dataclasses
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from adapters import registry  # noqa: E402
from adapters.interfaces import ShellMaterial  # noqa: E402
from coupler.baselines.bearing_loads import bearing_loads  # noqa: E402
from coupler.case.case import load_case  # noqa: E402
from coupler.scenes.conveyor import model as conveyor_model  # noqa: E402
from coupler.scenes.conveyor.report import mid_sag  # noqa: E402
from meshes.belt_geometry import belt_mesh  # noqa: E402


def scaled(sec, what: str, f: float):
    """A copy of the section with one stiffness block scaled by f."""
    A, B, D, S = sec.A.copy(), sec.B.copy(), sec.D.copy(), sec.S.copy()
    if what == "D (bending, all)":
        D *= f
        B *= np.sqrt(f)  # keep B^2 <= A D: the coupling scales with the geometric mean
    elif what == "A66 (in-plane shear)":
        A[2, 2] *= f
    elif what == "A22 (transverse membrane)":
        A[1, 1] *= f
        A[0, 1] *= np.sqrt(f)
        A[1, 0] = A[0, 1]
    elif what == "S (transverse shear)":
        S *= f
    return dataclasses.replace(sec, A=A, B=B, D=D, S=S, source=f"{sec.source}, {what} x {f:g}")


def main(results: Path):
    case = load_case(results)  # the copy of case.toml every run leaves in its results
    b = case["belt"]
    rows = np.loadtxt(results / "nodal_forces.csv", delimiter=",", skiprows=1)
    bm = belt_mesh(b["width"], b["pitch"], b["spans"], b["troughing_angle_deg"], b["centre_roll"],
                   gap=b["roll_gap"], h=b["element_size"], layer=b["idler_layer"], cell_type=b["cell_type"])
    mesh = bm.mesh
    # the CSV holds 9 significant digits: compare to that
    if rows.shape[0] != len(mesh.nodes) or np.abs(rows[:, :3] - mesh.nodes).max() > 1e-8 * np.ptp(mesh.nodes):
        raise SystemExit(f"{results}/nodal_forces.csv does not belong to this case's belt mesh")
    F = rows[:, 3:6]
    base = conveyor_model.section(case)
    variants = [("as in the case", base)]
    for what in ("D (bending, all)", "A66 (in-plane shear)", "A22 (transverse membrane)", "S (transverse shear)"):
        for f in (0.25, 4.0):
            variants.append((f"{what} x {f:g}", scaled(base, what, f)))
    t = b["thickness"]
    homog = ShellMaterial(base.A[0, 0] / t, base.A[1, 1] / t, base.A[2, 2] / t, base.S[0, 0] / (5 / 6 * t),
                          base.S[1, 1] / (5 / 6 * t), 0.3, t, base.mass_per_area).section()
    variants.append(("homogeneous plate, same A and S", homog))
    mid = bm.n_spans // 2
    out = []
    for name, sec in variants:
        model = registry.make_structure("dolfinx_shell", mesh, sec, conveyor_model.supports(case, bm),
                                        tension=b["tension"], axis=(1, 0, 0), width=b["width"])
        sol = model.solve(F, self_weight=True)
        empty = model.solve(np.zeros_like(F), self_weight=True)
        L = next(x for x in bearing_loads(sol.reactions, mesh.nodes, bm.rolls) if x["station"] == mid)
        edge = np.abs(np.abs(mesh.nodes[:, 1]) - np.abs(mesh.nodes[:, 1]).max()) < 1e-9
        mids = edge & (np.abs(mesh.nodes[:, 0] - b["pitch"] / 2) < 1e-9)
        out.append({"variant": name, "D11_neutral_N_m": sec.D11_neutral, "bending_length_m":
                    sec.bending_length(b["tension"], b["width"]), "sag_mid_mm": 1e3 * mid_sag(mesh, sol.u, b["pitch"]),
                    "sag_belt_only_mm": 1e3 * mid_sag(mesh, empty.u, b["pitch"]),
                    "wing_edge_w_mm": 1e3 * float(sol.u[mids, 2].mean()),
                    **{k: L[k] for k in ("Fr1a", "Fr1b", "Fr2a", "Fr2b")}})
    keys = list(out[0])
    with open(results / "section_sensitivity.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, keys)
        w.writeheader()
        w.writerows(out)
    print(f"{'variant':38s} {'D11n N m':>9s} {'l_b m':>6s} {'sag mm':>7s} {'belt mm':>8s} {'edge mm':>8s} "
          f"{'Fr1a':>6s} {'Fr1b':>6s} {'Fr2a':>6s} {'Fr2b':>6s}")
    for r in out:
        print(f"{r['variant']:38s} {r['D11_neutral_N_m']:9.3g} {r['bending_length_m']:6.3f} {r['sag_mid_mm']:7.2f} "
              f"{r['sag_belt_only_mm']:8.2f} {r['wing_edge_w_mm']:8.2f} {r['Fr1a']:6.1f} {r['Fr1b']:6.1f} "
              f"{r['Fr2a']:6.1f} {r['Fr2b']:6.1f}")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        raise SystemExit("usage: section_sensitivity.py RESULTS_DIR (a conveyor run's results folder)")
    main(Path(sys.argv[1]))
