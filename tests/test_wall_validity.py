"""Every DEM wall the coupler writes is valid or refused before LIGGGHTS reads it:
collapsed and inverted facets, the periodic seam, and the in-plane slide of a periodic belt
that collapsed the seam's facets of a fabric belt during its start-up. No engine runs here:
the wall is numpy, and the refusal must come before the DEM engine starts."""
import numpy as np
import pytest

from adapters.interfaces import DemMaterial, DemScene
from coupler.errors import MeshError
from coupler.scenes.common import ShellWallProblem
from meshes.belt_geometry import belt_mesh
from meshes.facets import facets_from_mesh
from meshes.wall_validity import MIN_KEEP, check_wall, quality

R = 0.01  # particle radius of the scene, m


def _problem(pitch=1.0, spans=2):
    bm = belt_mesh(0.8, pitch, spans, 30.0, 0.315, h=0.1, layer=0.04, cell_type="quad9")
    L = pitch * spans
    box = np.array([[0.0, L], [-0.6, 0.6], [-0.2, 0.5]])
    scene = DemScene(box, DemMaterial(R, 2650.0, 1e7, 0.25, 0.4, 0.6, 0.0), 1e-5, periodic=(True, False, False))
    case = {"transfer": {"split": "coarse", "method": "paper"}}
    return bm, ShellWallProblem(case, bm.mesh, scene, None, offset=0.006)


def test_quality_is_one_for_equilateral_and_zero_for_degenerate():
    eq = np.array([[[0, 0, 0], [1, 0, 0], [0.5, np.sqrt(3) / 2, 0]]], float)
    flat = np.array([[[0, 0, 0], [1, 0, 0], [2, 0, 0]]], float)
    assert quality(eq)[0] == pytest.approx(1.0, abs=1e-12)
    assert quality(flat)[0] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("share", [1.0, 0.45])
def test_a_node_moved_onto_its_neighbour_is_refused_before_the_engine_reads_the_wall(share):
    # share 1: one node onto the other (the element folds); 0.45: both towards each other,
    # 10 % of the edge left (the element holds, its facets collapse below MIN_KEEP)
    bm, p = _problem()
    n = bm.mesh.nodes
    p.wall(None, "the undeformed belt")
    # a corner node in mid-span on the centre roll's part moved onto the next corner node
    # across the belt (along y: a move along the periodic x would not reach the wall)
    row = np.flatnonzero((np.abs(n[:, 0] - 0.5) < 1e-9) & (np.abs(n[:, 2]) < 1e-9) & (n[:, 1] >= -1e-9))
    ys = np.unique(np.round(n[row, 1], 9))
    i = row[np.argmin(np.abs(n[row, 1] - ys[0]))]
    j = row[np.argmin(np.abs(n[row, 1] - ys[2]))]  # ys[1] is the mid-side node between them
    u = np.zeros_like(n)
    u[i] = share * (n[j] - n[i])
    if share < 1.0:
        u[j] = -u[i]
    with pytest.raises(MeshError) as e:
        p.wall(u, "iteration 2, swap 7")
    msg = str(e.value)
    # the clear error names the swap, the problem, the facet and where it is, and what to change
    assert "iteration 2, swap 7" in msg and "collapsed" in msg and "x = " in msg
    assert "facet" in msg
    assert "belt.element_size" in msg and "dem.max_jump" in msg


def test_a_flipped_facet_is_refused_as_inverted():
    bm, p = _problem()
    ref = p.wall(None, "undeformed")
    flipped = facets_from_mesh(bm.mesh, offset=0.006)
    flipped.vertices = flipped.vertices.copy()
    flipped.vertices[5] = flipped.vertices[5][[0, 2, 1]]  # same triangle, reversed
    bad = check_wall(flipped, ref)
    assert bad is not None and bad.kind == "inverted" and bad.facet == 5


def test_a_slide_along_the_periodic_axis_leaves_the_wall_valid_and_unchanged():
    # What broke a fabric belt (EP800/4, 30 kN): the start-up's drag slid the FE belt 8-13 mm
    # along x against its one axial restraint; clipping that to the box collapsed the facets
    # of the seam's first element column. Along a periodic axis the wall keeps its coordinate.
    bm, p = _problem()
    ref = p.wall(None, "undeformed")
    u = np.zeros_like(bm.mesh.nodes)
    u[:, 0] = -0.013  # more than the idler layer's first element (10 mm)
    fac = p.wall(u, "start-up 1, swap 1")
    assert np.array_equal(fac.vertices, ref.vertices)
    assert np.all(p.wall_displacement(u) == 0.0)  # and the iteration does not chase it


