"""Two-way coupled DEM (LIGGGHTS) / FE shell (DOLFINx) simulation of conveyor belts."""
__version__ = "0.1.0"
