"""Point-cloud pipelines: closed (watertight) reconstruction and open patch."""

from ._closed import ClosedReconstruction, ReconstructionInfo, SeedReport, reconstruct_closed
from ._interpolate import insert_skipped_points
from ._open import OpenReconstruction, reconstruct_open
from ._reconstructor import Reconstructor
from ._topology import SurfaceTopology, surface_topology

__all__ = ["reconstruct_closed", "reconstruct_open", "Reconstructor", "ClosedReconstruction",
           "OpenReconstruction", "ReconstructionInfo", "SeedReport", "SurfaceTopology",
           "surface_topology", "insert_skipped_points"]
