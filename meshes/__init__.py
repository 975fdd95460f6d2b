"""Geometry, FE meshes and the STL/VTK exchange files (numpy only, plus gmsh/meshio)."""
