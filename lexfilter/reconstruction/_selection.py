"""What a vertex selection means to the pipelines (the engine's selection.hpp).

The MeshLab plugins (both hosts) call the same engine functions, so a
selection gives the same seed and the same boundary in MeshLab, PyMeshLab,
the CLI and this API.

- **Closed, a selected part** (:func:`selected_part_seed`): the selected
  vertices are a part of the object's sample, e.g. a rectangle dragged across
  one tube of a torus through its whole depth. They stay in the cloud; the
  part's seed is the centroid of the largest-volume tetrahedron of the
  Delaunay triangulation of the selected vertices alone, the deepest cell the
  part spans. It lies inside the object when the part is locally convex (a
  slab of a tube, a cap, a limb): mark it inside; it lies outside when the
  part is the rim of a hole or cavity: mark it outside (inside seeds are then
  automatic).
- **Open, a selected region** (:func:`selected_region_ring`): the selected
  vertices are the patch region, and its boundary is the region's outer ring:
  the chi-shape (Duckham et al., 2008) of the region's 2D Delaunay
  triangulation in its least-squares plane. The patch is the lexicographic
  minimal chain bounded by that ring in the Delaunay complex of the region's
  points (``reconstruct_open(points, region=...)``).
"""

import numpy as np

from .._errors import InvalidInputError
from ..core._validation import as_index_array, as_points

__all__ = ["selected_part_seed", "selected_region_ring", "region_indices"]


def region_indices(selected, n_points, name="selected"):
    """Selected vertex indices from a boolean mask of length `n_points` or from
    indices; sorted, int32 (what the engine takes)."""
    sel = np.asarray(selected)
    if sel.dtype == bool:
        if sel.shape != (n_points,):
            raise InvalidInputError(f"`{name}` (shape {sel.shape}) must be a mask of shape "
                                    f"({n_points},), one entry per point")
        return np.flatnonzero(sel).astype(np.int32)
    idx = as_index_array(sel, name, upper=n_points)
    return np.sort(idx).astype(np.int32)


def selected_part_seed(points, selected):
    """The seed point of a selected part of the cloud.

    Parameters
    ----------
    points : (n, 3) float64
    selected : (n,) bool or (k,) int
        The part's vertices (a mask or indices), at least 4, not coplanar.

    Returns
    -------
    (3,) float64
        The centroid of the largest-volume tetrahedron of the Delaunay
        triangulation of the selected vertices; pass it as ``inside=`` (or
        ``outside=``) to :func:`~lexfilter.reconstruct_closed`.

    Raises
    ------
    SeedError
        Fewer than 4 selected vertices, or all in one plane.

    Examples
    --------
    >>> import numpy as np, lexfilter
    >>> from lexfilter.reconstruction import selected_part_seed
    >>> rng = np.random.default_rng(0)
    >>> p = rng.normal(size=(400, 3)); p /= np.linalg.norm(p, axis=1)[:, None]
    >>> seed = selected_part_seed(p, p[:, 0] > 0.5)   # a cap of the sphere
    >>> bool(np.linalg.norm(seed) < 1)                 # inside the sphere
    True
    """
    from .. import _engine

    pts = as_points(points)
    return _engine.selected_part_seed(pts, region_indices(selected, pts.shape[0]))


def selected_region_ring(points, selected, max_edge=0.0):
    """The outer ring of a selected region of the cloud, as a closed polyline.

    Parameters
    ----------
    points : (n, 3) float64
    selected : (n,) bool or (k,) int
        The region's vertices (a mask or indices), at least 3.
    max_edge : float
        Chi-shape threshold (a length in the region's plane): boundary edges
        longer than this are dug into while the outline stays simple. 0: 3 x
        the median edge of the region's 2D Delaunay triangulation.

    Returns
    -------
    (k + 1,) int64
        Indices into `points`, the first repeated at the end, starting at the
        smallest index and going on to its smaller neighbour.

    Raises
    ------
    BoundaryError
        Fewer than 3 selected vertices, or all on one line in the projection.
    """
    from .. import _engine

    pts = as_points(points)
    ring, _, _ = _engine.selected_region_ring(pts, region_indices(selected, pts.shape[0]),
                                              float(max_edge))
    ring = ring.astype(np.int64)
    return np.r_[ring, ring[:1]]