def test_the_seam_is_closed_where_the_fe_ends_disagree():
    bm, p = _problem()
    ref = p.wall(None, "undeformed")
    n = bm.mesh.nodes
    u = np.zeros_like(n)
    # the two end stations of the FE cell sag differently (they are one idler of the DEM cell)
    u[:, 2] = -0.002 * np.sin(np.pi * n[:, 0] / 2.0) ** 2 - 0.0015 * (n[:, 0] > 1.9) * (n[:, 0] - 1.9) / 0.1
    fac = p.wall(u, "iteration 1, swap 1")
    lo = np.abs(ref.vertices[..., 0]) < 1e-12
    hi = np.abs(ref.vertices[..., 0] - 2.0) < 1e-12
    z_lo = np.unique(np.round(fac.vertices[..., 2][lo], 12))
    z_hi = np.unique(np.round(fac.vertices[..., 2][hi], 12))
    assert np.allclose(np.sort(z_lo), np.sort(z_hi), atol=1e-12)
    # 1.5 mm apart (the offset stays along the undeformed normal: nothing more)
    assert p.seam_closed_m == pytest.approx(0.0015, rel=1e-9)


def test_a_linear_range_deflection_passes():
    # a sag of 3.3 % of the pitch (the linear shell's limit) is far from every refusal
    bm, p = _problem()
    p.wall(None, "undeformed")
    n = bm.mesh.nodes
    u = np.zeros_like(n)
    u[:, 2] = -0.033 * np.sin(np.pi * n[:, 0]) ** 2
    fac = p.wall(u, "iteration 1, swap 1")
    keep = quality(fac.vertices) / quality(p.wall(None, "undeformed").vertices)
    assert keep.min() > MIN_KEEP


def test_the_offset_stays_along_the_undeformed_normal_at_a_narrow_concave_fold():
    # corpus case c02: a 13 mm belt (offset 6.5 mm) over a 10 mm roll gap meshed by 5 mm
    # elements; a uniform 3 mm drop of the whole trough must move the wall by 3 mm, not squeeze
    # the facets at the fold (re-offsetting along the deformed normals did, to 46 % of their shape)
    bm = belt_mesh(1.2, 1.5, 2, 38.9, 0.465, h=0.075, layer=0.02, cell_type="quad9")
    box = np.array([[0.0, 3.0], [-0.8, 0.8], [-0.2, 0.6]])
    scene = DemScene(box, DemMaterial(0.029, 4800.0, 1e7, 0.25, 0.4, 0.6, 0.0), 1e-5, periodic=(True, False, False))
    p = ShellWallProblem({"transfer": {"split": "coarse", "method": "paper"}}, bm.mesh, scene, None, offset=0.0065)
    ref = p.wall(None, "undeformed")
    u = np.zeros_like(bm.mesh.nodes)
    u[:, 2] = -0.003
    fac = p.wall(u, "iteration 1, swap 1")
    assert np.allclose(fac.vertices - ref.vertices, [0.0, 0.0, -0.003], atol=1e-15)


def _two_facets(scale):
    """Two facets of longest edge 0.1 m x ``scale``; the second (a roll gap's sliver: 0.1 x
    0.005 m x scale) its own far node moved."""
    s = scale
    v = np.array([[[0, 0, 0], [0.1 * s, 0, 0], [0, 0.05 * s, 0]],
                  [[1, 0, 0], [1 + 0.1 * s, 0, 0], [1, 0.005 * s, 0]]], float)
    return v


@pytest.mark.parametrize("scale, refused", [(1.0, True), (0.2, False)])
def test_a_facet_below_the_particle_scale_may_fold_but_not_degenerate(scale, refused):
    """The same fold (the sliver's far node pushed to 30 % of its edge across and tilted 70 deg)
    breaks a wall at the particle's scale but not one whose facets are smaller than the particle
    (radius 0.05 m against a 20 x 1 mm sliver): there it is the shell's answer at a roll line's
    end, which no particle resolves. Pressed flat (quality below MIN_QUALITY_SMALL) it is refused at
    any scale; folded over (facing away) it is refused at the particle's scale only (the engine's
    walls are two-sided)."""
    from meshes.facets import FacetMesh

    def mesh(v):
        return FacetMesh(v, np.array([0, 1]), np.array([0, 0]), np.zeros((2, 3, 2)))

    v0 = _two_facets(scale)
    ref = mesh(v0)
    v = v0.copy()
    h = 0.005 * scale
    v[1, 2] = [1, 0.3 * h * np.cos(np.radians(70)), 0.3 * h * np.sin(np.radians(70))]
    p = check_wall(mesh(v), ref, radius=0.05)
    assert (p is not None) == refused
    if refused:
        assert p.kind == "collapsed" and p.facet == 1
    flat = v0.copy()
    flat[1, 2] = [1 + 0.05 * scale, 1e-4 * h, 0]  # onto the opposite edge: degenerate
    p = check_wall(mesh(flat), ref, radius=0.05)
    assert p is not None and p.kind == "collapsed" and p.facet == 1
    back = v0.copy()
    back[1, 2] = [1, 0.3 * h * np.cos(np.radians(100)), 0.3 * h * np.sin(np.radians(100))]
    p = check_wall(mesh(back), ref, radius=0.05)
    assert (p is not None) == refused
    if refused:
        assert p.facet == 1 and p.kind in ("collapsed", "inverted")
