"""Benchmark: three-span troughed belt (seed geometry) with ~50k dofs, one core.

Prints mesh/compile time, assembly + LU factorisation time (target <= 5 s) and the time
of each further load solve (target <= 0.5 s). Run:
    PYTHONPATH=. /usr/bin/python3 benchmarks/bench_shell.py [h]
"""
import sys
import time

import numpy as np

from adapters import registry
from adapters.interfaces import ShellMaterial, Support
from meshes.belt_geometry import belt_mesh, radial_direction


def main(h=0.042, radial=1.0):
    """radial = 1: rolls support the belt along their radius only (the conveyor case's
    default, belt.roll_support = 'radial'); 0: held in y and z ('fixed')."""
    t0 = time.perf_counter()
    bm = belt_mesh(0.8, 1.0, 3, 30.0, 0.315, gap=0.01, h=h, layer=0.1, h_layer=h / 2, cell_type="quad9")
    t_mesh = time.perf_counter() - t0
    mat = ShellMaterial(E_L=1.2e10, E_T=1e8, G_LT=3e7, G_13=1e7, G_23=1e7, nu_LT=0.3,
                        thickness=0.015, mass_per_area=33.0)
    if radial:
        sup = [Support(r.nodes, direction=radial_direction(r)) for r in bm.rolls]
    else:
        sup = [Support(r.nodes, (1, 2)) for r in bm.rolls]
    sup += [Support(bm.roll(0, 2).nodes[:1], (0,))]
    print("roll support:", "radial (u . n = 0)" if radial else "fixed (u_y = u_z = 0)")
    model = registry.make_structure("dolfinx_shell", bm.mesh, mat, sup, tension=10e3)
    tm = model.timings
    print(f"nodes {len(bm.mesh.nodes)}, cells {bm.mesh.n_cells}, dofs {model.n_dofs}, solver {model.solver_name}")
    print(f"gmsh mesh {t_mesh:.2f} s, dolfinx mesh+space {tm['mesh']:.2f} s, form compile {tm['compile']:.2f} s")
    print(f"assembly {tm['assembly']:.2f} s + factorisation {tm['factorisation']:.2f} s = "
          f"{tm['assembly'] + tm['factorisation']:.2f} s (target 5 s)")
    rng = np.random.default_rng(0)
    base = model.area_load((0.0, 0.0, -2000.0))
    for k in range(5):
        F = base * (1.0 + 0.2 * rng.standard_normal(len(base)))[:, None]
        t0 = time.perf_counter()
        sol = model.solve(F, self_weight=True)
        dt = time.perf_counter() - t0
        print(f"load {k}: solve {dt * 1e3:.1f} ms (rhs {sol.timings['rhs'] * 1e3:.1f}, LU solve "
              f"{sol.timings['solve'] * 1e3:.1f}, reactions {sol.timings['reactions'] * 1e3:.1f}) "
              f"(target 500 ms); min u_z {sol.u[:, 2].min() * 1e3:.3f} mm")


if __name__ == "__main__":
    main(*(float(a) for a in sys.argv[1:]))
