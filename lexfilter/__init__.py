"""lexfilter: lexicographic optimal homologous chains and point-cloud triangulation.

Implements D. Cohen-Steiner, A. Lieutier, J. Vuillamy, *Lexicographic optimal
homologous chains and applications to point cloud triangulations*, SoCG 2020,
as a library (:mod:`lexfilter.core`, :mod:`lexfilter.geometry`, the
pipelines below) and as PyMeshLab filters, registered on
``pymeshlab.MeshSet`` when this package is imported:

- ``generate_surface_reconstruction_lexicographic_closed``
  ("Lexicographic closed reconstruction")
- ``generate_surface_reconstruction_lexicographic_open``
  ("Lexicographic open patch")
"""

__version__ = "0.1.0"

from ._errors import *  # noqa: F401,F403
from ._errors import __all__ as _errors_all
from .core import lexicographic_minimal_filling, lexicographic_optimal_homologous_chain
from .io._mlx import apply_filter_script, read_filter_script, write_filter_script
from .reconstruction import (ClosedReconstruction, OpenReconstruction, Reconstructor,
                             reconstruct_closed, reconstruct_open)

__all__ = ["reconstruct_closed", "reconstruct_open", "Reconstructor", "ClosedReconstruction",
           "OpenReconstruction", "lexicographic_optimal_homologous_chain",
           "lexicographic_minimal_filling", "apply_filter_script", "read_filter_script",
           "write_filter_script", "register"] + list(_errors_all)


def register(meshset_class=None):
    """Bind the lexfilter filters on ``pymeshlab.MeshSet``; idempotent. Returns their names."""
    from .meshlab import register as _register
    return _register(meshset_class)


try:
    import pymeshlab as _pymeshlab  # noqa: F401
except ImportError:  # the library works without PyMeshLab; only the filters need it
    pass
else:
    register()
