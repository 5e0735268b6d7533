"""lexfilter: lexicographic optimal homologous chains and point-cloud triangulation.

Implements D. Cohen-Steiner, A. Lieutier, J. Vuillamy, *Lexicographic optimal
homologous chains and applications to point cloud triangulations*, SoCG 2020,
as a library and as PyMeshLab filters.
"""

__version__ = "0.1.0"

from ._errors import *  # noqa: F401,F403
from ._errors import __all__ as _errors_all

__all__ = list(_errors_all)
