"""MeshLab filter scripts (``.mlx``): read, validate, run and write them.

A filter script is the XML MeshLab's GUI saves (Filters → Show current
filter script → Save) and ``meshlabserver -s`` runs::

    <!DOCTYPE FilterScript>
    <FilterScript>
     <filter name="Compute normals for point sets">
      <Param type="RichInt" name="K" value="10" description="..." tooltip="..."/>
      <Param type="RichPoint3f" name="viewPos" x="0" y="0" z="0" .../>
     </filter>
     <filter name="Lexicographic closed reconstruction">
      <Param type="RichEnum" name="seedsource" value="3" .../>
     </filter>
    </FilterScript>

Filters are matched by their display name (the ``name`` attribute). Ours
(``plugin_manifest.json``) run through :mod:`lexfilter.meshlab._filters`;
every consecutive run of native filters is handed to PyMeshLab as a small
temporary script (``MeshSet.load_filter_script`` + ``apply_filter_script``),
which converts MeshLab's parameters itself, 2020.09 names included.

Everything is validated before anything runs: PyMeshLab's own loader accepts
unknown filter names and silently drops unreadable values, so each native
filter name is resolved against PyMeshLab's filter list (and its table of
pre-2022.2 names), each parameter name against that filter's parameters,
and each value against its ``Rich*`` type. Errors are
:class:`~lexfilter.FilterScriptError` messages of the form
``script.mlx:12: filter 'X', parameter 'y': problem``.

Parameter values as read (:attr:`ScriptParam.value`): ``RichInt``/
``RichMesh`` (layer index) → int; ``RichFloat``/``RichDynamicFloat`` →
float; ``RichAbsPerc`` → float, an *absolute* length as MeshLab stores it;
``RichBool`` → bool; ``RichEnum`` → int index; ``RichString`` and the file
types → str; ``RichPoint3f``/``RichPosition``/``RichDirection`` → (x, y, z);
``RichColor`` → (r, g, b, a); ``RichMatrix44f`` → 16 floats. Other types
are kept as their raw ``value`` string and left to PyMeshLab.

Nothing in a script is ever executed except MeshLab filters; relative
``ppfile`` paths of our filters are resolved against the script's folder.
"""

import contextlib
import ctypes
import dataclasses
import functools
import math
import os
import re
import sys
import tempfile
import xml.parsers.expat
import xml.sax.saxutils as su

from .._errors import FilterScriptError, FileFormatError
from ._xml import parse_xml, read_bounded

__all__ = ["ScriptParam", "FilterStep", "FilterScript", "read_filter_script",
           "validate_filter_script", "apply_filter_script", "write_filter_script",
           "captured_native_stdout"]

_FILE_TYPES = ("RichString", "RichOpenFile", "RichSaveFile", "RichFileOpen", "RichFileSave")
_POINT_TYPES = ("RichPoint3f", "RichPosition", "RichDirection")


# ----------------------------------------------------------------------------- data

@dataclasses.dataclass(frozen=True)
class ScriptParam:
    """One ``<Param>`` of a filter script.

    Attributes
    ----------
    name : str
        As written (MeshLab's spelling, e.g. ``"K"``, ``"viewPos"``).
    type : str
        ``"RichInt"``, ``"RichEnum"``, ...
    value : object
        Converted value, see the module docstring.
    attrs : dict
        Every XML attribute as read (kept to write native filters back verbatim).
    line : int
        1-based line of the element in the file (0 when built in memory).
    """

    name: str
    type: str
    value: object
    attrs: dict
    line: int = 0


@dataclasses.dataclass(frozen=True)
class FilterStep:
    """One ``<filter>`` of a script.

    Attributes
    ----------
    name : str
        Display name as written in the script.
    params : tuple of ScriptParam
    line : int
    python_name : str or None
        Our filter's python name when this is a lexfilter filter, else None.
    """

    name: str
    params: tuple
    line: int = 0
    python_name: "str | None" = None

    @property
    def is_lexfilter(self):
        return self.python_name is not None

    def values(self):
        """``{param name: value}`` as read."""
        return {p.name: p.value for p in self.params}


@dataclasses.dataclass(frozen=True)
class FilterScript:
    """A parsed filter script: its steps and where it came from."""

    steps: tuple
    path: str = "<string>"


