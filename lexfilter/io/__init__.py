"""Readers and writers for MeshLab's side files (PickPoints .pp, filter scripts .mlx)."""

from ._pickpoints import PickedPoints, default_pp_path, read_pickpoints, split_seeds, write_pickpoints

__all__ = ["PickedPoints", "read_pickpoints", "write_pickpoints", "split_seeds",
           "default_pp_path"]
