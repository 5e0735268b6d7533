"""PyMeshLab adapter: our filters as ``pymeshlab.MeshSet`` methods.

``register()`` loads the native plugin's PyMeshLab 2025.7 build when
``lexfilter install-meshlab-plugin`` has put it in ``plugins/`` (then
``filter_list``, ``apply_filter``, ``print_filter_parameter_list``,
``filter_parameter_values`` and the filter scripts know our filters
natively), and binds every filter of ``plugin_manifest.json`` on ``MeshSet``:
with ``pymeshlab.bind_function`` (PyMeshLab's own binding) when the native
build covers all of the filter's parameters and seed sources, else with the
Python implementation (``setattr``, the way PyMeshLab binds its own
filters). It is idempotent and patches nothing else. ``import lexfilter``
calls it when PyMeshLab is imported (at once, or on PyMeshLab's first import).
"""

import warnings

from .._errors import LexfilterWarning
from .._lazy import lazy_attributes
from ._install import installed_plugin
from ._manifest import coerce_parameters, filter_spec, load_manifest

__all__ = ["register", "registered_filters", "load_manifest", "filter_spec",
           "coerce_parameters", "load_native_plugin", "NATIVE_MISSING", "native_missing"]

# What the native plugin cannot do without an engine feature, per filter, and
# how to tell that this package's engine (which the plugin is built from:
# lexfilter install-meshlab-plugin) has it. While a filter misses something
# its MeshSet method stays the Python implementation, which does all of it
# (filter_list, apply_filter and scripts are native regardless).
# backend='qhull' is not listed: it is the Python package's SciPy fallback,
# which the native plugin refuses by design (it triangulates with CGAL).
NATIVE_MISSING = {
    "generate_surface_reconstruction_lexicographic_closed": [
        ("seedsource='automatic' (the labelling with its fallbacks)", "seeds"),
        ("seedsource='persistence'", "seeds"),
        ("seedsource='normals'", "seeds"),
        ("selectionside='outside' (automatic seeds)", "seeds"),
        ("makemanifold", "cleanups"), ("insertskippedpoints", "cleanups")],
    "generate_surface_reconstruction_lexicographic_open": [
        ("the whole filter (the engine has no reconstruct_open)", "open")],
}


def _engine_features():
    from .. import _engine

    doc = getattr(_engine.reconstruct_closed, "__doc__", "") or ""
    return {"seeds": hasattr(_engine, "ClosedComplex"),
            "cleanups": "make_manifold" in doc,
            "open": hasattr(_engine, "reconstruct_open")}


def native_missing(name):
    """What the native build of filter `name` cannot do: the NATIVE_MISSING entries
    whose engine feature this package's engine lacks (None: no engine has it yet)."""
    features = _engine_features()
    return [what for what, feature in NATIVE_MISSING.get(name, [])
            if feature is None or not features[feature]]


_native = {}  # path of the loaded native plugin, once loaded


def load_native_plugin():
    """Load the installed native plugin into PyMeshLab once; return its path, or None.

    None when it is not installed (``lexfilter install-meshlab-plugin``) or
    PyMeshLab refuses it (then a :class:`~lexfilter.LexfilterWarning` says to
    rebuild it, e.g. after a PyMeshLab upgrade).
    """
    if "path" in _native:
        return _native["path"]
    path = installed_plugin()
    if path is not None:
        import pymeshlab

        try:
            pymeshlab.load_plugin(str(path))
        except pymeshlab.PyMeshLabException as exc:
            warnings.warn(f"the native MeshLab plugin {path} does not load into this PyMeshLab "
                          f"({exc}); rebuild it: lexfilter install-meshlab-plugin --host 2025.07",
                          LexfilterWarning, stacklevel=2)
            path = None
    _native["path"] = path
    return path

# the filters' bodies import NumPy and the readers: only when a method is made
__getattr__, __dir__ = lazy_attributes(globals(), {"make_method": "._filters"})


def register(meshset_class=None):
    """Bind our filters on ``pymeshlab.MeshSet`` (or `meshset_class`); return their names."""
    from ._filters import _docstring, make_method

    native = False
    if meshset_class is None:
        import pymeshlab
        meshset_class = pymeshlab.MeshSet
        native = load_native_plugin() is not None
    names = []
    for spec in load_manifest()["filters"]:
        name = spec["python_name"]
        current = getattr(meshset_class, name, None)
        if native and not native_missing(name):
            if current is None or getattr(current, "_lexfilter", False):
                method = pymeshlab.bind_function(name)  # PyMeshLab's own (apply_filter)
                method.__qualname__ = f"MeshSet.{name}"
                method.__doc__ = _docstring(spec)  # PyMeshLab's carry none
                setattr(meshset_class, name, method)
        elif (current is None or getattr(current, "_lexfilter", False)
              or (not native and name not in vars(meshset_class))):  # a subclass of ours
            setattr(meshset_class, name, make_method(name))
        names.append(name)
    return names


def registered_filters():
    """Python names of our filters, in manifest order."""
    return [spec["python_name"] for spec in load_manifest()["filters"]]