# ----------------------------------------------------------------------------- native stdout

@contextlib.contextmanager
def captured_native_stdout():
    """Capture what native code (PyMeshLab's C++/Qt) prints on file descriptors 1 and 2.

    PyMeshLab prints while loading scripts and meshes (``qDebug`` on
    stderr, listings on stdout); a command line and a batch must not. Yields
    a list that holds the captured text on exit. Only wrap native calls:
    Python warnings raised inside are captured too.
    """
    box = []
    for stream in (sys.stdout, sys.stderr, sys.__stdout__, sys.__stderr__):
        with contextlib.suppress(Exception):
            stream.flush()
    try:
        libc = ctypes.CDLL(None)
    except OSError:
        libc = None
    saved = [(fd, os.dup(fd)) for fd in (1, 2)]
    with tempfile.TemporaryFile() as tmp:
        for fd, _ in saved:
            os.dup2(tmp.fileno(), fd)
        try:
            yield box
        finally:
            if libc is not None:
                with contextlib.suppress(Exception):
                    libc.fflush(None)
            for fd, copy in saved:
                os.dup2(copy, fd)
                os.close(copy)
            tmp.seek(0)
            box.append(tmp.read().decode("utf-8", errors="replace"))


# ----------------------------------------------------------------------------- reading

def _lines_of_elements(data):
    """Start line of every element, in document order (ElementTree has none)."""
    lines = []
    p = xml.parsers.expat.ParserCreate()
    p.StartElementHandler = lambda name, attrs: lines.append(p.CurrentLineNumber)
    p.Parse(data, True)
    return lines


def _where(path, line, filt, param=None):
    loc = f"{os.fspath(path)}:{line}: filter {filt!r}"
    return loc if param is None else f"{loc}, parameter {param!r}"


def _float(text, where, what="a number"):
    try:
        x = float(text)
    except (TypeError, ValueError):
        raise FilterScriptError(f"{where}: expected {what}, got {text!r}") from None
    if math.isnan(x):
        raise FilterScriptError(f"{where}: NaN is not allowed")
    if math.isinf(x):  # else every file would fail at run time, after the up-front check
        raise FilterScriptError(f"{where}: expected a finite number, got {text!r}")
    return x


def _int(text, where):
    try:
        return int(str(text).strip())
    except (TypeError, ValueError):
        raise FilterScriptError(f"{where}: expected an integer, got {text!r}") from None


def convert_param(ptype, attrs, where):
    """The value of a ``<Param>`` from its ``Rich*`` type and attributes."""
    def need(key):
        if key not in attrs:
            raise FilterScriptError(f"{where}: {ptype} needs a {key!r} attribute")
        return attrs[key]

    if ptype in ("RichInt", "RichMesh"):
        return _int(need("value"), where)
    if ptype in ("RichFloat", "RichDynamicFloat", "RichAbsPerc"):
        return _float(need("value"), where)
    if ptype == "RichBool":
        v = need("value").strip().lower()
        if v not in ("true", "false"):
            raise FilterScriptError(f"{where}: expected true or false, got {attrs['value']!r}")
        return v == "true"
    if ptype == "RichEnum":
        v = _int(need("value"), where)
        card = attrs.get("enum_cardinality")
        if v < 0 or (card is not None and card.strip().isdigit() and v >= int(card)):
            raise FilterScriptError(f"{where}: enum index {v} out of range "
                                    f"(0..{int(card) - 1 if card else '?'})")
        return v
    if ptype in _FILE_TYPES:
        return need("value")
    if ptype in _POINT_TYPES:
        return tuple(_float(need(k), where) for k in "xyz")
    if ptype == "RichColor":
        out = tuple(_int(need(k), where) for k in "rgba")
        if any(not 0 <= c <= 255 for c in out):
            raise FilterScriptError(f"{where}: colour components must be 0..255, got {out}")
        return out
    if ptype == "RichMatrix44f":
        return tuple(_float(need(f"val{i}"), where) for i in range(16))
    return attrs.get("value")


