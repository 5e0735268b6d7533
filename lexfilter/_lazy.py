"""Lazy package attributes (PEP 562), so that ``import lexfilter`` stays cheap.

A package lists, for each public name, the submodule that defines it; the
submodule (and what it imports: NumPy, SciPy, the engine) is imported
on the first access to one of its names, and the value is then cached in the
package's namespace, so later accesses are plain attribute look-ups.
"""

import importlib

__all__ = ["lazy_attributes"]


def lazy_attributes(namespace, origins, submodules=()):
    """``__getattr__`` and ``__dir__`` for a package, resolving names on first use.

    Parameters
    ----------
    namespace : dict
        The package's ``globals()``; resolved names are stored there.
    origins : dict of str to str
        Public name -> submodule (relative to `package`, e.g. ``"._closed"``)
        that defines it.
    submodules : iterable of str
        Subpackages reachable as attributes (``lexfilter.core``) without an
        explicit import, as they were when the package imported them eagerly.

    Returns
    -------
    (callable, callable)
        The module-level ``__getattr__`` and ``__dir__``.
    """
    package = namespace["__name__"]
    submodules = frozenset(submodules)

    def __getattr__(name):
        if name in origins:
            value = getattr(importlib.import_module(origins[name], package), name)
        elif name in submodules:
            value = importlib.import_module(f".{name}", package)
        else:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        namespace[name] = value
        return value

    def __dir__():
        return sorted(set(namespace) | set(origins) | submodules)

    return __getattr__, __dir__
