"""The formed pipe belt's mesh (coupler/scenes/pipe/geometry.py): numpy only, no engine."""
import math

import numpy as np
import pytest

from coupler.scenes.pipe.geometry import developed_width, pipe_mesh, ring_mesh, roll_angles
from meshes.facets import _node_normals, facets_from_mesh


@pytest.fixture(scope="module")
def pm():
    return pipe_mesh(diameter=0.25, belt_width=1.0, thickness=0.012, pitch=1.5, n_spans=2,
                     roll_length=0.16, roll_diameter=0.108, h=0.1, n_circ=48)


def test_node_and_cell_counts(pm):
    # quad9 grid: (2 n_x + 1) rows x (2 n_psi + 1) columns, n_x = 2 spans x 15, every cell 9 nodes
    n_rows = 2 * 30 + 1
    n_cols = len(pm.node_psi) // n_rows
    assert len(pm.mesh.nodes) == n_rows * n_cols
    assert pm.mesh.n_cells == 30 * (n_cols - 1) // 2
    assert len(pm.layer_of_cell) == pm.mesh.n_cells
    # each overlap layer has the same number of cells
    assert (pm.layer_of_cell == 1).sum() == (pm.layer_of_cell == 2).sum() > 0


def test_normals_point_into_the_pipe_and_the_wall_is_the_inner_face(pm):
    n = _node_normals(pm.mesh)
    x = pm.mesh.nodes
    inward = -np.c_[np.zeros(len(x)), x[:, 1:]] / np.hypot(x[:, 1], x[:, 2])[:, None]
    cos = np.einsum("nd,nd->n", n, inward)
    assert cos.min() > 0.9  # 1 on the cylinders; the step tilts its normals by its slope (< 25 deg)
    single = pm.layer_of_cell != 2
    cells = pm.mesh.blocks[0].cells[single]
    wall = facets_from_mesh(pm.mesh, offset=+pm.thickness / 2)
    keep = np.isin(wall.parent, np.flatnonzero(single))
    r = np.hypot(wall.vertices[keep][..., 1], wall.vertices[keep][..., 2])
    # carrying face at D/2 except on the step, which climbs one thickness (its averaged node
    # normals, tilted by the slope, move the offset wall radially by 1e-6 m at most)
    assert r.min() == pytest.approx(pm.diameter / 2, abs=1e-12)
    assert r.max() <= pm.diameter / 2 + pm.thickness + 1e-6
    assert len(cells) == keep.sum() // 2


def test_overlap_pairs_one_thickness_apart_on_one_radius(pm):
    a, b = pm.overlap_pairs.T
    x = pm.mesh.nodes
    d = x[b] - x[a]
    assert np.allclose(np.linalg.norm(d, axis=1), pm.thickness, rtol=0, atol=1e-12)
    radial = np.c_[np.zeros(len(a)), x[a, 1:]] / np.hypot(x[a, 1], x[a, 2])[:, None]
    assert np.allclose(pm.pair_normal, radial, atol=1e-12)
    assert np.allclose(x[a, 0], x[b, 0])
    # every node of the inner overlap is paired, at its radius R and the outer at R + t
    assert np.allclose(np.hypot(x[a, 1], x[a, 2]), pm.radius)
    assert np.allclose(np.hypot(x[b, 1], x[b, 2]), pm.radius + pm.thickness)
    # the overlap is centred at the top
    th = np.arctan2(x[a, 2], x[a, 1])
    assert th.min() + th.max() == pytest.approx(math.pi, abs=1e-12)
    assert th.max() - th.min() == pytest.approx(pm.overlap_angle, abs=1e-12)


