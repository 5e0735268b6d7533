"""MeshLab projects (``.mlp``): write one holding several mesh layers, read its layer list.

Format (what MeshLab 2020.09 saves and ``meshlabserver -p`` / PyMeshLab's
``load_project`` read)::

    <!DOCTYPE MeshLabDocument>
    <MeshLabProject>
     <MeshGroup>
      <MLMesh label="scan" filename="../scans/scan.ply" visible="1">
       <MLMatrix44>
    1 0 0 0
    ...
    </MLMatrix44>
      </MLMesh>
     </MeshGroup>
     <RasterGroup/>
    </MeshLabProject>

File names are written relative to the project's folder (MeshLab resolves
them so), so a project and its meshes can be moved together.
"""

import contextlib
import dataclasses
import os
import xml.sax.saxutils as su

from .._errors import FileFormatError
from ._xml import parse_xml

__all__ = ["ProjectLayer", "write_project", "read_project"]

_IDENTITY = "1 0 0 0 \n0 1 0 0 \n0 0 1 0 \n0 0 0 1 \n"


@dataclasses.dataclass(frozen=True)
class ProjectLayer:
    """A mesh layer of a project: its label and file (absolute once read)."""

    label: str
    filename: str
    visible: bool = True


def write_project(path, layers):
    """Write a ``.mlp`` project whose layers are existing mesh files.

    Parameters
    ----------
    path : path
        The ``.mlp`` to write (atomically: temp file + rename).
    layers : iterable of ProjectLayer or (label, filename)
        In layer order; the last one is the current layer when MeshLab opens it.

    Raises
    ------
    FileFormatError
        A layer file does not exist, or the project cannot be written.
    """
    path = os.path.abspath(os.fspath(path))
    here = os.path.dirname(path)
    lines = ["<!DOCTYPE MeshLabDocument>", "<MeshLabProject>", " <MeshGroup>"]
    n = 0
    for layer in layers:
        if not isinstance(layer, ProjectLayer):
            layer = ProjectLayer(*layer)
        if not os.path.isfile(layer.filename):
            raise FileFormatError(f"project layer {layer.label!r}: file {layer.filename!r} "
                                  f"does not exist")
        rel = os.path.relpath(os.path.abspath(layer.filename), here).replace(os.sep, "/")
        lines += [f"  <MLMesh label={su.quoteattr(layer.label)} filename={su.quoteattr(rel)} "
                  f"visible=\"{int(bool(layer.visible))}\">",
                  "   <MLMatrix44>", _IDENTITY + "</MLMatrix44>", "  </MLMesh>"]
        n += 1
    if n == 0:
        raise FileFormatError("a project needs at least one layer")
    lines += [" </MeshGroup>", " <RasterGroup/>", "</MeshLabProject>", ""]
    tmp = f"{path}.tmp{os.getpid()}"
    try:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write("\n".join(lines))
        os.replace(tmp, path)
    except OSError as exc:
        with contextlib.suppress(OSError):
            os.remove(tmp)
        raise FileFormatError(f"cannot write project {path!r}: {exc.strerror}") from None
    return path


def read_project(path):
    """Layers of a ``.mlp`` project, file names made absolute. Nothing is loaded."""
    root = parse_xml(path, what="MeshLab project", root_tag="MeshLabProject")
    here = os.path.dirname(os.path.abspath(os.fspath(path)))
    out = []
    for m in root.iter("MLMesh"):
        fn = m.get("filename")
        if not fn:
            raise FileFormatError(f"MeshLab project {os.fspath(path)!r}: <MLMesh> without filename")
        out.append(ProjectLayer(m.get("label", os.path.basename(fn)),
                                os.path.normpath(os.path.join(here, fn)),
                                m.get("visible", "1") != "0"))
    return out
