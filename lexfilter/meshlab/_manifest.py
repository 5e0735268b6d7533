"""The plugin manifest: the single description of our filters and their parameters.

``plugin_manifest.json`` at the repository root (copied into the package at
build time) is read here; registration, the filter-script runner and the
CLI all take filter names, parameter names, types and defaults from it.
"""

import functools
import json
import os

from .._errors import FilterScriptError

__all__ = ["load_manifest", "filter_spec", "coerce_parameters", "manifest_path"]


def manifest_path():
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    for cand in (os.path.join(here, "plugin_manifest.json"),            # installed copy
                 os.path.join(os.path.dirname(here), "plugin_manifest.json")):  # source tree
        if os.path.exists(cand):
            return cand
    raise FileNotFoundError("plugin_manifest.json not found next to the lexfilter package")


@functools.lru_cache(maxsize=1)
def load_manifest():
    with open(manifest_path(), encoding="utf-8") as fh:
        return json.load(fh)


def filter_spec(name):
    """Manifest entry of a filter, by python name or display name."""
    for spec in load_manifest()["filters"]:
        if name in (spec["python_name"], spec["display_name"]):
            return spec
    raise FilterScriptError(f"unknown lexfilter filter {name!r}")


def _coerce(spec, p, value):
    where = f"filter {spec['display_name']!r}, parameter {p['name']!r}"
    kind = p["type"]
    if kind == "enum":
        values = p["values"]
        if isinstance(value, bool):
            pass
        elif isinstance(value, int) and 0 <= value < len(values):
            return values[value]
        elif isinstance(value, str) and value.strip().lower() in values:
            return value.strip().lower()
        raise FilterScriptError(f"{where}: {value!r} is not one of {values} (or 0..{len(values) - 1})")
    if kind == "bool":
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.strip().lower() in ("true", "false"):
            return value.strip().lower() == "true"
        raise FilterScriptError(f"{where}: expected a bool, got {value!r}")
    if kind in ("float", "int", "mesh"):
        try:
            out = float(value) if kind == "float" else int(value)
        except (TypeError, ValueError):
            raise FilterScriptError(f"{where}: expected a number, got {value!r}") from None
        if kind == "int" and not isinstance(value, (int, str)):
            raise FilterScriptError(f"{where}: expected an integer, got {value!r}")
        if kind == "float" and out != out:
            raise FilterScriptError(f"{where}: NaN is not allowed")
        return out
    if kind == "string":
        if not isinstance(value, (str, os.PathLike)):
            raise FilterScriptError(f"{where}: expected a string, got {value!r}")
        return os.fspath(value)
    if kind == "absperc":
        # ("percentage", x) or ("absolute", x); PyMeshLab's PercentageValue/PureValue
        tname = type(value).__name__
        if tname == "PercentageValue":
            return ("percentage", float(value.value()))
        if tname in ("PureValue", "AbsoluteValue"):
            return ("absolute", float(value.value()))
        if isinstance(value, tuple) and len(value) == 2 and value[0] in ("percentage", "absolute"):
            return (value[0], float(value[1]))
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return ("absolute", float(value))
        raise FilterScriptError(
            f"{where}: expected a number or pymeshlab.PercentageValue/PureValue, got {value!r}")
    raise FilterScriptError(f"{where}: unknown parameter type {kind!r} in the manifest")


def coerce_parameters(spec, kwargs):
    """Defaults merged with `kwargs`, each converted to its manifest type.

    Raises FilterScriptError naming the filter and the parameter for an
    unknown name or a bad value.
    """
    params = {p["name"]: p for p in spec["parameters"]}
    unknown = sorted(set(kwargs) - set(params))
    if unknown:
        raise FilterScriptError(
            f"filter {spec['display_name']!r} has no parameter {unknown[0]!r}; "
            f"its parameters are {sorted(params)}")
    out = {}
    for name, p in params.items():
        value = kwargs.get(name, p["default"])
        out[name] = _coerce(spec, p, value) if p["type"] != "absperc" or name in kwargs \
            else ("absolute", float(p["default"]))
    return out
