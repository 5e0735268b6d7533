"""Geometry of point clouds: Delaunay complexes, their duals, and the simplex order."""

from ._order import (edge_radii, simplex_order, tetrahedron_radii, triangle_order,
                     triangle_radii)
from ._spatial import spatial_order

__all__ = ["edge_radii", "triangle_radii", "tetrahedron_radii", "simplex_order",
           "triangle_order", "spatial_order"]
