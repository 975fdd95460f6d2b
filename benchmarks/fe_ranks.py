"""The FE engine on 1, 2 and 4 ranks (fe.ranks under mpirun), in one run: where its time goes and what
more ranks give. The shell's mesh, forms and assembly stay on rank 0; its LU factorisations and
solves run on every rank (adapters/lu_solver.py).

Two belts:
- cases/pipe's FE (the formed tube with its unilateral rolls and overlap ties): build (mesh, forms,
  assembly, factorisation, the contact condensation's block solves) and the empty belt's solve;
- a troughed belt of at least 250 000 dofs (cases/three_idlers_quick's belt at 12 mm elements):
  build and one coupling step's solve.
Each answer is compared with the one-rank answer (largest difference over the largest value).
On this 2-core machine 4 ranks oversubscribe the cores: that row says what the exchange costs,
not what 4 cores would give.

    .venv/bin/python benchmarks/fe_ranks.py [RANKS ...] [--only=pipe|belt]   (default 1 2 4; about 12 min)
"""
import sys
import time

import numpy as np

from case_runs import ROOT

sys.path.insert(0, str(ROOT))
RANKS = [int(a) for a in sys.argv[1:] if a.isdigit()] or [1, 2, 4]
ONLY = next((a.split("=", 1)[1] for a in sys.argv[1:] if a.startswith("--only=")), None)  # 'pipe' or 'belt'


def _belts():
    from coupler.case.case import load_case
    from coupler.scenes.conveyor import model as conveyor_model
    from coupler.scenes.pipe import run as pipe_run

    pipe = load_case(ROOT / "cases" / "pipe")
    big = load_case(ROOT / "cases" / "three_idlers_quick").replace(belt={"element_size": 0.012, "idler_layer": 0.05})
    belts = [("cases/pipe", pipe, pipe_run.build_model, False), ("troughed belt, 12 mm", big, conveyor_model.build_model, True)]
    return [b for b in belts if ONLY is None or ONLY in b[0]]


def main():
    print(f"FE engine on {', '.join(map(str, RANKS))} ranks (mpirun); times in s")
    print(f"{'belt':>22} {'ranks':>5} {'dofs':>7} {'build':>7} {'assembly':>8} {'factor':>7} {'condense':>8} "
          f"{'solve':>6} {'max diff':>9}")
    for name, case, build, loaded in _belts():
        ref = None
        for n in RANKS:
            fe = {"ranks": n, "launcher": "mpirun"} if n > 1 else {}
            t0 = time.perf_counter()
            mesh, model = build(case.replace(fe=fe) if fe else case)
            t_build = time.perf_counter() - t0
            F = np.zeros_like(mesh.mesh.nodes)
            if loaded:
                F[:, 2] = -1.0  # N per node: a light bed
            model.solve(F, True)  # the first solve's one-off costs out of the column
            t0 = time.perf_counter()
            sol = model.solve(F, True)
            t_solve = time.perf_counter() - t0
            tm = model.timings
            diff = 0.0 if ref is None else float(np.abs(sol.u - ref).max() / np.abs(ref).max())
            ref = sol.u if ref is None else ref
            print(f"{name:>22} {n:>5} {model.n_dofs:>7} {t_build:>7.1f} {tm.get('assembly', 0):>8.1f} "
                  f"{tm.get('factorisation', 0):>7.1f} {tm.get('contact_condensation', 0):>8.1f} {t_solve:>6.2f} "
                  f"{diff:>9.1e}")
            model.close()


if __name__ == "__main__":
    main()
