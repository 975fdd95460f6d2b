"""The bulk's load per FE element (coupler/transfer/element_loads.py): the facet forces summed per
element, over the element's wall area as traction, pressure and shear. Exact sums on a hand-made wall;
the real run's file is checked in test_conveyor.py (test_result_files)."""
import numpy as np
import pytest

from coupler.transfer.element_loads import element_loads
from meshes.facets import FacetMesh


def _wall():
    """Two unit squares side by side in z = 0 (elements 7 and 3), each split into two facets, normals +z;
    the second square tilted by 30 deg about x so its normal is (0, -sin 30, cos 30)."""
    c, s = np.cos(np.pi / 6), np.sin(np.pi / 6)
    sq = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    tilted = np.array([[2, 0, 0], [3, 0, 0], [3, c, s], [2, c, s]], float)
    tris = []
    for q in (sq, tilted):
        tris += [q[[0, 1, 2]], q[[0, 2, 3]]]
    return FacetMesh(np.array(tris), parent=[7, 7, 3, 3], local=[0, 1, 0, 1], ref_coords=np.zeros((4, 3, 2))), (c, s)


def test_facet_forces_sum_per_element_and_divide_by_its_area():
    wall, (c, s) = _wall()
    # element 7: 10 N pressing down (-z) and 2 N along x, split unevenly over its facets
    # element 3: 6 N along its inward normal -n = (0, s, -c), nothing tangential
    F = np.array([[0.5, 0, -3.0], [1.5, 0, -7.0], [0, 2 * s, -2 * c], [0, 4 * s, -4 * c]])
    e = element_loads(wall, F)
    assert e.element.tolist() == [3, 7]  # sorted element ids, each once
    assert e.area == pytest.approx([1.0, 1.0], rel=1e-12)
    assert e.force[1] == pytest.approx([2.0, 0.0, -10.0], abs=1e-12)
    assert e.force[0] == pytest.approx([0.0, 6 * s, -6 * c], abs=1e-12)
    assert e.normal[1] == pytest.approx([0, 0, 1], abs=1e-12) and e.normal[0] == pytest.approx([0, -s, c], abs=1e-12)
    assert e.pressure == pytest.approx([6.0, 10.0], rel=1e-12)  # Pa on 1 m^2: the force along -n
    assert e.shear == pytest.approx([0.0, 2.0], abs=1e-12)
    assert e.traction[1] == pytest.approx([2.0, 0.0, -10.0], abs=1e-12)
    assert e.centroid[1] == pytest.approx([0.5, 0.5, 0.0], abs=1e-12)
    # the total is kept exactly: what the DEM put on the wall
    assert e.force.sum(axis=0) == pytest.approx(F.sum(axis=0), abs=1e-12)


def test_a_force_array_that_does_not_match_the_wall_is_refused():
    wall, _ = _wall()
    with pytest.raises(ValueError, match="3 facet forces for 4 facets"):
        element_loads(wall, np.zeros((3, 3)))
