"""The exception hierarchy of lexfilter.

Every error raised for bad user input is a :class:`LexfilterError`, which is
a :class:`ValueError`, so ``except ValueError`` keeps working for callers that
do not know this package. Messages name the argument and the problem.
"""

__all__ = [
    "LexfilterError",
    "InvalidInputError",
    "NotABoundaryError",
    "NotACycleError",
    "SeedError",
    "BoundaryError",
    "DegenerateInputError",
    "FileFormatError",
    "FilterScriptError",
    "BackendUnavailableError",
    "MemoryBudgetError",
    "LexfilterWarning",
]


class LexfilterError(ValueError):
    """Base class of every error lexfilter raises for bad input."""


class InvalidInputError(LexfilterError):
    """An argument has the wrong shape, dtype, range or content."""


class NotABoundaryError(LexfilterError):
    """The requested (d-1)-cycle is not the boundary of any d-chain."""


class NotACycleError(LexfilterError):
    """A chain given as a boundary has a non-empty boundary itself."""


class SeedError(LexfilterError):
    """Inside/outside seeds are missing, contradictory or unusable."""


class BoundaryError(LexfilterError):
    """A boundary polyline for the open patch is unusable."""


class DegenerateInputError(LexfilterError):
    """The geometry admits no 3D triangulation (too few, coplanar, ...)."""


class FileFormatError(LexfilterError):
    """A file (PickPoints .pp, filter script .mlx, mesh) could not be read."""


class FilterScriptError(LexfilterError):
    """A MeshLab filter script names an unknown filter or a bad parameter."""


class BackendUnavailableError(LexfilterError):
    """A requested optional backend (e.g. CGAL) is not built/installed."""


class MemoryBudgetError(LexfilterError):
    """The estimated peak memory exceeds the allowed budget."""


class LexfilterWarning(UserWarning):
    """Legal but suspicious input or result (e.g. few points on the surface)."""
