"""Facets, STL + sidecar, gmsh mixed meshes, validation, and the real LIGGGHTS reader."""
from __future__ import annotations

import os
import re
import subprocess

import numpy as np
import pytest

from conftest import need

from meshes.shape_functions import shape
from meshes.facets import FacetError, FacetMesh, facet_orientation, facets_from_mesh, validate_facets
from meshes.gmsh_io import read_gmsh, write_gmsh
from meshes.plate_geometry import plate_mesh
from meshes.stl import load_facets, read_stl, write_facet_map, write_stl

LIGGGHTS = "/usr/bin/liggghts"


def mixed_msh(path):
    """Two squares side by side: left quad8 (recombined), right triangle6; quadratic, incomplete."""
    import gmsh
    gmsh.initialize(["-noenv"])
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("mixed")
        g = gmsh.model.geo
        p = [g.addPoint(x, y, 0.0) for x, y in ((0, 0), (0.3, 0), (0.6, 0), (0.6, 0.3), (0.3, 0.3), (0, 0.3))]
        ln = [g.addLine(p[a], p[b]) for a, b in ((0, 1), (1, 2), (2, 3), (3, 4), (4, 5), (5, 0), (1, 4))]
        s1 = g.addPlaneSurface([g.addCurveLoop([ln[0], ln[6], ln[4], ln[5]])])
        g.addPlaneSurface([g.addCurveLoop([ln[1], ln[2], ln[3], -ln[6]])])
        for c in ln:
            g.mesh.setTransfiniteCurve(c, 4)
        g.mesh.setTransfiniteSurface(s1)
        g.mesh.setRecombine(2, s1)
        g.synchronize()
        gmsh.option.setNumber("Mesh.ElementOrder", 2)
        gmsh.option.setNumber("Mesh.SecondOrderIncomplete", 1)
        gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
        gmsh.model.mesh.generate(2)
        gmsh.write(str(path))
    finally:
        gmsh.finalize()


@pytest.fixture(scope="module")
def mixed(tmp_path_factory):
    path = tmp_path_factory.mktemp("mesh") / "mixed.msh"
    mixed_msh(path)
    return read_gmsh(path)


def test_read_mixed(mixed, tmp_path):
    types = sorted(b.cell_type for b in mixed.blocks)
    assert types == ["quad8", "triangle6"]
    write_gmsh(tmp_path / "again.msh", mixed)
    back = read_gmsh(tmp_path / "again.msh")
    assert np.allclose(back.nodes, mixed.nodes)
    assert [b.cell_type for b in back.blocks] == [b.cell_type for b in mixed.blocks]
    assert all(np.array_equal(a.cells, b.cells) for a, b in zip(back.blocks, mixed.blocks))


@pytest.mark.parametrize("split,per", [("coarse", {"triangle6": 1, "quad8": 2}),
                                       ("fine", {"triangle6": 4, "quad8": 8})])
def test_mixed_round_trip(mixed, tmp_path, split, per):
    f = facets_from_mesh(mixed, split)
    validate_facets(f, mesh=mixed)
    assert len(f) == sum(per[b.cell_type] * len(b.cells) for b in mixed.blocks)
    stl, fmap = tmp_path / "belt.stl", tmp_path / "belt.csv"
    write_stl(stl, f)
    write_facet_map(fmap, f)
    g = load_facets(stl, fmap)
    assert np.array_equal(g.parent, f.parent) and np.array_equal(g.local, f.local)
    assert np.allclose(g.vertices, f.vertices, rtol=0, atol=1e-15)
    # every facet's vertices lie on its parent: x(ref_coords) through that element's map
    types = np.concatenate([[b.cell_type] * len(b.cells) for b in mixed.blocks])
    cells = [c for b in mixed.blocks for c in b.cells]
    for ct in set(types):
        idx = np.flatnonzero(types[g.parent] == ct)
        X = mixed.nodes[np.array([cells[p] for p in g.parent[idx]])]
        N = shape(ct, g.ref_coords[idx].reshape(-1, 2)).reshape(len(idx), 3, -1)
        assert np.allclose(np.einsum("fvk,fkd->fvd", N, X), g.vertices[idx], atol=1e-12)
    # each quad's facets all map to the same quad, and a quad has exactly that many
    q = types[g.parent] == "quad8"
    counts = np.bincount(g.parent[q])
    assert set(counts[counts > 0]) == {per["quad8"]}
    assert np.all(facet_orientation(mixed, g) > 0.99)


