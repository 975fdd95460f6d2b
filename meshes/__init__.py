"""Geometry, FE meshes and the STL exchange files (numpy only, plus gmsh/meshio).

The readers of LIGGGHTS' output files live with the DEM adapter:
``adapters/liggghts_vtk_polydata.py`` and ``adapters/liggghts_dump_local.py``."""
