"""Register our filters on ``pymeshlab.MeshSet`` without importing PyMeshLab eagerly.

PyMeshLab costs about 0.3 s to import, and most uses of the library do not
need it. If it is already imported, the filters are registered at once;
otherwise a one-shot finder on ``sys.meta_path`` waits for the first
``import pymeshlab``, lets PyMeshLab's own loader run, registers, and takes
itself off the path. Nothing else is patched and nothing is printed.
"""

import importlib.abc
import importlib.util
import sys

__all__ = ["register_when_imported"]

_TARGET = "pymeshlab"


class _Loader(importlib.abc.Loader):
    """PyMeshLab's loader, followed by the registration once the module has run."""

    def __init__(self, loader, callback):
        self._loader = loader
        self._callback = callback

    def create_module(self, spec):
        return self._loader.create_module(spec)

    def exec_module(self, module):
        self._loader.exec_module(module)
        self._callback()

    def __getattr__(self, name):  # get_resource_reader, is_package, ... of the real loader
        return getattr(self._loader, name)


class _RegisterOnImport(importlib.abc.MetaPathFinder):
    """Finds nothing itself: wraps the loader of the spec the other finders give."""

    def __init__(self, callback):
        self._callback = callback

    def find_spec(self, fullname, path=None, target=None):
        if fullname != _TARGET:
            return None
        _remove(self)  # one shot; also keeps the look-up below from finding us again
        spec = importlib.util.find_spec(_TARGET)
        if spec is None or spec.loader is None:
            return None  # not installed: nothing to register, ever
        spec.loader = _Loader(spec.loader, self._callback)
        return spec


def _remove(finder):
    try:
        sys.meta_path.remove(finder)
    except ValueError:  # already removed by a concurrent import
        pass


def register_when_imported(callback):
    """Call `callback` now if PyMeshLab is imported, else right after its first import.

    Idempotent: a second call while the finder waits installs no second one.
    """
    if sys.modules.get(_TARGET) is not None:  # None: imports of it are blocked
        callback()
        return
    if not any(isinstance(f, _RegisterOnImport) for f in sys.meta_path):
        sys.meta_path.insert(0, _RegisterOnImport(callback))
