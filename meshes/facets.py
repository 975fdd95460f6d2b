"""Flat triangular facets of a quadratic shell mesh: the DEM wall (STL) and its map back.

Splits (per parent element, ``local`` = index inside the parent):
- ``coarse`` (the seed's scheme): triangle6 -> 1 facet (its corners); quad8/quad9 -> 2
  facets across the shorter corner diagonal (keeps distorted quads away from slivers):
  diagonal v0-v2 gives (v0,v1,v2), (v0,v2,v3); diagonal v1-v3 gives (v0,v1,v3), (v1,v2,v3).
- ``fine`` (follows the quadratic geometry): triangle6 -> 4 facets on corners and mid-edge
  nodes: (v0,m01,m20), (m01,v1,m12), (m20,m12,v2), (m01,m12,m20); quads -> 8 facets, two per
  corner quadrant around the centre c = x(0,0) (node 8 of quad9):
  local 2i = (v_i, m_i,i+1, c), local 2i+1 = (v_i, c, m_i-1,i).
Every facet is counter-clockwise in the parent's reference coordinates, so its normal
(b-a) x (c-a) has the orientation of the parent (positive Jacobian assumed).

``offset`` moves every vertex along the unit surface normal (carrying surface = mid-surface
+ thickness/2). Vertices that are mesh nodes use the node normal averaged over the elements
sharing the node, so neighbouring facets stay watertight; the quad8 centre uses its own
element normal.

``validate_facets`` applies the checks LIGGGHTS 3.8 applies silently or fatally (found by
running its mesh reader): LIGGGHTS drops a triangle when two vertices
agree to 1e-8 m in every component (``EPSILON_PRECISION``) and dies on duplicates (all three
vertices equal to that precision). Both would shift or break triangle ids, so we refuse them.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .shell_mesh import ShellMesh

# LIGGGHTS 3.8 node-equality precision (multi_node_mesh.h EPSILON_PRECISION), m
LIGGGHTS_PRECISION = 1e-8
# facet area below AREA_RTOL * (longest edge)^2 counts as degenerate (collinear vertices)
AREA_RTOL = 1e-10

# sub-triangles as indices into the element's reference points; index 9 = centre x(0,0)
_CENTRE = 9
_SPLITS = {
    ("triangle6", "coarse"): [[0, 1, 2]],
    ("triangle6", "fine"): [[0, 3, 5], [3, 1, 4], [5, 4, 2], [3, 4, 5]],
    ("quad", "coarse02"): [[0, 1, 2], [0, 2, 3]],
    ("quad", "coarse13"): [[0, 1, 3], [1, 2, 3]],
    ("quad", "fine"): [[i, 4 + i, _CENTRE] if j == 0 else [i, _CENTRE, 4 + (i - 1) % 4]
                       for i in range(4) for j in range(2)],
}


class FacetError(ValueError):
    """A facet LIGGGHTS would drop or reject (or that lies outside the simulation box)."""


@dataclass
class FacetMesh:
    vertices: np.ndarray  # (F, 3, 3) float64, m
    parent: np.ndarray  # (F,) int64 global element number
    local: np.ndarray  # (F,) int64 index of the facet inside its parent
    ref_coords: np.ndarray  # (F, 3, 2) facet vertices in the parent's reference coordinates

    def __post_init__(self):
        self.vertices = np.asarray(self.vertices, dtype=np.float64).reshape(-1, 3, 3)
        self.parent = np.asarray(self.parent, dtype=np.int64).reshape(-1)
        self.local = np.asarray(self.local, dtype=np.int64).reshape(-1)
        self.ref_coords = np.asarray(self.ref_coords, dtype=np.float64).reshape(-1, 3, 2)
        n = len(self.vertices)
        if not (len(self.parent) == len(self.local) == len(self.ref_coords) == n):
            raise ValueError("FacetMesh arrays must all have F rows")

    def __len__(self) -> int:
        return len(self.vertices)

    def area_vectors(self) -> np.ndarray:
        """(F, 3) normal times area of each flat facet, m^2."""
        v = self.vertices
        return 0.5 * np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])

    def areas(self) -> np.ndarray:
        return np.linalg.norm(self.area_vectors(), axis=1)

    def normals(self) -> np.ndarray:
        a = self.area_vectors()
        with np.errstate(invalid="ignore", divide="ignore"):
            return a / np.linalg.norm(a, axis=1, keepdims=True)

    def centroids(self) -> np.ndarray:
        return self.vertices.mean(axis=1)


def _ref_points(cell_type: str) -> np.ndarray:
    """Reference nodes, padded, with the centre at index ``_CENTRE``."""
    from meshes.shape_functions import REF_NODES
    r = REF_NODES[cell_type]
    out = np.full((_CENTRE + 1, 2), np.nan)
    out[: len(r)] = r
    out[_CENTRE] = (1 / 3, 1 / 3) if cell_type == "triangle6" else (0.0, 0.0)
    return out


def facets_from_mesh(mesh: ShellMesh, split: str = "coarse", offset: float = 0.0,
                     reference: ShellMesh | None = None) -> FacetMesh:
    """Facets of every element, block by block, in global element order. ``reference``: the
    undeformed mesh of the same cells, whose quads choose the coarse split's diagonals — a
    displaced wall then has the same facets as the undeformed one (a near-tie between the
    diagonals of a rectangle must not flip with a swap)."""
    from meshes.shape_functions import shape, shape_grad

    if split not in ("coarse", "fine"):
        raise ValueError(f"unknown split {split!r}; allowed: 'coarse', 'fine'")
    node_normals = _node_normals(mesh) if offset != 0.0 else None
    out_v, out_p, out_l, out_r = [], [], [], []
    for first, block in zip(mesh.block_offsets(), mesh.blocks):
        ct, cells = block.cell_type, block.cells
        m, k = cells.shape
        if m == 0:
            continue
        X = mesh.nodes[cells]  # (m, k, 3)
        refp = _ref_points(ct)
        if ct == "triangle6" or split == "fine":
            table = np.array(_SPLITS[("triangle6" if ct == "triangle6" else "quad", split)])
            if ct == "quad9":
                table[table == _CENTRE] = 8  # the centre is a node: copy it exactly
            tables = np.broadcast_to(table, (m,) + table.shape)
        else:
            # shorter corner diagonal: fewer slivers on distorted quads
            X0 = X if reference is None else reference.nodes[cells]
            d02 = np.linalg.norm(X0[:, 2] - X0[:, 0], axis=1)
            d13 = np.linalg.norm(X0[:, 3] - X0[:, 1], axis=1)
            # A tie (the rectangles of a transfinite mesh) went by round-off: mirrored elements
            # got unrelated diagonals. Broken by the diagonal's direction instead, mirrored about
            # y = 0 (the belt's centre line), so a symmetric belt gets a symmetric wall.
            tie = np.abs(d02 - d13) <= 1e-9 * np.maximum(d02, d13)
            g = X0[:, 2] - X0[:, 0]
            side = np.sign(X0[:, :4, 1].mean(axis=1))
            rising = g[:, 0] * g[:, 1] * np.where(side == 0, 1.0, side) > 0
            use02 = np.where(tie, rising, d02 < d13)
            tables = np.where(use02[:, None, None], np.array(_SPLITS[("quad", "coarse02")]),
                              np.array(_SPLITS[("quad", "coarse13")]))
        nf = tables.shape[1]
        ref = refp[tables]  # (m, nf, 3, 2)
        # vertex positions: nodes copied exactly (watertight), the centre through the map
        is_node = tables < k
        node_idx = np.where(is_node, tables, 0)
        verts = X[np.arange(m)[:, None, None], node_idx]  # (m, nf, 3, 3)
        if (~is_node).any():
            cref = refp[_CENTRE][None]
            centre = np.einsum("k,mkd->md", shape(ct, cref)[0], X)
            verts = np.where(is_node[..., None], verts, centre[:, None, None, :])
        if offset != 0.0:
            nrm = node_normals[cells[np.arange(m)[:, None, None], node_idx]]
            if (~is_node).any():
                dN = shape_grad(ct, refp[_CENTRE][None])[0]  # (k, 2)
                t = np.einsum("kr,mkd->mrd", dN, X)
                cn = np.cross(t[:, 0], t[:, 1])
                cn /= np.linalg.norm(cn, axis=1, keepdims=True)
                nrm = np.where(is_node[..., None], nrm, cn[:, None, None, :])
            verts = verts + offset * nrm
        out_v.append(verts.reshape(-1, 3, 3))
        out_p.append(np.repeat(first + np.arange(m, dtype=np.int64), nf))
        out_l.append(np.tile(np.arange(nf, dtype=np.int64), m))
        out_r.append(ref.reshape(-1, 3, 2))
    if not out_v:
        return FacetMesh(np.zeros((0, 3, 3)), np.zeros(0), np.zeros(0), np.zeros((0, 3, 2)))
    return FacetMesh(np.concatenate(out_v), np.concatenate(out_p), np.concatenate(out_l),
                     np.concatenate(out_r))


def upward_node_normals(mesh: ShellMesh) -> np.ndarray:
    """Unit node normals turned to the +z side, where the bed lies in every scene (zero at
    nodes no element uses)."""
    n = np.nan_to_num(_node_normals(mesh))
    return np.where(n[:, 2:3] < 0.0, -n, n)


def _node_normals(mesh: ShellMesh) -> np.ndarray:
    """Unit normal per mesh node: sum of the unit element normals at that node, normalised."""
    from meshes.shape_functions import REF_NODES, shape_grad

    acc = np.zeros_like(mesh.nodes)
    for block in mesh.blocks:
        ct, cells = block.cell_type, block.cells
        if len(cells) == 0:
            continue
        dN = shape_grad(ct, REF_NODES[ct])  # (k_nodes, k, 2)
        t = np.einsum("pkr,mkd->mprd", dN, mesh.nodes[cells])
        n = np.cross(t[:, :, 0], t[:, :, 1])
        n /= np.linalg.norm(n, axis=2, keepdims=True)
        for d in range(3):
            acc[:, d] += np.bincount(cells.ravel(), n[..., d].ravel(), minlength=len(acc))
    norm = np.linalg.norm(acc, axis=1)
    used = np.unique(np.concatenate([b.cells.ravel() for b in mesh.blocks]))
    if np.any(norm[used] < 1e-6):
        bad = used[norm[used] < 1e-6][0]
        raise FacetError(f"node {bad}: element normals cancel there (inconsistent orientation, or an element "
                         "folded onto itself)")
    with np.errstate(invalid="ignore", divide="ignore"):
        return acc / norm[:, None]


def validate_facets(facets: FacetMesh, box=None, mesh: ShellMesh | None = None,
                    precision: float = LIGGGHTS_PRECISION, area_rtol: float = AREA_RTOL) -> None:
    """Raise FacetError on the first problem found, naming the facet and its parent.

    Checks: (1) two vertices equal to ``precision`` (m) per component, or area below
    ``area_rtol`` x (longest edge)^2 (degenerate); (2) two facets with the same vertex set
    (duplicate, vertices compared after rounding to ``precision``); (3) any vertex outside
    ``box`` ((3, 2) array of lo/hi, m); (4) with ``mesh``: a facet whose normal opposes the
    parent's surface normal at the facet's reference centroid.
    """
    v, F = facets.vertices, len(facets)
    if F == 0:
        return

    def where(i):
        return f"facet {i} (parent element {facets.parent[i]}, local {facets.local[i]})"

    for a, b in ((0, 1), (1, 2), (0, 2)):
        same = np.all(np.abs(v[:, a] - v[:, b]) < precision, axis=1)
        if same.any():
            i = int(np.flatnonzero(same)[0])
            raise FacetError(f"{where(i)} is degenerate: vertices {a} and {b} coincide to "
                             f"{precision:g} m (LIGGGHTS would drop it and shift later ids); "
                             f"{int(same.sum())} such facet(s)")
    area = facets.areas()
    edge = np.max(np.linalg.norm(v - np.roll(v, 1, axis=1), axis=2), axis=1)
    thin = area < area_rtol * edge ** 2
    if thin.any():
        i = int(np.flatnonzero(thin)[0])
        raise FacetError(f"{where(i)} is degenerate: area {area[i]:.3e} m^2 below {area_rtol:g} x "
                         f"(longest edge {edge[i]:.3e} m)^2; {int(thin.sum())} such facet(s)")
    key = np.round(v / precision).astype(np.int64)  # (F, 3, 3)
    # same vertex set in any order: sort the vertices of each facet lexicographically
    order = np.lexsort((key[..., 2], key[..., 1], key[..., 0]), axis=-1)
    canon = np.take_along_axis(key, order[..., None], axis=1).reshape(F, 9)
    _, first, counts = np.unique(canon, axis=0, return_index=True, return_counts=True)
    if np.any(counts > 1):
        dup_row = canon[first[np.flatnonzero(counts > 1)[0]]]
        ids = np.flatnonzero(np.all(canon == dup_row, axis=1))
        raise FacetError(f"duplicate facets: {where(int(ids[0]))} and {where(int(ids[1]))} have the "
                         f"same vertices (LIGGGHTS 3.8 stops on duplicates); "
                         f"{int((counts - 1)[counts > 1].sum())} duplicate(s) in all")
    if box is not None:
        box = np.asarray(box, dtype=float).reshape(3, 2)
        out = np.any((v < box[:, 0]) | (v > box[:, 1]), axis=(1, 2))
        if out.any():
            i = int(np.flatnonzero(out)[0])
            raise FacetError(f"{where(i)} has a vertex outside the box {box.tolist()}: "
                             f"{v[i].tolist()}; {int(out.sum())} such facet(s)")
    if mesh is not None:
        wrong = facet_orientation(mesh, facets) <= 0.0
        if wrong.any():
            i = int(np.flatnonzero(wrong)[0])
            raise FacetError(f"{where(i)} is flipped against its parent's normal; "
                             f"{int(wrong.sum())} such facet(s)")


def facet_orientation(mesh: ShellMesh, facets: FacetMesh) -> np.ndarray:
    """Cosine between each facet normal and the parent's normal at the facet's ref centroid."""
    from meshes.shape_functions import shape_grad

    cos = np.zeros(len(facets))
    fn = facets.normals()
    offs = mesh.block_offsets()
    for first, block in zip(offs, mesh.blocks):
        sel = np.flatnonzero((facets.parent >= first) & (facets.parent < first + len(block.cells)))
        if len(sel) == 0:
            continue
        X = mesh.nodes[block.cells[facets.parent[sel] - first]]
        xi = facets.ref_coords[sel].mean(axis=1)
        t = np.einsum("nkr,nkd->nrd", shape_grad(block.cell_type, xi), X)
        n = np.cross(t[:, 0], t[:, 1])
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        cos[sel] = np.einsum("nd,nd->n", n, fn[sel])
    return cos
