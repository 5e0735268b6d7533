"""Readers and writers for MeshLab's side files (PickPoints .pp, filter scripts .mlx)."""

from .._lazy import lazy_attributes

__all__ = ["PickedPoints", "read_pickpoints", "write_pickpoints", "split_seeds",
           "default_pp_path"]

# imported on first use (the reader imports NumPy and defusedxml)
__getattr__, __dir__ = lazy_attributes(globals(), {
    name: "._pickpoints" for name in __all__})
