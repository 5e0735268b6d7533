"""lexfilter: lexicographic optimal homologous chains and point-cloud triangulation.

Implements D. Cohen-Steiner, A. Lieutier, J. Vuillamy, *Lexicographic optimal
homologous chains and applications to point cloud triangulations*, SoCG 2020,
as a library (:mod:`lexfilter.core`, :mod:`lexfilter.geometry`, the
pipelines below) and as PyMeshLab filters, registered on
``pymeshlab.MeshSet`` as soon as both this package and PyMeshLab are
imported (in either order):

- ``generate_surface_reconstruction_lexicographic_closed``
  ("Lexicographic closed reconstruction")
- ``generate_surface_reconstruction_lexicographic_open``
  ("Lexicographic open patch")

Importing the package is cheap: the pipelines, NumPy, SciPy, the C++
engine and PyMeshLab are imported on first use of a name that needs them.
"""

__version__ = "0.1.0"

from ._errors import *  # noqa: F401,F403
from ._errors import __all__ as _errors_all
from ._lazy import lazy_attributes
from ._pymeshlab_hook import register_when_imported

__all__ = ["reconstruct_closed", "reconstruct_open", "Reconstructor", "ClosedReconstruction",
           "OpenReconstruction", "lexicographic_optimal_homologous_chain",
           "lexicographic_minimal_filling", "apply_filter_script", "read_filter_script",
           "write_filter_script", "register"] + list(_errors_all)

__getattr__, __dir__ = lazy_attributes(globals(), {
    "lexicographic_minimal_filling": ".core",
    "lexicographic_optimal_homologous_chain": ".core",
    "apply_filter_script": ".io._mlx",
    "read_filter_script": ".io._mlx",
    "write_filter_script": ".io._mlx",
    "ClosedReconstruction": ".reconstruction",
    "OpenReconstruction": ".reconstruction",
    "Reconstructor": ".reconstruction",
    "reconstruct_closed": ".reconstruction",
    "reconstruct_open": ".reconstruction",
}, submodules=["core", "geometry", "reconstruction", "io", "meshlab"])


def register(meshset_class=None):
    """Bind the lexfilter filters on ``pymeshlab.MeshSet``; idempotent. Returns their names."""
    from .meshlab import register as _register
    return _register(meshset_class)


register_when_imported(register)
