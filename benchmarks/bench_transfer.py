"""Time the three transfer methods: 1e5 facet forces (and 1e5 contacts) onto a 2e4-element mesh.

Mesh: a 100 x 125 grid of squares on a gently curved belt, 50 rows of quad8 (5000) and 75
rows split into triangle6 pairs (15000): 20000 elements, mixed, and with the fine split
8 * 5000 + 4 * 15000 = 100000 facets. Not a test; run:
    PYTHONPATH=. /usr/bin/python3 benchmarks/bench_transfer.py
Prints build+apply time (what nodal_forces costs) and apply-only time (reused operator).
"""
from __future__ import annotations

import time

import numpy as np

from coupler.transfer import Contacts, build_operator, nodal_forces
from meshes.facets import facets_from_mesh
from meshes.shell_mesh import CellBlock, ShellMesh


def mixed_grid(nx=100, nq=50, nt=75, h=0.01):
    """Quadratic node lattice (2nx+1) x (2ny+1); quad8 rows first, then triangle6 rows."""
    ny = nq + nt
    ii, jj = np.meshgrid(np.arange(2 * nx + 1), np.arange(2 * ny + 1), indexing="ij")
    x, y = 0.5 * h * ii.ravel(), 0.5 * h * jj.ravel()
    z = 0.02 * np.sin(np.pi * x / (nx * h)) * np.cos(np.pi * y / (ny * h))  # curved belt
    nodes = np.stack([x, y, z], axis=1)
    nid = lambda i, j: i * (2 * ny + 1) + j  # noqa: E731
    I, J = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    I, J = 2 * I.ravel(), 2 * J.ravel()
    q = J < 2 * nq
    Iq, Jq, It, Jt = I[q], J[q], I[~q], J[~q]
    quad8 = np.stack([nid(Iq, Jq), nid(Iq + 2, Jq), nid(Iq + 2, Jq + 2), nid(Iq, Jq + 2),
                      nid(Iq + 1, Jq), nid(Iq + 2, Jq + 1), nid(Iq + 1, Jq + 2), nid(Iq, Jq + 1)], axis=1)
    t1 = np.stack([nid(It, Jt), nid(It + 2, Jt), nid(It + 2, Jt + 2),
                   nid(It + 1, Jt), nid(It + 2, Jt + 1), nid(It + 1, Jt + 1)], axis=1)
    t2 = np.stack([nid(It, Jt), nid(It + 2, Jt + 2), nid(It, Jt + 2),
                   nid(It + 1, Jt + 1), nid(It + 1, Jt + 2), nid(It, Jt + 1)], axis=1)
    return ShellMesh(nodes, [CellBlock("quad8", quad8), CellBlock("triangle6", np.concatenate([t1, t2]))])


def best(fn, repeat=5):
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return min(ts)


def main():
    mesh = mixed_grid()
    facets = facets_from_mesh(mesh, "fine")
    rng = np.random.default_rng(0)
    F = rng.normal(size=(len(facets), 3))
    C = 100_000
    fid = rng.integers(0, len(facets), C)
    lam = rng.dirichlet([1, 1, 1], C)
    pts = np.einsum("ci,cid->cd", lam, facets.vertices[fid])
    contacts = Contacts(fid, pts, rng.normal(size=(C, 3)))
    print(f"mesh: {mesh.n_cells} elements ({', '.join(f'{len(b.cells)} {b.cell_type}' for b in mesh.blocks)}), "
          f"{len(mesh.nodes)} nodes; {len(facets)} facets (fine split); {C} contacts")
    for method in ("paper", "consistent", "contact"):
        if method == "contact":
            full = best(lambda: nodal_forces(mesh, facets, method="contact", contacts=contacts))
            op = build_operator(mesh, facets, "contact", contacts)
            app = best(lambda: op.apply(contacts.force))
        else:
            full = best(lambda: nodal_forces(mesh, facets, F, method))
            op = build_operator(mesh, facets, method)
            app = best(lambda: op.apply(F))
        print(f"{method:>10}: build+apply {full * 1e3:7.1f} ms   apply only {app * 1e3:6.1f} ms")


if __name__ == "__main__":
    main()
