"""Mesh convergence of the nonlinear belt on a troughed belt at large sag (FE alone).

The reduced seed conveyor's geometry (B 0.8 m, 30 deg three-roll sets, 0.315 m centre roll) on an
EP800/4 belt at 1.8 m pitch under the seed's uniform bulk load (0.07 m^2 x 1400 kg/m^3) and its
weight, belt.shell_model = 'nonlinear', at tensions that sag it 2-5 % of the pitch, on element
sizes 0.18, 0.09 and 0.045 m (the 0.1 m idler layers at 0.025 m). Prints per tension and mesh:
the mid-span sag, the centre and outer wing roll loads, Newton iterations and the solve's time;
and where the Newton iteration stops finding an equilibrium (the nonlinear shell's edge).

    .venv/bin/python benchmarks/nonlinear_trough_mesh.py      (about 6 min on 2 cores)
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from coupler.case.case import load_case  # noqa: E402
from coupler.errors import EngineError  # noqa: E402
from coupler.scenes import conveyor  # noqa: E402
from coupler.scenes.conveyor_report import idler_loads, mid_sag  # noqa: E402

TENSIONS = (8e3, 4e3, 3e3, 2.5e3)  # N
SIZES = (0.18, 0.09, 0.045)  # m


def main() -> int:
    base = load_case(ROOT / "cases" / "three_idlers_quick")
    b0, m = base["belt"], base["bulk"]
    case0 = base.replace(belt={"pitch": 1.8, "mass_per_area": 17.0, "shell_model": "nonlinear"},
                         belt_section={"preset": "EP800/4"})
    a = 1.8
    for T in TENSIONS:
        for h in SIZES:
            case = case0.replace(belt={"tension": T, "element_size": h, "idler_layer": 0.1})
            t = time.perf_counter()
            bm, model = conveyor.build_model(case)
            p = m["cross_section"] * m["bulk_density"] * 9.81 / (model.area / (a * b0["spans"]))
            try:
                sol = model.solve(model.area_load((0.0, 0.0, -p)), self_weight=True)
            except EngineError as exc:
                print(f"T = {T / 1e3:.1f} kN, h = {h} m: no equilibrium ({str(exc)[:90]}...)", flush=True)
                break
            L = idler_loads(sol.reactions, bm.mesh.nodes, bm)
            s = mid_sag(bm.mesh, sol.u, a)
            print(f"T = {T / 1e3:.1f} kN, h = {h} m, {model.n_dofs} dofs: sag {1e3 * s:.2f} mm ({100 * s / a:.2f} % of the "
                  f"pitch), Fr2a {L['Fr2a']:.1f} N, Fr1a {L['Fr1a']:.1f} N, Newton {sol.timings.get('newton_iterations')}, "
                  f"{time.perf_counter() - t:.1f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