def test_circumference_is_the_belt_width():
    # the mesh's quadratic arcs approximate the exact spiral to O(h^4): error / 16 per halving
    err = [abs(developed_width(pipe_mesh(n_circ=n, n_spans=1, h=0.5)) - 1.0) for n in (48, 96)]
    assert err[0] < 1e-5 and err[1] < err[0] / 12
    # a layered belt: W on its neutral surface e outside the mid-surface; a curve offset by e is e x (the angle
    # it turns) longer, the spiral turns by 2 pi + phi: the mid-surface is e (2 pi + phi) shorter
    e = 1.424e-3  # m, the EP800/4 preset's
    for n in (48, 96):
        pm = pipe_mesh(n_circ=n, n_spans=1, h=0.5, thickness=0.0112, neutral_offset=e)
        short = e * (2 * math.pi + pm.overlap_angle)
        assert abs(developed_width(pm) - (1.0 - short)) < 1e-5 and short > 100 * 1e-5
    ring = ring_mesh(overlap_model="none", n_circ=48)
    assert developed_width(ring) == pytest.approx(2 * math.pi * ring.radius, rel=1e-5)
    assert ring.belt_width == pytest.approx(2 * math.pi * ring.radius)


def test_rolls_at_sixty_degrees_with_gaps_from_zero(pm):
    assert np.allclose(np.degrees(roll_angles(0.0)), [-90, -30, 30, 90, 150, -150])
    assert len(pm.rolls) == 6 * (pm.n_spans + 1)
    x = pm.mesh.nodes
    for r in pm.rolls:
        assert r.index == int(np.round((math.degrees(r.angle) + 90) / 60)) % 6
        assert np.allclose(x[r.nodes, 0], r.station * pm.pitch)
        assert r.gap.min() == pytest.approx(0.0, abs=1e-15) and (r.gap >= 0).all()
        assert np.dot(r.normal, r.axis) == pytest.approx(0.0, abs=1e-15)
        # the normal points from the roll (outside) to the pipe axis
        contact = x[r.nodes[np.argmin(r.gap)]]
        assert np.dot(r.normal, np.r_[0.0, contact[1:]]) < 0
        assert np.linalg.norm(r.bearing_b - r.bearing_a) == pytest.approx(0.16)
        # no inner-overlap node is a roll candidate
        assert not np.isin(r.nodes, pm.overlap_pairs[:, 0]).any()
    # the top roll sits on the outer overlap layer: its outer face at R + 3t/2
    top = pm.roll(0, 3)
    c = x[top.nodes[np.argmin(top.gap)]]
    assert np.hypot(c[1], c[2]) == pytest.approx(pm.radius + pm.thickness)
    # beside the contact point on one layer: gap = R_out (1 - cos dtheta)
    bottom = pm.roll(1, 0)
    th = np.arctan2(x[bottom.nodes, 2], x[bottom.nodes, 1]) + math.pi / 2
    assert np.allclose(bottom.gap, (pm.radius + pm.thickness / 2) * (1 - np.cos(th)), atol=1e-15)


def test_ring_slice_rolls_are_lines_and_the_seamless_ring_is_closed():
    ring = ring_mesh(n_x=2, n_circ=48, overlap_model="none")
    x = ring.mesh.nodes
    assert len(ring.rolls) == 6 and len(ring.overlap_pairs) == 0
    for r in ring.rolls:
        assert len(r.nodes) == 5 and np.all(r.gap == 0)
        assert np.allclose(np.arctan2(x[r.nodes, 2], x[r.nodes, 1]), r.angle)
    # merged seam: every node is used and no two nodes coincide
    used = np.unique(ring.mesh.blocks[0].cells)
    assert len(used) == len(x)
    assert len(np.unique(np.round(x / 1e-9), axis=0)) == len(x)
    assert (ring.layer_of_cell == 0).all()


def test_impossible_pipes_are_refused():
    with pytest.raises(ValueError, match="does not close"):
        pipe_mesh(diameter=0.25, belt_width=0.8)
    with pytest.raises(ValueError, match="two turns"):
        pipe_mesh(diameter=0.25, belt_width=2.0)
