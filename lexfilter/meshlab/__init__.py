"""PyMeshLab adapter: our filters as ``pymeshlab.MeshSet`` methods.

``register()`` binds every filter of ``plugin_manifest.json`` on
``MeshSet`` with ``setattr``, the way PyMeshLab binds its own filters. It is
idempotent and patches nothing else. ``import lexfilter`` calls it when
PyMeshLab is imported (at once, or on PyMeshLab's first import).
"""

from .._lazy import lazy_attributes
from ._manifest import coerce_parameters, filter_spec, load_manifest

__all__ = ["register", "registered_filters", "load_manifest", "filter_spec",
           "coerce_parameters"]

# the filters' bodies import NumPy and the readers: only when a method is made
__getattr__, __dir__ = lazy_attributes(globals(), {"make_method": "._filters"})


def register(meshset_class=None):
    """Bind our filters on ``pymeshlab.MeshSet`` (or `meshset_class`); return their names."""
    from ._filters import make_method

    if meshset_class is None:
        import pymeshlab
        meshset_class = pymeshlab.MeshSet
    names = []
    for spec in load_manifest()["filters"]:
        name = spec["python_name"]
        current = getattr(meshset_class, name, None)
        if current is None or getattr(current, "_lexfilter", False):
            setattr(meshset_class, name, make_method(name))
        names.append(name)
    return names


def registered_filters():
    """Python names of our filters, in manifest order."""
    return [spec["python_name"] for spec in load_manifest()["filters"]]
