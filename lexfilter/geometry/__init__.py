"""Geometry of point clouds: Delaunay complexes, their duals, and the simplex order."""

from .._lazy import lazy_attributes

__all__ = ["edge_radii", "triangle_radii", "tetrahedron_radii", "simplex_order",
           "triangle_order", "spatial_order"]

# imported on first use: NumPy and the engine cost an import
__getattr__, __dir__ = lazy_attributes(globals(), {
    "edge_radii": "._order", "triangle_radii": "._order", "tetrahedron_radii": "._order",
    "simplex_order": "._order", "triangle_order": "._order", "spatial_order": "._spatial",
})