def test_offset_and_normals():
    m = plate_mesh(1.0, 0.5, 0.1, "quad8", distort=0.2)
    f = facets_from_mesh(m, "fine", offset=0.004)
    assert np.allclose(f.vertices[:, :, 2], 0.004)
    assert np.allclose(f.normals(), [0, 0, 1])
    validate_facets(f, box=[[0, 1], [0, 0.5], [0, 0.01]], mesh=m)
    with pytest.raises(FacetError, match="outside the box"):
        validate_facets(f, box=[[0, 1], [0, 0.5], [-0.01, 0.001]])


def test_binary_stl(tmp_path):
    f = facets_from_mesh(plate_mesh(1.0, 0.5, 0.1, "triangle6"), "fine")
    write_stl(tmp_path / "b.stl", f, binary=True)
    v = read_stl(tmp_path / "b.stl")
    assert v.shape == f.vertices.shape and np.allclose(v, f.vertices, atol=1e-7)
    write_stl(tmp_path / "s.stl", f, solid_per_element=True)
    v, names = read_stl(tmp_path / "s.stl", return_names=True)
    assert names[0] == f"element_{f.parent[0]}" and names[-1] == f"element_{f.parent[-1]}"


def test_degenerate_and_duplicate():
    f = facets_from_mesh(plate_mesh(1.0, 0.5, 0.25, "quad8"))
    v = f.vertices.copy()
    v[3, 2] = v[3, 0] + 1e-9  # two coincident vertices: LIGGGHTS would drop it silently
    with pytest.raises(FacetError, match=r"facet 3 \(parent element 1, local 1\) is degenerate"):
        validate_facets(FacetMesh(v, f.parent, f.local, f.ref_coords))
    v = f.vertices.copy()
    v[2, 2] = 0.5 * (v[2, 0] + v[2, 1])  # collinear
    with pytest.raises(FacetError, match="facet 2 .*area .* below 1e-10"):
        validate_facets(FacetMesh(v, f.parent, f.local, f.ref_coords))
    v = np.concatenate([f.vertices, f.vertices[5:6, [1, 2, 0]]])  # same set, rotated order
    g = FacetMesh(v, np.r_[f.parent, 99], np.r_[f.local, 0], np.concatenate([f.ref_coords, f.ref_coords[5:6]]))
    with pytest.raises(FacetError, match=r"duplicate facets: facet 5 .* and facet %d " % (len(v) - 1)):
        validate_facets(g)


def _liggghts_count(tmp_path, stl):
    inp = tmp_path / "in.check"
    inp.write_text(f"""atom_style granular
atom_modify map array sort 0 0
boundary f f f
newton off
communicate single vel yes
units si
region domain block -0.1 1.1 -0.1 0.6 -0.1 0.1 units box
create_box 1 domain
neighbor 0.002 bin
neigh_modify delay 0
fix m1 all property/global youngsModulus peratomtype 5.e6
fix m2 all property/global poissonsRatio peratomtype 0.45
fix m3 all property/global coefficientRestitution peratomtypepair 1 0.3
fix m4 all property/global coefficientFriction peratomtypepair 1 0.5
pair_style gran model hertz tangential history
pair_coeff * *
timestep 1e-5
fix belt all mesh/surface file {stl} type 1
run 0
""")
    out = subprocess.run([LIGGGHTS, "-in", str(inp), "-log", str(tmp_path / "log")], cwd=tmp_path,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    hits = re.findall(r"containing (\d+) triangle", out.stdout)
    assert hits, out.stdout[-2000:]
    return int(hits[-1])


@pytest.mark.parametrize("binary,per_element", [(False, False), (True, False), (False, True)])
def test_liggghts_reads_all_facets(tmp_path, binary, per_element):
    need("liggghts")
    m = plate_mesh(1.0, 0.5, 0.1, "quad8", distort=0.2)
    f = facets_from_mesh(m, "fine", offset=0.002)
    validate_facets(f, box=[[-0.1, 1.1], [-0.1, 0.6], [-0.1, 0.1]], mesh=m)
    stl = tmp_path / "belt.stl"
    write_stl(stl, f, binary=binary, solid_per_element=per_element)
    assert _liggghts_count(tmp_path, stl) == len(f)


def test_scene_turns_a_bad_facet_into_a_user_error():
    """A mesh LIGGGHTS would silently alter stops the run with a one-paragraph MeshError."""
    from coupler.errors import MeshError, UserError
    from coupler.scenes.common import validate
    from meshes.facets import FacetMesh

    v = np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 0], [1, 0, 0], [2, 0, 0]]], float)  # 2nd: collinear
    fac = FacetMesh(v, np.array([0, 1]), np.array([0, 0]), np.zeros((2, 3, 2)))
    with pytest.raises(MeshError) as err:
        validate(fac, np.array([[-1, 3], [-1, 3], [-1, 3]]), "the test belt")
    assert isinstance(err.value, UserError)
    assert "facet 1" in str(err.value) and "the test belt" in str(err.value)
