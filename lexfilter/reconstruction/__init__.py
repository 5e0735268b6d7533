"""Point-cloud pipelines: closed (watertight) reconstruction and open patch."""

from .._lazy import lazy_attributes

__all__ = ["reconstruct_closed", "reconstruct_open", "Reconstructor", "ClosedReconstruction",
           "OpenReconstruction", "ReconstructionInfo", "SeedReport", "SurfaceTopology",
           "surface_topology", "insert_skipped_points", "selected_part_seed",
           "selected_region_ring"]

# imported on first use, so that a closed run never imports the open pipeline (SciPy)
__getattr__, __dir__ = lazy_attributes(globals(), {
    "ClosedReconstruction": "._closed", "ReconstructionInfo": "._closed",
    "SeedReport": "._closed", "reconstruct_closed": "._closed",
    "insert_skipped_points": "._interpolate",
    "OpenReconstruction": "._open", "reconstruct_open": "._open",
    "Reconstructor": "._reconstructor",
    "SurfaceTopology": "._topology", "surface_topology": "._topology",
    "selected_part_seed": "._selection", "selected_region_ring": "._selection",
})
