"""MeshLab PickPoints ``.pp`` files: read and write picked points.

Format (what MeshLab's PickPoints tool saves)::

    <!DOCTYPE PickedPoints>
    <PickedPoints>
     <DocumentData> ... </DocumentData>
     <point x="0.1" y="0.2" z="0.3" name="in1" active="1"/>
    </PickedPoints>

Only coordinates, names and the ``active`` flag are used; ``active="0"``
means the user switched the point off, so it is ignored. Seed side
convention of lexfilter: a point whose name starts with ``out``
(case-insensitive) is an outside seed, every other point an inside seed.
"""

import dataclasses
import datetime
import os
import xml.sax.saxutils as su

import numpy as np

from .._errors import FileFormatError
from ._xml import parse_xml

__all__ = ["PickedPoints", "read_pickpoints", "write_pickpoints", "split_seeds",
           "default_pp_path", "MAX_PICKED_POINTS"]

#: Most points a .pp file may hold (issue 21: 800k picked points under the
#: size cap cost 43 s on a 2k-point cloud); far more than anyone picks.
MAX_PICKED_POINTS = 10_000


@dataclasses.dataclass(frozen=True)
class PickedPoints:
    """Active points of a ``.pp`` file, in file order.

    Attributes
    ----------
    points : (k, 3) float64
    names : tuple of str
    n_inactive : int
        Points with ``active="0"``, skipped.
    path : str
    """

    points: np.ndarray
    names: tuple
    n_inactive: int
    path: str


def read_pickpoints(path, *, require_points=True):
    """Read the active points of a MeshLab PickPoints file.

    Raises
    ------
    FileFormatError
        Not a regular file (a device, FIFO or folder), over the size cap,
        more than :data:`MAX_PICKED_POINTS` points, not a PickPoints file, a
        point without numeric x/y/z, or (with `require_points`) no active
        point at all.
    """
    root = parse_xml(path, what="PickPoints file", root_tag="PickedPoints")
    pts, names, inactive = [], [], 0
    for i, el in enumerate(root.iter("point")):
        if i >= MAX_PICKED_POINTS:
            raise FileFormatError(
                f"PickPoints file {os.fspath(path)!r} has more than {MAX_PICKED_POINTS:,} "
                f"points; seeds and boundaries are picked by hand: thin them out")
        if el.get("active", "1").strip() == "0":
            inactive += 1
            continue
        try:
            xyz = [float(el.get(c)) for c in "xyz"]
        except (TypeError, ValueError):
            raise FileFormatError(
                f"PickPoints file {os.fspath(path)!r}: point {i} has no numeric x, y, z "
                f"attributes") from None
        if not np.all(np.isfinite(xyz)):
            raise FileFormatError(
                f"PickPoints file {os.fspath(path)!r}: point {i} has a NaN/inf coordinate")
        pts.append(xyz)
        names.append(el.get("name", str(i)))
    if require_points and not pts:
        raise FileFormatError(
            f"PickPoints file {os.fspath(path)!r} has no active point "
            f"({inactive} inactive); pick at least one point")
    return PickedPoints(np.array(pts, dtype=np.float64).reshape(-1, 3), tuple(names), inactive,
                        os.fspath(path))


def split_seeds(picked):
    """Split picked points into ``(inside, outside)`` by name (``out*`` is outside)."""
    is_out = np.array([n.strip().lower().startswith("out") for n in picked.names], dtype=bool)
    return picked.points[~is_out], picked.points[is_out]


def write_pickpoints(path, points, names=None, *, data_file=""):
    """Write points as a MeshLab PickPoints file (all active)."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    names = [str(i + 1) for i in range(len(pts))] if names is None else list(names)
    if len(names) != len(pts):
        raise FileFormatError(f"`names` has {len(names)} entries for {len(pts)} points")
    now = datetime.datetime.now()
    lines = ["<!DOCTYPE PickedPoints>", "<PickedPoints>", " <DocumentData>",
             f'  <DateTime time="{now:%H:%M:%S}" date="{now:%Y-%m-%d}"/>',
             '  <User name="lexfilter"/>',
             f"  <DataFileName name={su.quoteattr(os.path.basename(data_file))}/>",
             '  <templateName name=""/>', " </DocumentData>"]
    for (x, y, z), n in zip(pts, names):
        lines.append(f' <point x="{float(x)!r}" y="{float(y)!r}" z="{float(z)!r}" name={su.quoteattr(n)} active="1"/>')
    lines.append("</PickedPoints>")
    tmp = f"{os.fspath(path)}.tmp{os.getpid()}"
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write("\n".join(lines) + "\n")
    os.replace(tmp, path)


def default_pp_path(mesh_path):
    """MeshLab's default PickPoints file name next to a scan: ``<scan>_picked_points.pp``."""
    root, _ = os.path.splitext(os.fspath(mesh_path))
    return f"{root}_picked_points.pp"
