"""One module per scene kind (case.kind): builds meshes, DEM scene, FE model, metrics."""
from . import conveyor, plate_validation

SCENES = {"plate_validation": plate_validation.run, "conveyor": conveyor.run}