def read_filter_script(path=None, *, text=None):
    """Parse a ``.mlx`` file (or `text`) into a :class:`FilterScript`.

    Values are converted per their ``Rich*`` type; our filters are
    recognised by display name (or python name). Nothing is run.

    Raises
    ------
    FileFormatError
        Not readable, not well-formed, entities, over the size limit, or the
        root element is not ``<FilterScript>``.
    FilterScriptError
        A ``<filter>`` without a name, a ``<Param>`` without name/type, or a
        value that does not parse as its type; the message names the line.
    """
    from ..meshlab._manifest import load_manifest

    shown = os.fspath(path) if path is not None else "<string>"
    if text is None:  # read once (bounded, regular files only), parsed from memory
        text = read_bounded(path, what="filter script")
    root = parse_xml(path, what="filter script", root_tag="FilterScript", text=text)
    data = text.encode() if isinstance(text, str) else bytes(text)
    line_of = {id(e): n for e, n in zip(root.iter(), _lines_of_elements(data))}
    ours = {}
    for spec in load_manifest()["filters"]:
        ours[spec["display_name"]] = ours[spec["python_name"]] = spec["python_name"]
    steps = []
    for elem in root:
        line = line_of[id(elem)]
        if elem.tag != "filter":
            raise FilterScriptError(f"{shown}:{line}: unexpected <{elem.tag}> in <FilterScript>; "
                                    f"only <filter> elements are allowed")
        name = elem.get("name")
        if not name:
            raise FilterScriptError(f"{shown}:{line}: <filter> without a name attribute")
        python_name = ours.get(name)
        params = []
        for sub in elem:
            pline = line_of[id(sub)]
            if sub.tag != "Param":
                raise FilterScriptError(f"{_where(shown, pline, name)}: unexpected <{sub.tag}>")
            pname, ptype = sub.get("name"), sub.get("type")
            if not pname or not ptype:
                raise FilterScriptError(f"{_where(shown, pline, name)}: <Param> needs name and "
                                        f"type attributes")
            attrs = dict(sub.attrib)
            where = _where(shown, pline, name, pname)
            value = attrs.get("value") if python_name else convert_param(ptype, attrs, where)
            params.append(ScriptParam(pname, ptype, value, attrs, pline))
        steps.append(FilterStep(name, tuple(params), line, python_name))
    return FilterScript(tuple(steps), shown)


# ----------------------------------------------------------------------------- our filters

def _our_kwargs(step, shown):
    """Raw script values of one of our filters as keyword arguments for coerce_parameters."""
    from ..meshlab._manifest import filter_spec

    spec = filter_spec(step.python_name)
    types = {p["name"]: p for p in spec["parameters"]}
    kwargs = {}
    for prm in step.params:
        where = _where(shown, prm.line, spec["display_name"], prm.name)
        p = types.get(prm.name)
        if p is None:
            raise FilterScriptError(f"{where}: no such parameter; its parameters are "
                                    f"{sorted(types)}")
        if prm.name in kwargs:
            raise FilterScriptError(f"{where}: given twice")
        raw = prm.value
        if raw is None:
            raise FilterScriptError(f"{where}: missing value attribute")
        kind = p["type"]
        if isinstance(raw, str):
            s = raw.strip()
            if kind == "enum" and re.fullmatch(r"[+-]?\d+", s):
                raw = int(s)
            elif kind == "absperc":   # MeshLab's XML holds the absolute value
                raw = ("absolute", _float(s, where))
            elif kind == "float":
                raw = _float(s, where)
        kwargs[prm.name] = raw
    return spec, kwargs


def _coerce_step(step, shown):
    from ..meshlab._manifest import coerce_parameters

    spec, kwargs = _our_kwargs(step, shown)
    lines = {p.name: p.line for p in step.params}
    try:
        return coerce_parameters(spec, kwargs)
    except FilterScriptError as exc:
        msg = str(exc)
        m = re.search(r"parameter '([^']+)'", msg)
        line = lines.get(m.group(1), step.line) if m else step.line
        raise FilterScriptError(f"{shown}:{line}: {msg}") from None


# ----------------------------------------------------------------------------- native filters

def _snake(display_name):
    """PyMeshLab's name for a display name read from a script."""
    return re.sub(r"[^0-9a-z]+", "_", display_name.lower()).strip("_")


