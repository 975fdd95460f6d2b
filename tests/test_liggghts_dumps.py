"""The per-facet force dump read back from the real LIGGGHTS 3.8: its binary dump (what the
adapter writes) and its ASCII dump of the same steps give the same fields, and a truncated
binary dump is refused, not misread."""
import subprocess

import numpy as np
import pytest

from adapters import liggghts_scripts as S
from adapters.interfaces import DemMaterial, DemScene, Plane
from adapters.liggghts_vtk_polydata import read_cell_fields
from meshes.facets import facets_from_mesh
from meshes.plate_geometry import plate_mesh
from meshes.stl import write_stl

R = 0.006


def test_binary_and_ascii_dumps_agree(tmp_path):
    L, W = 0.1, 0.05
    mat = DemMaterial(R, 2650.0, 5e7, 0.25, 0.4, 0.5, 0.0)
    sc = DemScene(np.array([[-0.02, L + 0.02], [-0.02, W + 0.02], [-0.02, 0.1]]), mat, 4e-5,
                  side_walls=[Plane(0, 0.0), Plane(0, L), Plane(1, 0.0), Plane(1, W)],
                  fill_region=np.array([[0, L], [0, W], [2 * R, 0.06]]), fill_fraction=0.3)
    fac = facets_from_mesh(plate_mesh(L, W, 0.025, "quad9"), "coarse")
    write_stl(tmp_path / "belt.stl", fac)
    lines = (S.header(sc) + S.belt_mesh("belt.stl", model=S.contact_model(mat)) + S.pour(sc) + S.run(3000, 1000)
             + ["dump da all mesh/vtk 50 a_*.vtk id area f belt"] + S.sample("b_*.vtk", 50, 100))
    (tmp_path / "in.txt").write_text("\n".join(lines) + "\n")
    subprocess.run(["liggghts", "-in", "in.txt", "-log", "log.txt", "-echo", "none"], cwd=tmp_path, check=True,
                   stdout=subprocess.DEVNULL)
    steps = sorted(int(p.stem.split("_")[1]) for p in tmp_path.glob("b_*.vtk"))
    assert steps == [3000, 3050, 3100]
    loaded = 0.0
    for step in steps:
        b = read_cell_fields(tmp_path / f"b_{step}.vtk")
        assert (tmp_path / f"b_{step}.vtk").read_bytes().split(b"\n")[2] == b"BINARY"
        a = read_cell_fields(tmp_path / f"a_{step}.vtk")
        assert sorted(a) == sorted(b) == ["area", "f", "meshid"]
        np.testing.assert_array_equal(b["meshid"][:, 0], np.arange(len(fac.vertices)))
        # ASCII carries 11 significant digits of the doubles the binary dump holds exactly
        fmax = np.abs(b["f"]).max()
        np.testing.assert_allclose(a["f"], b["f"], rtol=0, atol=1e-10 * fmax)
        np.testing.assert_allclose(a["area"], b["area"], rtol=1e-10)
        loaded = max(loaded, -b["f"][:, 2].sum())
    assert loaded > 0  # the bed weighs on the plate: the compared forces are not all zero
    data = (tmp_path / f"b_{steps[1]}.vtk").read_bytes()
    (tmp_path / "cut.vtk").write_bytes(data[: len(data) - 100])
    with pytest.raises(ValueError):
        read_cell_fields(tmp_path / "cut.vtk")
