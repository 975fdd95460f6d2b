"""STL files for the LIGGGHTS wall, and the sidecar that maps triangle ids back to elements.

What LIGGGHTS 3.8 reads (src/input_mesh_tri.cpp, ``meshtrifile_stl``): a file whose first
token is ``solid`` is ASCII, anything else is binary. In ASCII only the first token of each
line matters (``solid``, ``facet normal``, ``outer``, ``vertex``, ``endloop``, ``endfacet``,
``endsolid``); other lines are ignored, the rest of the ``solid`` line is never read, the
facet normal is recomputed, and several ``solid ... endsolid`` blocks in a row are accepted.
There is no per-facet tag the reader keeps: the triangle id is the 0-based count of accepted
facets in file order (the binary 2-byte attribute is discarded too). So:

- the map back to elements is **file order + the sidecar** written by ``write_facet_map``;
  valid only if no facet is dropped, hence ``validate_facets`` before writing and the check
  of the "containing N triangle(s)" log line afterwards;
- for people reading the file, ``solid_per_element=True`` writes one ``solid element_<n>``
  block per parent element (LIGGGHTS accepts it, ids unchanged); the default single solid
  names the element and facet counts in its name line.

Sidecar format (CSV, one row per facet, row i = LIGGGHTS triangle id i)::

    # triangle_id,parent,local,xi0,eta0,xi1,eta1,xi2,eta2
    0,0,0,-1,-1,1,-1,1,1
    ...

``parent`` is the global element number (ShellMesh blocks concatenated), ``local`` the facet
index inside it, (xi_j, eta_j) the facet vertices in the parent's reference coordinates.
Binary STL stores float32 vertices (about 1e-7 relative); ASCII keeps 17 significant digits.
"""
from __future__ import annotations

import struct

import numpy as np

from .facets import FacetMesh

_MAP_HEADER = "triangle_id,parent,local,xi0,eta0,xi1,eta1,xi2,eta2"


def write_stl(path, facets: FacetMesh, binary: bool = False, name: str = "belt",
              solid_per_element: bool = False) -> None:
    v = np.asarray(facets.vertices, dtype=np.float64)
    n = facets.normals() if len(v) else np.zeros((0, 3))
    n = np.nan_to_num(n)
    if binary:
        _write_binary(path, v, n, name)
        return
    rows = np.concatenate([n, v.reshape(-1, 9)], axis=1)
    facet_fmt = ("facet normal %.17g %.17g %.17g\n outer loop\n"
                 "  vertex %.17g %.17g %.17g\n  vertex %.17g %.17g %.17g\n  vertex %.17g %.17g %.17g\n"
                 " endloop\nendfacet\n")
    with open(path, "w") as fh:
        if not solid_per_element:
            n_el = len(np.unique(facets.parent))
            fh.write(f"solid {name} elements={n_el} facets={len(v)}\n")
            fh.write("".join(facet_fmt % tuple(r) for r in rows))
            fh.write(f"endsolid {name}\n")
            return
        # one solid per run of facets with the same parent (facets are grouped by parent)
        starts = np.flatnonzero(np.r_[True, facets.parent[1:] != facets.parent[:-1]])
        ends = np.r_[starts[1:], len(v)]
        parts = []
        for s, e in zip(starts, ends):  # per element, only for human-readable output
            el = int(facets.parent[s])
            parts.append(f"solid element_{el}\n" + "".join(facet_fmt % tuple(r) for r in rows[s:e])
                         + f"endsolid element_{el}\n")
        fh.write("".join(parts))


def _write_binary(path, v, n, name):
    header = f"{name} (binary STL, ids = facet order; see facet map)".encode()[:80].ljust(80, b" ")
    rec = np.zeros(len(v), dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")]))
    rec["n"] = n
    rec["v"] = v
    with open(path, "wb") as fh:
        fh.write(header)
        fh.write(struct.pack("<I", len(v)))
        fh.write(rec.tobytes())


def read_stl(path, return_names: bool = False):
    """Vertices (F, 3, 3) of an ASCII or binary STL, in file order.

    With ``return_names`` also the name of the solid each facet belongs to (ASCII; binary
    files give the header text for every facet).
    """
    with open(path, "rb") as fh:
        data = fh.read()
    if _is_ascii_solid(data):
        verts, names, current = [], [], ""
        for line in data.decode("ascii", errors="replace").splitlines():
            tok = line.split()
            if not tok:
                continue
            if tok[0] == "solid":
                current = " ".join(tok[1:])
            elif tok[0] == "vertex":
                verts.append([float(t) for t in tok[1:4]])
            elif tok[0] == "endfacet":
                names.append(current)
        v = np.array(verts, dtype=np.float64).reshape(-1, 3, 3)
        if len(names) != len(v):
            raise ValueError(f"{path}: {len(v)} facets but {len(names)} endfacet lines")
    else:
        (count,) = struct.unpack("<I", data[80:84])
        rec = np.frombuffer(data, dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")]),
                            count=count, offset=84)
        v = rec["v"].astype(np.float64)
        names = [data[:80].decode("ascii", errors="replace").strip()] * count
    return (v, names) if return_names else v


def _is_ascii_solid(data: bytes) -> bool:
    # a binary file may start with "solid" too; ASCII if the size is not that of a binary one
    if not data[:5].lower() == b"solid":
        return False
    if len(data) >= 84:
        (count,) = struct.unpack("<I", data[80:84])
        if 84 + 50 * count == len(data):
            return False
    return True


def write_facet_map(path, facets: FacetMesh) -> None:
    """CSV sidecar: row i = LIGGGHTS triangle id i -> parent, local, reference coordinates."""
    F = len(facets)
    cols = np.concatenate([np.arange(F)[:, None], facets.parent[:, None], facets.local[:, None],
                           facets.ref_coords.reshape(F, 6)], axis=1)
    fmt = ["%d", "%d", "%d"] + ["%.17g"] * 6
    np.savetxt(path, cols, fmt=fmt, delimiter=",", header=_MAP_HEADER)


def read_facet_map(path):
    """(parent (F,), local (F,), ref_coords (F, 3, 2)) from a sidecar, indexed by triangle id."""
    with open(path) as fh:
        head = fh.readline().lstrip("#").strip()
    if head != _MAP_HEADER:
        raise ValueError(f"{path}: not a facet map (header {head!r}, expected {_MAP_HEADER!r})")
    a = np.loadtxt(path, delimiter=",", ndmin=2)
    a = a.reshape(-1, 9)
    if not np.array_equal(a[:, 0], np.arange(len(a))):
        raise ValueError(f"{path}: triangle ids must be 0..F-1 in order")
    return a[:, 1].astype(np.int64), a[:, 2].astype(np.int64), a[:, 3:].reshape(-1, 3, 2)


def load_facets(stl_path, map_path) -> FacetMesh:
    """FacetMesh rebuilt from an STL and its sidecar (checks that the counts agree)."""
    v = read_stl(stl_path)
    parent, local, ref = read_facet_map(map_path)
    if len(v) != len(parent):
        raise ValueError(f"{stl_path} has {len(v)} facets but {map_path} maps {len(parent)}")
    return FacetMesh(v, parent, local, ref)