@functools.lru_cache(maxsize=1)
def _pymeshlab_names():
    """(current filter names, {pre-2022.2 name: current name}) of the installed PyMeshLab."""
    import pymeshlab

    current = set(pymeshlab.filter_list())
    renamed = {}
    keys = os.path.join(os.path.dirname(pymeshlab.__file__), "keys.txt")
    if os.path.exists(keys):
        with open(keys, encoding="utf-8") as fh:
            for row in fh:
                parts = row.split()
                if len(parts) == 2:
                    renamed[parts[0]] = parts[1]
    return current, renamed


def resolve_native_name(display_name):
    """Current PyMeshLab python name of a native filter named in a script, or None."""
    current, renamed = _pymeshlab_names()
    snake = _snake(display_name)
    for cand in (snake, renamed.get(snake), display_name):
        if cand in current:
            return cand
    return None


@functools.lru_cache(maxsize=None)
def native_parameter_names(python_name):
    """Lower-case parameter names PyMeshLab knows for a native filter."""
    import pymeshlab

    with captured_native_stdout() as out:
        pymeshlab.print_filter_parameter_list(python_name)
    return frozenset(m.group(1) for m in re.finditer(r"^\t(\w+) :", out[0], re.M))


def _step_xml(step, indent=" "):
    parts = [f"{indent}<filter name={su.quoteattr(step.name)}"]
    if not step.params:
        return parts[0] + "/>"
    out = [parts[0] + ">"]
    for p in step.params:
        attrs = dict(p.attrs)
        attrs.setdefault("type", p.type)
        attrs.setdefault("name", p.name)
        body = " ".join(f"{k}={su.quoteattr(str(v))}" for k, v in attrs.items())
        out.append(f"{indent} <Param {body}/>")
    out.append(f"{indent}</filter>")
    return "\n".join(out)


def _script_xml(steps):
    return "\n".join(["<!DOCTYPE FilterScript>", "<FilterScript>"]
                     + [_step_xml(s) for s in steps] + ["</FilterScript>", ""])


@contextlib.contextmanager
def _temp_script(steps):
    fd, tmp = tempfile.mkstemp(suffix=".mlx", prefix="lexfilter-")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(_script_xml(steps))
        yield tmp
    finally:
        with contextlib.suppress(OSError):
            os.remove(tmp)


def _check_native_chunk(chunk, shown):
    """Names, parameter names and values of native steps, as PyMeshLab will read them."""
    import pymeshlab

    for step in chunk:
        python_name = resolve_native_name(step.name)
        if python_name is None:
            raise FilterScriptError(
                f"{shown}:{step.line}: unknown filter {step.name!r}: neither a lexfilter filter "
                f"nor a filter of the installed PyMeshLab (check the spelling, or the plugin "
                f"that provides it)")
        known = native_parameter_names(python_name)
        for prm in step.params:
            if prm.name.lower() not in known:
                raise FilterScriptError(
                    f"{_where(shown, prm.line, step.name, prm.name)}: no such parameter in "
                    f"PyMeshLab's {python_name!r} (its parameters: {sorted(known)})")
    # PyMeshLab's own reading of the chunk: it drops values it cannot convert
    ms = pymeshlab.MeshSet()
    with _temp_script(chunk) as tmp, captured_native_stdout() as out:
        try:
            ms.load_filter_script(tmp)
            ms.print_filter_script()
        except Exception as exc:  # PyMeshLabException
            first = chunk[0]
            raise FilterScriptError(f"{shown}:{first.line}: PyMeshLab cannot read the filters "
                                    f"from {first.name!r} on: {exc}") from None
    listing = out[0].split("Filter Script Size", 1)[-1]
    blocks = re.split(r"^\d+: ", listing, flags=re.M)[1:]
    for step, block in zip(chunk, blocks):
        got = set(re.findall(r"^\t(\w+) :", block, re.M))
        for prm in step.params:
            if prm.name.lower() not in got:
                raise FilterScriptError(
                    f"{_where(shown, prm.line, step.name, prm.name)}: PyMeshLab cannot read the "
                    f"value {prm.attrs.get('value')!r} as {prm.type}")


