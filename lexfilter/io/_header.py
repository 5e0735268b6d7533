"""Element counts a mesh file declares, read from its header before PyMeshLab allocates them.

PyMeshLab trusts a header: a 48 KB PLY declaring 30 million vertices makes
it allocate gigabytes before it finds the file short, a negative count
crashes it (``vector::_M_default_append``), and a PLY declaring fewer
vertices than its body holds is read as its first vertices, silently
(issue 21). :func:`declared_counts` reads the header only (PLY up to
``end_header``, the count line of OFF, the triangle count of binary STL) and
checks the counts against the size of the file:

- PLY, binary: the body must hold the bytes the declared records need; when
  no element has a list property (point clouds) the size is exact, so a body
  holding a whole record more than declared is refused too. With list
  properties (faces) only the lower bound is checked.
- PLY, ASCII: one line per element instance, so the body must have exactly
  as many non-empty lines as the counts add up to.
- OFF: non-negative counts, and at least as many body lines as vertices
  plus faces.
- binary STL: exactly ``84 + 50 n`` bytes.

The body is never parsed: PyMeshLab reads it afterwards.
"""

import os
import re

from .._errors import FileFormatError

__all__ = ["declared_counts"]

_MAX_HEADER_BYTES = 1 << 20
_PLY_SIZES = {"char": 1, "int8": 1, "uchar": 1, "uint8": 1, "short": 2, "int16": 2,
              "ushort": 2, "uint16": 2, "int": 4, "int32": 4, "uint": 4, "uint32": 4,
              "float": 4, "float32": 4, "double": 8, "float64": 8}


def _count(text, path, what):
    if not re.fullmatch(r"[+-]?\d+", text):
        raise FileFormatError(f"{path!r}: the header's {what} count {text!r} is not an integer")
    n = int(text)
    if n < 0:
        raise FileFormatError(f"{path!r}: the header declares {n} {what}s (a negative count)")
    return n


def _ply_header(fh, path):
    """(format, [(element, count, fixed bytes per record, has a list)], header bytes)."""
    fmt, elements, size = None, [], 0
    for raw in iter(lambda: fh.readline(_MAX_HEADER_BYTES), b""):
        size += len(raw)
        if size > _MAX_HEADER_BYTES:
            raise FileFormatError(f"{path!r}: PLY header longer than {_MAX_HEADER_BYTES} bytes "
                                  f"(no end_header)")
        words = raw.decode("latin-1").split()
        if not words or words[0] in ("comment", "obj_info", "ply"):
            continue
        if words[0] == "end_header":
            return fmt, elements, size
        if words[0] == "format" and len(words) >= 2:
            fmt = words[1]
        elif words[0] == "element" and len(words) == 3:
            elements.append([words[1], _count(words[2], path, f"{words[1]!r} element"), 0, False])
        elif words[0] == "property" and elements:
            el = elements[-1]
            if len(words) >= 5 and words[1] == "list":
                el[2] += _PLY_SIZES.get(words[2], 0)  # the length prefix; items vary
                el[3] = True
            elif len(words) >= 3:
                if words[1] not in _PLY_SIZES:
                    return None  # a type we do not know: leave it to PyMeshLab
                el[2] += _PLY_SIZES[words[1]]
    raise FileFormatError(f"{path!r}: PLY header without end_header")


def _body_lines(fh):
    return sum(1 for line in fh if line.strip())


def _ply_counts(path):
    size = os.path.getsize(path)
    with open(path, "rb") as fh:
        head = _ply_header(fh, path)
        if head is None:
            return None
        fmt, elements, header_bytes = head
        counts = {name: n for name, n, _, _ in elements}
        listed = ", ".join(f"{n:,} " + {"vertex": "vertices", "face": "faces"}.get(
            name, f"{name!r} elements") for name, n, _, _ in elements) or "no element"
        if fmt == "ascii":
            lines, want = _body_lines(fh), sum(n for _, n, _, _ in elements)
            if lines != want:
                why = ("more than declared; PyMeshLab would silently read only the first "
                       "ones; fix the header's element counts" if lines > want else
                       "fewer than declared: the file is truncated or its counts are wrong")
                raise FileFormatError(
                    f"{path!r}: the PLY header declares {listed} ({want:,} lines) but the body "
                    f"has {lines:,} lines, {why}")
            return counts
    if fmt not in ("binary_little_endian", "binary_big_endian"):
        return counts
    body = size - header_bytes
    need = sum(n * rec for _, n, rec, _ in elements)
    if body < need:
        raise FileFormatError(
            f"{path!r}: the PLY header declares {listed}, which need at least {need:,} bytes, "
            f"but the body has {body:,}: the file is truncated or its counts are wrong")
    first_record = elements[0][2] if elements else 0
    if not any(lst for *_, lst in elements) and first_record and body - need >= first_record:
        raise FileFormatError(
            f"{path!r}: the PLY header declares {listed} ({need:,} bytes) but the body has "
            f"{body:,} bytes, {(body - need) // first_record:,} more {elements[0][0]!r} "
            f"records than declared; PyMeshLab would silently read only the first ones; fix the "
            f"header's element counts")
    return counts


def _off_counts(path):
    with open(path, "rb") as fh:
        words, lines_seen = [], 0
        for raw in fh:
            lines_seen += 1
            text = raw.split(b"#", 1)[0].decode("latin-1").split()
            if not text:
                continue
            words += text
            if not re.fullmatch(r"(ST)?C?N?OFF", words[0]):
                return None  # 4OFF, nOFF, or not an OFF header: left to PyMeshLab
            if len(words) >= 4:
                break
            if lines_seen > 64:
                return None
        if len(words) < 4 or "BINARY" in words[:2]:
            return None
        nv, nf = (_count(w, path, what) for w, what in zip(words[1:3], ("vertex", "face")))
        lines = _body_lines(fh)
    if lines < nv + nf:
        raise FileFormatError(
            f"{path!r}: the OFF header declares {nv:,} vertices and {nf:,} faces but the body "
            f"has only {lines:,} lines: the file is truncated or its counts are wrong")
    return {"vertex": nv, "face": nf}


def _stl_counts(path):
    size = os.path.getsize(path)
    with open(path, "rb") as fh:
        head = fh.read(84)
    if len(head) < 84:
        return None
    n = int.from_bytes(head[80:84], "little")
    if size == 84 + 50 * n:
        return {"vertex": 3 * n, "face": n}
    if head.lstrip().startswith(b"solid"):
        return None  # ASCII STL
    raise FileFormatError(
        f"{path!r}: the binary STL header declares {n:,} triangles ({84 + 50 * n:,} bytes) but "
        f"the file has {size:,} bytes: it is truncated or its count is wrong")


def declared_counts(path):
    """``{"vertex": n, "face": m, ...}`` a mesh file declares, or None when not known.

    Raises
    ------
    FileFormatError
        A negative or non-integer count, or counts that do not match the
        size of the file (see the module docstring).
    """
    path = os.fspath(path)
    ext = os.path.splitext(path)[1].lower()
    with open(path, "rb") as fh:
        magic = fh.read(4)
    if ext == ".ply" and magic[:3] == b"ply":
        return _ply_counts(path)
    if ext == ".off":
        return _off_counts(path)
    if ext == ".stl":
        return _stl_counts(path)
    return None