def _chunks(steps):
    """Consecutive runs: ('ours', step) or ('native', [steps])."""
    out = []
    for s in steps:
        if s.is_lexfilter:
            out.append(("ours", s))
        elif out and out[-1][0] == "native":
            out[-1][1].append(s)
        else:
            out.append(("native", [s]))
    return out


def validate_filter_script(script, *, native=True):
    """Check every filter, parameter name and value of `script`; run nothing.

    Parameters
    ----------
    script : FilterScript or path
    native : bool
        Also check the native filters against the installed PyMeshLab.

    Returns
    -------
    list of (kind, payload)
        ``("ours", (step, params))`` with the coerced parameters, or
        ``("native", [steps])`` — the execution plan.

    Raises
    ------
    FilterScriptError
        Names the file, line, filter and parameter.
    """
    if not isinstance(script, FilterScript):
        script = read_filter_script(script)
    if not script.steps:
        raise FilterScriptError(f"{script.path}: the script has no filter")
    plan = []
    for kind, payload in _chunks(script.steps):
        if kind == "ours":
            plan.append(("ours", (payload, _coerce_step(payload, script.path))))
        else:
            if native:
                _check_native_chunk(payload, script.path)
            plan.append(("native", payload))
    return plan


# ----------------------------------------------------------------------------- running

def apply_filter_script(ms, script, *, loaded_from=None, progress=None):
    """Run a filter script mixing native MeshLab filters and ours on `ms`.

    Parameters
    ----------
    ms : pymeshlab.MeshSet
        Its current mesh is the input of the first filter, as in MeshLab.
    script : path or FilterScript
    loaded_from : path, optional
        File the current mesh was loaded from; an empty ``ppfile`` of our
        filters then defaults to ``<scan>_picked_points.pp`` next to it.
    progress : callable, optional
        Called with the display name of each filter before it runs.

    Returns
    -------
    list of dict
        One entry per filter: ``{"filter", "line", "lexfilter", "result"}``
        (``result`` is our measures dict, or None for native filters).

    Raises
    ------
    FilterScriptError
        Validation failed (before anything ran), or a native filter failed
        while running (the message names it and its line).

    Notes
    -----
    Alters `ms`: layers are added or changed by the filters, and its
    PyMeshLab filter-script history is replaced by the native chunks run.
    """
    from ..meshlab._filters import FILTERS

    if not isinstance(script, FilterScript):
        script = read_filter_script(script)
    plan = validate_filter_script(script)
    base = os.path.dirname(os.path.abspath(script.path)) if script.path != "<string>" else None
    results = []
    for kind, payload in plan:
        if kind == "ours":
            step, params = payload
            if progress:
                progress(step.name)
            if params.get("ppfile") and base and not os.path.isabs(params["ppfile"]):
                params = dict(params, ppfile=os.path.join(base, params["ppfile"]))
            res = FILTERS[step.python_name](ms, params, loaded_from=loaded_from)
            results.append(dict(filter=step.name, line=step.line, lexfilter=True, result=res))
            continue
        if progress:
            for s in payload:
                progress(s.name)
        with _temp_script(payload) as tmp:
            try:
                with captured_native_stdout():
                    ms.load_filter_script(tmp)
                    ms.apply_filter_script()
            except Exception as exc:  # PyMeshLabException while running
                names = ", ".join(f"{s.name!r} (line {s.line})" for s in payload)
                raise FilterScriptError(f"{script.path}: native filter(s) {names} failed: "
                                        f"{str(exc).strip()}") from None
        results += [dict(filter=s.name, line=s.line, lexfilter=False, result=None)
                    for s in payload]
    return results


# ----------------------------------------------------------------------------- writing

_OURS_XML_VALUE = {
    "enum": lambda p, v: str(p["values"].index(v)),
    "bool": lambda p, v: "true" if v else "false",
    "float": lambda p, v: repr(float(v)),
    "int": lambda p, v: str(int(v)),
    "mesh": lambda p, v: str(int(v)),
    "string": lambda p, v: str(v),
}


def _our_params_xml(spec, params):
    out = []
    for p in spec["parameters"]:
        v = params[p["name"]]
        if p["type"] == "absperc":
            kind, x = v
            if kind != "absolute" and x != 0:
                raise FilterScriptError(
                    f"filter {spec['display_name']!r}, parameter {p['name']!r}: a MeshLab script "
                    f"stores absolute lengths; give an absolute value, not a percentage")
            text = repr(float(x))
        else:
            text = _OURS_XML_VALUE[p["type"]](p, v)
        attrs = {"type": p["mlx_type"], "name": p["name"], "value": text,
                 "description": p["name"], "tooltip": p["description"]}
        if p["type"] == "enum":
            attrs["enum_cardinality"] = str(len(p["values"]))
            attrs.update({f"enum_val{i}": x for i, x in enumerate(p["values"])})
        out.append(ScriptParam(p["name"], p["mlx_type"], text, attrs))
    return tuple(out)


def _inside(path, base):
    path, base = os.path.realpath(path), os.path.realpath(base)
    return os.path.commonpath([path, base]) == base


def write_filter_script(path, steps, *, allow_outside=False, base_dir=None):
    """Write a MeshLab filter script holding our filters and native ones.

    Parameters
    ----------
    path : path
        Where to write the ``.mlx``; must lie inside `base_dir` unless
        `allow_outside`.
    steps : iterable
        Each a :class:`FilterStep` (typically read from a script saved by
        MeshLab; written back verbatim), or ``(name, params)`` with `name`
        the display or python name of one of our filters and `params` a dict
        of its parameters (missing ones get their defaults; enums by name or
        index; lengths absolute).
    allow_outside : bool
        Allow `path`, and file parameters (``ppfile``, ``RichOpenFile``,
        ``RichSaveFile``) that resolve outside `base_dir`.
    base_dir : path, optional
        The working folder; default the current directory.

    Raises
    ------
    FilterScriptError
        Unknown filter or parameter, bad value, or a path outside `base_dir`.

    Notes
    -----
    Native filters given as ``(python_name, kwargs)`` are not supported:
    PyMeshLab can only save filters it has applied (``save_filter_script``);
    save such a script with PyMeshLab or MeshLab and pass its steps here.
    """
    from ..meshlab._manifest import coerce_parameters, filter_spec

    base = os.path.abspath(base_dir if base_dir is not None else os.getcwd())
    out_path = os.path.abspath(os.fspath(path))
    if not allow_outside and not _inside(out_path, base):
        raise FilterScriptError(f"refusing to write the filter script {out_path!r} outside the "
                                f"working folder {base!r} (pass allow_outside=True)")
    script_dir = os.path.dirname(out_path)
    built = []
    for item in steps:
        if isinstance(item, FilterStep):
            step = item
            if step.python_name is not None:
                spec, kwargs = _our_kwargs(step, "<steps>")
                step = FilterStep(spec["display_name"],
                                  _our_params_xml(spec, coerce_parameters(spec, kwargs)),
                                  0, spec["python_name"])
        else:
            name, params = item
            try:
                spec = filter_spec(name)
            except FilterScriptError:
                raise FilterScriptError(
                    f"{name!r} is not a lexfilter filter; native filters are written from "
                    f"FilterStep objects read from a script saved by MeshLab/PyMeshLab") from None
            step = FilterStep(spec["display_name"],
                              _our_params_xml(spec, coerce_parameters(spec, dict(params or {}))),
                              0, spec["python_name"])
        for prm in step.params:
            is_file = prm.name == "ppfile" if step.python_name else prm.type in _FILE_TYPES[1:]
            value = prm.attrs.get("value", "")
            if is_file and value and not allow_outside:
                target = os.path.join(script_dir, value)
                if os.path.isabs(value) or not _inside(target, base):
                    raise FilterScriptError(
                        f"filter {step.name!r}, parameter {prm.name!r}: path {value!r} points "
                        f"outside the working folder {base!r}; use a relative path inside it "
                        f"(or allow_outside=True)")
        built.append(step)
    if not built:
        raise FilterScriptError("a filter script needs at least one filter")
    text = _script_xml(built)
    tmp = f"{out_path}.tmp{os.getpid()}"
    try:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, out_path)
    except OSError as exc:
        with contextlib.suppress(OSError):
            os.remove(tmp)
        raise FileFormatError(f"cannot write filter script {out_path!r}: {exc.strerror}") from None
    return out_path
